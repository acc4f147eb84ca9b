// Label images in NIfTI-1, NIfTI-2 and Analyze 7.5 through Debian's nifticlib
// (libnifti2). ITK's NIfTI IO is not used: ITK 5.2 cannot read NIfTI-2, prefers the qform
// where the standard says sform, and its bundled niftiio exports the same symbols as
// nifticlib with another struct layout, so the two must never share a process.
// Private to the io module; read_label_image/write_label_image dispatch here.
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::io {

// `path` exists and is a readable regular file. Errors and report as read_label_image.
Result<image::LabelImage> read_nifti_image(const std::string& path, const ReadImageOptions& options,
                                           ImageReadReport* report);

// NIfTI-1 (.nii, .nii.gz, .hdr + .img), uint8 or uint16, sform = qform (codes 1). Atomic.
Status write_nifti_image(const image::LabelImage& image, const std::string& path);

}  // namespace voxmesh::io
