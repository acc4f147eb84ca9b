#include "cli_common.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "voxmesh/io/atomic_file.h"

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
  {
    std::ofstream out(file.temp_path());
    if (!out) return Status::error(ErrorCode::kIoError, "cannot write report " + path);
    out << json.dump(2) << "\n";
    if (!out) return Status::error(ErrorCode::kIoError, "cannot write report " + path);
  }
  return file.commit();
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
