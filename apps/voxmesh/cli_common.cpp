#include "cli_common.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "voxmesh/io/atomic_file.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/io/output_paths.h"

namespace voxmesh::cli {

int exit_code_for(const Status& status) {
  switch (status.code()) {
    case ErrorCode::kOk:
      return kExitOk;
    case ErrorCode::kInvalidArgument:
      return kExitUsage;
    case ErrorCode::kFileNotFound:
    case ErrorCode::kUnsupportedFormat:
    case ErrorCode::kCorruptFile:
    case ErrorCode::kInvalidGeometry:
    case ErrorCode::kTooLarge:
    case ErrorCode::kEmptyLabels:
      return kExitInvalidInput;
    case ErrorCode::kQualityFailure:
      return kExitQuality;
    case ErrorCode::kIoError:
    case ErrorCode::kInternal:
      return kExitFailure;
  }
  return kExitFailure;
}

int report_error(const Status& status) {
  std::fprintf(stderr, "voxmesh: error: %s\n", status.message().c_str());
  return exit_code_for(status);
}

ProgressCallback make_progress(const GlobalOptions& global) {
  if (global.quiet || !::isatty(STDERR_FILENO)) return {};
  return [](const std::string& phase, double fraction) {
    const int width = 30;
    const int filled = static_cast<int>(fraction * width + 0.5);
    std::fprintf(stderr, "\r[%-*s] %3d%% %-10s", width, std::string(filled, '#').c_str(),
                 static_cast<int>(fraction * 100 + 0.5), phase.c_str());
    if (fraction >= 1.0) std::fprintf(stderr, "\r%*s\r", width + 20, "");
    std::fflush(stderr);
  };
}

Status write_json(const nlohmann::json& json, const std::string& path) {
  io::AtomicFile file(path);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  {
    std::ofstream out(file.temp_path());
    if (!out) return Status::error(ErrorCode::kIoError, "cannot write report " + path);
    out << json.dump(2) << "\n";
    if (!out) return Status::error(ErrorCode::kIoError, "cannot write report " + path);
  }
  return file.commit();
}

void warn(const std::string& message) {
  std::fprintf(stderr, "voxmesh: warning: %s\n", message.c_str());
}

Status check_outputs(const std::vector<std::pair<std::string, std::string>>& inputs,
                     const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::vector<io::NamedPath> in, out;
  for (const auto& [option, path] : inputs) in.push_back({option, path});
  for (const auto& [option, path] : outputs) out.push_back({option, path});
  VOXMESH_RETURN_IF_ERROR(io::check_outputs_distinct(in, out));
  for (const auto& o : out) {
    if (o.path.empty()) continue;
    if (auto s = io::check_replaceable(o.path); !s) {
      return Status::error(s.code(), o.option + ": " + s.message());
    }
  }
  return Status::ok();
}

void warn_unused_write_options(const std::string& output, const WriteOptionsGiven& given) {
  const std::string ext = io::file_extension(output);
  const std::string shown = ext.empty() ? std::string("this") : "'" + ext + "'";
  if (given.ascii && ext != ".msh" && ext != ".vtk") {
    warn("--ascii does nothing for " + shown + " output (only .msh and .vtk have an ASCII form)");
  }
  if (given.msh_version && ext != ".msh") {
    warn("--msh-version does nothing for " + shown + " output (only for .msh)");
  }
  if (given.vista_hex_offset && ext != ".v") {
    warn("--vista-hex-offset does nothing for " + shown + " output (only for .v)");
  }
}

std::string exit_codes_help() {
  return "Exit codes:\n"
         "  0  ok\n"
         "  1  failure (writing failed, internal error)\n"
         "  2  usage error (invalid options, an output that is an input)\n"
         "  3  invalid input (missing, corrupt or unsupported file, nothing to mesh)\n"
         "  4  done, but a quality target or check was missed\n";
}

void set_help_footer(CLI::App* app, const std::string& example) {
  app->footer("Example:\n  " + example + "\n\n" + exit_codes_help());
}

void add_frame_option(CLI::App* app, std::string* frame) {
  app->add_option("--frame", *frame,
                  "NIfTI only: place the image by its sform or its qform (default: the sform "
                  "when sform_code > 0, else the qform, else pixdim, as nibabel and FSL)")
      ->check(CLI::IsMember({"sform", "qform"}));
}

Result<image::LabelImage> read_label_image_cli(const std::string& path, const std::string& frame,
                                               io::ImageReadReport* report) {
  io::ReadImageOptions options;
  if (frame == "sform") options.frame = io::NiftiFrame::kSform;
  if (frame == "qform") options.frame = io::NiftiFrame::kQform;
  io::ImageReadReport local;
  io::ImageReadReport* r = report != nullptr ? report : &local;
  auto image = io::read_label_image(path, options, r);
  if (image) {
    for (const auto& w : r->warnings) std::fprintf(stderr, "voxmesh: warning: %s\n", w.c_str());
  }
  return image;
}

}  // namespace voxmesh::cli
