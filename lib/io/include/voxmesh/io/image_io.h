// Label images in and out. Format is chosen by extension:
//   .nii .nii.gz .hdr/.img (NIfTI, Analyze)  .nrrd .nhdr  .mha .mhd  -> ITK
//   .v                                         -> Vista image (libvistaio)
// Geometry is returned in ITK's LPS physical space (see image/geometry.h).
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::io {

// Any integer voxel type; float types only if every value is integral. Values must lie
// in [0, 65535]. Errors: kFileNotFound, kUnsupportedFormat, kCorruptFile,
// kInvalidGeometry, kTooLarge (dimensions checked before allocating).
Result<image::LabelImage> read_label_image(const std::string& path);

// Writes labels as uint8 when all fit, else uint16 (Vista: ubyte or short). Atomic:
// a failure never leaves a partial file at `path`.
Status write_label_image(const image::LabelImage& image, const std::string& path);

}  // namespace voxmesh::io
