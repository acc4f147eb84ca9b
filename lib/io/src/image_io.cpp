// read_label_image/write_label_image: the format is chosen by extension (image_format.h)
// and the file handed to the nifticlib (nifti_image_io.h), ITK (itk_image_io.h) or Vista
// (vista_image.h) codec.

#include "voxmesh/io/image_io.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "image_format.h"
#include "itk_image_io.h"
#include "nifti_image_io.h"
#include "vista_image.h"

namespace voxmesh::io {

namespace {

namespace fs = std::filesystem;

Status unknown_extension(const std::string& path) {
  return Status::error(ErrorCode::kUnsupportedFormat,
                       "cannot tell the image format of " + path + " from its extension \"" +
                           lower_extension(path) +
                           "\": use .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd or .v");
}

}  // namespace

const char* frame_source_name(FrameSource source) {
  switch (source) {
    case FrameSource::kSform:
      return "sform";
    case FrameSource::kQform:
      return "qform";
    case FrameSource::kPixdim:
      return "pixdim";
    case FrameSource::kHeader:
      break;
  }
  return "header";
}

Result<image::LabelImage> read_label_image(const std::string& path, const ReadImageOptions& options,
                                           ImageReadReport* report) {
  const ImageFormat format = format_of(lower_extension(path));
  if (format == ImageFormat::kUnknown) return unknown_extension(path);
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    return Status::error(ErrorCode::kFileNotFound, "image file " + path + " does not exist");
  }
  if (!fs::is_regular_file(st)) {
    return Status::error(ErrorCode::kFileNotFound, path + " is not a regular file");
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
      return Status::error(ErrorCode::kFileNotFound,
                           "cannot open " + path + ": " + std::strerror(errno));
    }
  }
  if (format == ImageFormat::kNifti) return read_nifti_image(path, options, report);
  auto image =
      format == ImageFormat::kVista ? read_vista_image(path) : read_itk_image(path, format);
  if (image && report != nullptr) {
    report->frame = FrameSource::kHeader;
    report->warnings.clear();
    if (options.frame != NiftiFrame::kAuto) {
      report->warnings.push_back(path + ": --frame applies to NIfTI files only; the " +
                                 format_name(format) + " header places the image");
    }
  }
  return image;
}

Status write_label_image(const image::LabelImage& image, const std::string& path) {
  const std::string ext = lower_extension(path);
  const ImageFormat format = format_of(ext);
  if (format == ImageFormat::kUnknown) return unknown_extension(path);
  if (image.num_voxels() != image.geometry().num_voxels() || image.num_voxels() == 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot write " + path + ": the image holds " +
                             std::to_string(image.num_voxels()) + " labels for " +
                             std::to_string(image.geometry().num_voxels()) + " voxels");
  }
  if (format == ImageFormat::kVista) return write_vista_image(image, path);
  if (format == ImageFormat::kNifti) return write_nifti_image(image, path);
  // NRRD and MetaImage have a compressed and
  // a raw flavour, and the detached-header forms (.nhdr, .mhd) stay raw so that their
  // data file is usable by tools that only read raw.
  const bool compress = ext == ".nrrd" || ext == ".mha";
  return write_itk_image(image, path, format, compress);
}

}  // namespace voxmesh::io
