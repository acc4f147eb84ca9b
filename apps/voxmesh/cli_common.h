// Shared pieces of the voxmesh subcommands: exit codes, error printing, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::cli {

// Exit codes: distinct for usage errors, bad input, failures and missed quality targets.
enum ExitCode {
  kExitOk = 0,
  kExitFailure = 1,       // writing failed, internal error
  kExitUsage = 2,         // invalid options
  kExitInvalidInput = 3,  // missing/corrupt/unsupported input, nothing to mesh, too large
  kExitQuality = 4,       // done, but a check or quality target failed
};

int exit_code_for(const Status& status);
// Prints "voxmesh: <message>" on stderr and returns the exit code for it.
int report_error(const Status& status);

struct GlobalOptions {
  bool quiet = false;
  int threads = 0;  // 0: all cores
};

// A progress line on stderr when it is a terminal and not --quiet; else no-op.
ProgressCallback make_progress(const GlobalOptions& global);

// Writes JSON atomically (temp + rename); a Status on failure.
Status write_json(const nlohmann::json& json, const std::string& path);

// --frame sform|qform for every subcommand that reads a label image: which NIfTI transform
// places it (default: the NIfTI standard's precedence, see io::NiftiFrame). `frame` holds
// "" (auto), "sform" or "qform" after parsing.
void add_frame_option(CLI::App* app, std::string* frame);
// read_label_image with the --frame choice; each reader warning goes to stderr as one
// "voxmesh: warning: ..." line. `report` (may be null) receives what placed the image.
Result<image::LabelImage> read_label_image_cli(const std::string& path, const std::string& frame,
                                               io::ImageReadReport* report = nullptr);

// A registered subcommand: its CLI11 app and what to run when it was chosen.
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

Command add_info_command(CLI::App& root, const GlobalOptions& global);
Command add_mesh_command(CLI::App& root, const GlobalOptions& global);
Command add_phantom_command(CLI::App& root, const GlobalOptions& global);
Command add_check_command(CLI::App& root, const GlobalOptions& global);
Command add_surface_command(CLI::App& root, const GlobalOptions& global);

}  // namespace voxmesh::cli
