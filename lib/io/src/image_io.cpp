// read_label_image/write_label_image: the format is chosen by extension (image_format.h)
// and the file handed to the ITK (itk_image_io.h) or Vista (vista_image.h) codec.

#include "voxmesh/io/image_io.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "image_format.h"
#include "itk_image_io.h"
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

Result<image::LabelImage> read_label_image(const std::string& path) {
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
  if (format == ImageFormat::kVista) return read_vista_image(path);
  return read_itk_image(path, format);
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
  // NIfTI compresses by its .gz extension alone; NRRD and MetaImage have a compressed and
  // a raw flavour, and the detached-header forms (.nhdr, .mhd) stay raw so that their
  // data file is usable by tools that only read raw.
  const bool compress = ext == ".nii.gz" || ext == ".nrrd" || ext == ".mha";
  return write_itk_image(image, path, format, compress);
}

}  // namespace voxmesh::io
