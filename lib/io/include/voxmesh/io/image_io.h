// Label images in and out. Format is chosen by extension:
//   .nii .nii.gz .hdr/.img (NIfTI-1, NIfTI-2, Analyze 7.5)  -> nifticlib (nifti_image_io.h)
//   .nrrd .nhdr  .mha .mhd                                  -> ITK
//   .v                                                      -> Vista image (libvistaio)
// Geometry is returned in ITK's LPS physical space (see image/geometry.h): a NIfTI's RAS
// matrix has its first two rows negated, as ITK does.
#pragma once

#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::io {

// Which NIfTI transform places the image.
enum class NiftiFrame {
  // The NIfTI standard's precedence, as nibabel, FSL, FieldTrip and SimNIBS apply it:
  // the sform when sform_code > 0, else the qform when qform_code > 0, else pixdim alone.
  kAuto,
  kSform,  // the sform; kInvalidArgument when sform_code is 0
  kQform,  // the qform; kInvalidArgument when qform_code is 0
};

struct ReadImageOptions {
  // NIfTI only; for other formats a choice other than kAuto gives a warning.
  NiftiFrame frame = NiftiFrame::kAuto;
};

// What placed the image in physical space.
enum class FrameSource {
  kSform,   // NIfTI srow_x/y/z (method 3)
  kQform,   // NIfTI quaternion + qoffset + pixdim (method 2)
  kPixdim,  // NIfTI/Analyze without transform codes: diag(pixdim), origin 0 (method 1)
  kHeader,  // NRRD, MetaImage or Vista: the format's only geometry
};
// "sform", "qform", "pixdim", "header".
const char* frame_source_name(FrameSource source);

// Filled by read_label_image when the read succeeds.
struct ImageReadReport {
  FrameSource frame = FrameSource::kHeader;
  // One line each, without a "warning:" prefix: e.g. a NIfTI whose sform and qform both
  // are set but disagree (by how many mm and degrees), or --frame on a non-NIfTI file.
  std::vector<std::string> warnings;
};

// Any integer voxel type; float types only if every value is integral (NaN and +/-Inf
// voxels are refused with their counts). Values must lie in [0, 65535]. Header fields are
// validated before any library computes with them, each refusal naming the field.
// Errors: kFileNotFound, kUnsupportedFormat, kCorruptFile (also "truncated": a header
// claiming more data than the file holds), kInvalidGeometry (non-finite or zero spacing,
// invalid quaternion, sheared axes: see ImageGeometry::create), kInvalidArgument (a
// --frame whose transform code is 0), kTooLarge (dimensions checked before allocating).
// `report` may be null.
Result<image::LabelImage> read_label_image(const std::string& path,
                                           const ReadImageOptions& options = {},
                                           ImageReadReport* report = nullptr);

// Writes labels as uint8 when all fit, else uint16 (Vista: ubyte or short). NIfTI files
// are NIfTI-1 with sform and qform set to the same transform (codes 1, scanner). Atomic:
// a failure never leaves a partial file at `path`.
Status write_label_image(const image::LabelImage& image, const std::string& path);

}  // namespace voxmesh::io
