// Label images through ITK: NRRD and MetaImage. Private to the io module;
// read_label_image/write_label_image (image_io.h) dispatch here by extension.
#pragma once

#include <string>

#include "image_format.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::io {

// `format` is kNrrd or kMeta; `path` exists and is a readable regular file.
// Errors as read_label_image.
Result<image::LabelImage> read_itk_image(const std::string& path, ImageFormat format);

// Labels as uint8 when all fit, else uint16; `compress` selects the compressed flavour of
// formats that have one. `image` holds one label per voxel. Atomic.
Status write_itk_image(const image::LabelImage& image, const std::string& path, ImageFormat format,
                       bool compress);

}  // namespace voxmesh::io
