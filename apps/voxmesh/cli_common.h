// Shared pieces of the voxmesh subcommands: exit codes, error printing, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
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

// "voxmesh: warning: <message>" on stderr (also under --quiet: a warning is not progress).
void warn(const std::string& message);

// Run by every writing subcommand before any work: refuses (exit 2) an output that is
// the same file as an input (or an input's companion data file) or as another output,
// and (exit 1) an output that must not be replaced (read-only file, directory, dangling
// symlink). `inputs` and `outputs` are {option, path}; empty paths are skipped.
Status check_outputs(const std::vector<std::pair<std::string, std::string>>& inputs,
                     const std::vector<std::pair<std::string, std::string>>& outputs);

// Which format-specific write options the user set, to warn about those that do nothing
// for the chosen output format.
struct WriteOptionsGiven {
  bool ascii = false;             // --ascii: .msh and .vtk only
  bool msh_version = false;       // --msh-version: .msh only
  bool vista_hex_offset = false;  // --vista-hex-offset: .v only
};
void warn_unused_write_options(const std::string& output, const WriteOptionsGiven& given);

// Ends the subcommand's --help with an example command line and the exit codes.
void set_help_footer(CLI::App* app, const std::string& example);
// The exit-code table of the --help footers.
std::string exit_codes_help();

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
Command add_quality_command(CLI::App& root, const GlobalOptions& global);
Command add_surface_command(CLI::App& root, const GlobalOptions& global);
Command add_improve_command(CLI::App& root, const GlobalOptions& global);
Command add_fit_command(CLI::App& root, const GlobalOptions& global);
Command add_validate_command(CLI::App& root, const GlobalOptions& global);

}  // namespace voxmesh::cli
