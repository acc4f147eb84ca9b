// The raw fields of a NIfTI-1, NIfTI-2 or Analyze 7.5 header, validated and turned into
// an ImageGeometry here, before nifticlib (which silently replaces a zero or NaN pixdim by
// 1 when it builds its nifti_image) or any matrix code sees them. Private to the io module.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/geometry.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::io::detail {

// Header fields as stored (NIfTI-1/Analyze floats widened to double), native byte order.
struct NiftiHeader {
  int version = 1;                      // 0: Analyze 7.5 (no magic), 1: NIfTI-1, 2: NIfTI-2
  bool two_file = false;                // .hdr + .img (magic "ni1"/"ni2", or Analyze)
  bool swapped = false;                 // stored in the other byte order (fields here: native)
  std::string header_file;              // the file holding the header (the .hdr of a pair)
  std::int64_t header_bytes = 348;      // sizeof_hdr: 348 or 540
  std::array<std::int64_t, 8> dim{};    // dim[0] = number of dimensions, dim[1..] sizes
  std::array<double, 8> pixdim{};       // pixdim[0] = qfac, pixdim[1..3] voxel size (mm)
  int datatype = 0;                     // NIfTI DT_* code
  int bitpix = 0;                       // bits per voxel
  double vox_offset = 0;                // byte offset of the voxels in the data file
  double scl_slope = 0, scl_inter = 0;  // value = slope * stored + inter when slope != 0
  int qform_code = 0, sform_code = 0;
  double quatern_b = 0, quatern_c = 0, quatern_d = 0;
  double qoffset_x = 0, qoffset_y = 0, qoffset_z = 0;
  std::array<std::array<double, 4>, 3> srow{};  // srow_x, srow_y, srow_z (RAS, mm)
};

// Reads the header of `path` (.nii, .nii.gz, .hdr, .img, .img.gz) through nifticlib's
// nifti_read_n1_hdr/nifti_read_n2_hdr (byte order fixed, no checks, no derived fields).
// kCorruptFile when it is not a NIfTI-1/-2 or Analyze header.
Result<NiftiHeader> read_nifti_header(const std::string& path);

// Every field the reader uses, checked: dim[0] in 1..7 and dim[1..dim[0]] >= 1; datatype
// a supported integer/float code with the matching bitpix; vox_offset finite, >= 0 and
// past the header in a single file; scl_slope/scl_inter finite. kCorruptFile naming the
// field.
Status validate_nifti_header(const NiftiHeader& h, const std::string& path);

// Bytes per voxel of a supported datatype, 0 otherwise.
int nifti_bytes_per_voxel(int datatype);

struct NiftiPlacement {
  image::ImageGeometry geometry;
  FrameSource frame = FrameSource::kPixdim;
  std::vector<std::string> warnings;
};

// The geometry (LPS) by the chosen frame; see NiftiFrame. The transform used is checked
// field by field first (pixdim[1..3] finite and > 0 for the qform and pixdim; the
// quaternion's b^2 + c^2 + d^2 <= 1 within float rounding; qfac, qoffset_*, srow_*
// finite): kInvalidGeometry naming the field, kInvalidArgument when the chosen frame's
// code is 0. A qform that is set but not used is compared with the sform: a warning
// gives the largest distance between the voxel positions they give (mm) and the angle
// between their axes (degrees) when they disagree.
Result<NiftiPlacement> nifti_placement(const NiftiHeader& h, NiftiFrame frame,
                                       const std::string& path);

}  // namespace voxmesh::io::detail
