// voxmesh template ...: the subcommand group for knee templates. Each subcommand lives in
// its own file and registers with one line in add_template_command (cmd_template.cpp):
//   info, voxelise: cmd_template.cpp; mesh: cmd_template_mesh.cpp; fit-params:
//   cmd_template_fit.cpp.
#pragma once

#include <string>
#include <vector>

#include "cli_common.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::cli {

// A template subcommand: its CLI11 app (a child of the `template` group) and what to run
// when it was the one parsed.
using TemplateSub = Command;

TemplateSub add_template_info(CLI::App* group, const GlobalOptions& global);
TemplateSub add_template_voxelise(CLI::App* group, const GlobalOptions& global);
// Declared here so that each joins with one line in add_template_command: "mesh"
// (cmd_template_mesh.cpp) and "fit-params" (cmd_template_fit.cpp).
TemplateSub add_template_mesh(CLI::App* group, const GlobalOptions& global);
TemplateSub add_template_fit(CLI::App* group, const GlobalOptions& global);

// The `template` group itself (registered in main.cpp).
Command add_template_command(CLI::App& root, const GlobalOptions& global);

// Reads a template or knee file for a subcommand. A schema error in the file is bad input
// (exit 3), not a bad option: on failure prints the one-line error and returns the exit
// code in *exit_code.
Result<std::vector<templates::Template>> read_templates_cli(const std::string& path,
                                                            int* exit_code);
// report_error, with kInvalidArgument from an input file reported as invalid input (3).
int report_input_error(const Status& status);

}  // namespace voxmesh::cli
