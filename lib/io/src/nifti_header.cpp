#include "nifti_header.h"

#include <nifti2_io.h>
#include <zlib.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace voxmesh::io::detail {

namespace {

std::string num(double v, int digits = 9) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

Status bad_field(ErrorCode code, const std::string& path, const std::string& field,
                 const std::string& why) {
  return Status::error(code, path + ": NIfTI header field " + field + " " + why);
}

template <class Hdr>
void copy_common(const Hdr& in, NiftiHeader* out) {
  for (int i = 0; i < 8; ++i) {
    out->dim[i] = static_cast<std::int64_t>(in.dim[i]);
    out->pixdim[i] = static_cast<double>(in.pixdim[i]);
  }
  out->datatype = in.datatype;
  out->bitpix = in.bitpix;
  out->vox_offset = static_cast<double>(in.vox_offset);
  out->scl_slope = in.scl_slope;
  out->scl_inter = in.scl_inter;
  out->qform_code = in.qform_code;
  out->sform_code = in.sform_code;
  out->quatern_b = in.quatern_b;
  out->quatern_c = in.quatern_c;
  out->quatern_d = in.quatern_d;
  out->qoffset_x = in.qoffset_x;
  out->qoffset_y = in.qoffset_y;
  out->qoffset_z = in.qoffset_z;
  for (int c = 0; c < 4; ++c) {
    out->srow[0][c] = in.srow_x[c];
    out->srow[1][c] = in.srow_y[c];
    out->srow[2][c] = in.srow_z[c];
  }
}

// RAS (NIfTI) -> LPS (ITK, voxmesh): negate x and y.
const Eigen::Matrix3d kRasToLps = Eigen::Vector3d(-1, -1, 1).asDiagonal();

struct Affine {
  Eigen::Matrix3d linear;  // index -> physical offset, LPS
  Eigen::Vector3d offset;  // physical position of voxel 0, LPS
};

// Axes beyond dim[0] do not exist in the file: their pixdim is not checked (writers leave
// it 0) and taken as 1.
double axis_pixdim(const NiftiHeader& h, int axis) {
  const double p = h.pixdim[axis + 1];
  if (axis >= h.dim[0] && !(std::isfinite(p) && p > 0)) return 1.0;
  return p;
}

Status check_pixdim(const NiftiHeader& h, const std::string& path, const char* use) {
  for (int a = 0; a < 3; ++a) {
    const double p = axis_pixdim(h, a);
    if (!std::isfinite(p) || p <= 0) {
      return bad_field(ErrorCode::kInvalidGeometry, path, "pixdim[" + std::to_string(a + 1) + "]",
                       "is " + num(p) + ": the voxel size " + use + " must be finite and > 0");
    }
  }
  return Status::ok();
}

Result<Affine> qform_affine(const NiftiHeader& h, const std::string& path) {
  VOXMESH_RETURN_IF_ERROR(check_pixdim(h, path, "of the qform"));
  const double q[3] = {h.quatern_b, h.quatern_c, h.quatern_d};
  const char* qname[3] = {"quatern_b", "quatern_c", "quatern_d"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(q[i])) {
      return bad_field(ErrorCode::kInvalidGeometry, path, qname[i], "is " + num(q[i]));
    }
  }
  const double off[3] = {h.qoffset_x, h.qoffset_y, h.qoffset_z};
  const char* oname[3] = {"qoffset_x", "qoffset_y", "qoffset_z"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(off[i])) {
      return bad_field(ErrorCode::kInvalidGeometry, path, oname[i], "is " + num(off[i]));
    }
  }
  if (!std::isfinite(h.pixdim[0])) {
    return bad_field(ErrorCode::kInvalidGeometry, path, "pixdim[0] (qfac)",
                     "is " + num(h.pixdim[0]) + " (must be 1 or -1)");
  }
  // b, c, d are the vector part of a unit quaternion: a^2 = 1 - (b^2 + c^2 + d^2). The
  // tolerance allows float32 rounding of a 180-degree rotation (a = 0).
  const double bcd = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
  if (bcd > 1.0 + 1e-5) {
    return bad_field(ErrorCode::kInvalidGeometry, path, "quatern_b/c/d",
                     "is not a rotation: b^2 + c^2 + d^2 = " + num(bcd) + " > 1");
  }
  const double a = std::sqrt(std::max(0.0, 1.0 - bcd));
  Eigen::Quaterniond rot(a, q[0], q[1], q[2]);
  rot.normalize();
  Eigen::Matrix3d r = rot.toRotationMatrix();
  // qfac (pixdim[0]) mirrors the third axis; the standard reads 0 as 1.
  if (h.pixdim[0] < 0) r.col(2) *= -1;
  Affine out;
  out.linear =
      kRasToLps * r *
      Eigen::Vector3d(axis_pixdim(h, 0), axis_pixdim(h, 1), axis_pixdim(h, 2)).asDiagonal();
  out.offset = kRasToLps * Eigen::Vector3d(off[0], off[1], off[2]);
  return out;
}

Result<Affine> sform_affine(const NiftiHeader& h, const std::string& path) {
  const char* rows[3] = {"srow_x", "srow_y", "srow_z"};
  Eigen::Matrix3d m;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      const double v = h.srow[r][c];
      if (!std::isfinite(v)) {
        return bad_field(ErrorCode::kInvalidGeometry, path,
                         std::string(rows[r]) + "[" + std::to_string(c) + "]", "is " + num(v));
      }
      if (c < 3)
        m(r, c) = v;
      else
        t[r] = v;
    }
  }
  Affine out;
  out.linear = kRasToLps * m;
  out.offset = kRasToLps * t;
  return out;
}

Affine pixdim_affine(const NiftiHeader& h) {
  Affine out;
  out.linear =
      kRasToLps *
      Eigen::Vector3d(axis_pixdim(h, 0), axis_pixdim(h, 1), axis_pixdim(h, 2)).asDiagonal();
  out.offset = Eigen::Vector3d::Zero();
  return out;
}

// Spacing = column norms, direction = normalised columns (ImageGeometry refuses shear).
Result<image::ImageGeometry> geometry_of_affine(const NiftiHeader& h, const Affine& a,
                                                const std::string& path, const char* frame) {
  std::array<std::int64_t, 3> size{1, 1, 1};
  for (int i = 0; i < 3 && i < h.dim[0]; ++i) size[i] = h.dim[i + 1];
  Eigen::Vector3d spacing;
  Eigen::Matrix3d direction = a.linear;
  for (int c = 0; c < 3; ++c) {
    spacing[c] = a.linear.col(c).norm();
    if (spacing[c] > 0) direction.col(c) /= spacing[c];
  }
  auto g = image::ImageGeometry::create(size, spacing, a.offset, direction);
  if (!g) {
    std::string hint;
    if (std::string(frame) == "sform" && h.qform_code > 0) {
      hint = " (the qform is set: --frame qform places the image by it)";
    }
    return Status::error(g.status().code(),
                         path + ": the " + frame + " " + g.status().message() + hint);
  }
  return g;
}

// Largest distance (mm) between the positions two transforms give the corners of the
// image box, and the angle (degrees) of the rotation between their axes.
void disagreement(const Affine& p, const Affine& q, const std::array<std::int64_t, 8>& dim,
                  double* mm, double* degrees) {
  *mm = 0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d ijk;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t n = a < dim[0] ? dim[a + 1] : 1;
      ijk[a] = (corner >> a & 1) ? static_cast<double>(n - 1) : 0.0;
    }
    *mm = std::max(*mm, ((p.offset + p.linear * ijk) - (q.offset + q.linear * ijk)).norm());
  }
  Eigen::Matrix3d dp = p.linear, dq = q.linear;
  for (int c = 0; c < 3; ++c) {
    dp.col(c).normalize();
    dq.col(c).normalize();
  }
  // Mirrored against unmirrored frames have no rotation between them: 180 degrees.
  if (dp.determinant() * dq.determinant() < 0) {
    *degrees = 180;
    return;
  }
  const double cosine = std::clamp(((dp.transpose() * dq).trace() - 1) / 2, -1.0, 1.0);
  *degrees = std::acos(cosine) * 180 / M_PI;
}

}  // namespace

Result<NiftiHeader> read_nifti_header(const std::string& path) {
  const Status unreadable =
      Status::error(ErrorCode::kCorruptFile,
                    path + " is not a readable NIfTI/Analyze file (bad or missing header)");
  // sizeof_hdr tells the version (348: NIfTI-1/Analyze, 540: NIfTI-2) and, read in the
  // wrong order, the byte order. nifti_read_header does not swap; nifti_read_n1_hdr and
  // nifti_read_n2_hdr do.
  char* found = nifti_findhdrname(path.c_str());
  if (found == nullptr) return unreadable;
  const std::string header_file = found;
  std::free(found);
  std::int32_t sizeof_hdr = 0;
  unsigned char head[sizeof(nifti_1_header)] = {};
  gzFile gz = gzopen(header_file.c_str(), "rb");
  if (gz == nullptr) return unreadable;
  const int got = gzread(gz, head, sizeof head);
  gzclose(gz);
  if (got < 4) return unreadable;
  std::memcpy(&sizeof_hdr, head, 4);
  const std::int32_t swapped_size =
      static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr)));
  int version = 0;
  if (sizeof_hdr == 348 || swapped_size == 348) version = 1;
  if (sizeof_hdr == 540 || swapped_size == 540) version = 2;
  if (version == 0) return unreadable;
  // nifti_read_n1_hdr and nifti_read_n2_hdr byte-swap a header (when dim[0] is outside
  // 0..7) by the layout its magic names (NIFTI_VERSION), not by sizeof_hdr: a 348-byte
  // header with magic "n+2" is swapped as a 540-byte NIfTI-2 one, past the end of the
  // library's stack copy (stack smash, found by the fuzzer). So the magic's version
  // must agree with sizeof_hdr (Analyze's magic, which names none, is fine).
  const std::size_t magic_at =
      version == 1 ? offsetof(nifti_1_header, magic) : offsetof(nifti_2_header, magic);
  if (static_cast<std::size_t>(got) >= magic_at + 4) {
    const unsigned char* m = head + magic_at;
    const bool names_version =
        m[0] == 'n' && m[3] == '\0' && (m[1] == 'i' || m[1] == '+') && m[2] >= '1' && m[2] <= '9';
    if (names_version && m[2] - '0' != version) {
      return bad_field(ErrorCode::kCorruptFile, path, "magic",
                       std::string("is \"") + static_cast<char>(m[0]) + static_cast<char>(m[1]) +
                           static_cast<char>(m[2]) + "\" (NIfTI-" + static_cast<char>(m[2]) +
                           ") but sizeof_hdr says NIfTI-" + std::to_string(version));
    }
  }
  int swapped = 0;
  void* raw = version == 2
                  ? static_cast<void*>(nifti_read_n2_hdr(header_file.c_str(), &swapped, 0))
                  : static_cast<void*>(nifti_read_n1_hdr(header_file.c_str(), &swapped, 0));
  if (raw == nullptr) return unreadable;
  NiftiHeader h;
  h.swapped = swapped != 0;
  h.header_file = header_file;
  if (version == 2) {
    const auto* n2 = static_cast<const nifti_2_header*>(raw);
    copy_common(*n2, &h);
    h.version = 2;
    h.header_bytes = n2->sizeof_hdr;
    h.two_file = std::memcmp(n2->magic, "ni2", 4) == 0;
  } else {
    const auto* n1 = static_cast<const nifti_1_header*>(raw);
    copy_common(*n1, &h);
    h.header_bytes = n1->sizeof_hdr;
    const bool single = std::memcmp(n1->magic, "n+1", 4) == 0;
    const bool pair = std::memcmp(n1->magic, "ni1", 4) == 0;
    h.version = single || pair ? 1 : 0;
    h.two_file = !single;
    if (h.version == 0) {
      // Analyze 7.5 has no transform codes and no scaling in those bytes.
      h.qform_code = h.sform_code = 0;
      h.scl_slope = h.scl_inter = 0;
    }
  }
  std::free(raw);
  return h;
}

int nifti_bytes_per_voxel(int datatype) {
  switch (datatype) {
    case DT_UINT8:
    case DT_INT8:
      return 1;
    case DT_INT16:
    case DT_UINT16:
      return 2;
    case DT_INT32:
    case DT_UINT32:
    case DT_FLOAT32:
      return 4;
    case DT_INT64:
    case DT_UINT64:
    case DT_FLOAT64:
      return 8;
    default:
      return 0;
  }
}

Status validate_nifti_header(const NiftiHeader& h, const std::string& path) {
  if (h.dim[0] < 1 || h.dim[0] > 7) {
    return bad_field(ErrorCode::kCorruptFile, path, "dim[0]",
                     "is " + std::to_string(h.dim[0]) + " (must be 1..7)");
  }
  for (int i = 1; i <= h.dim[0]; ++i) {
    if (h.dim[i] < 1) {
      return bad_field(ErrorCode::kCorruptFile, path, "dim[" + std::to_string(i) + "]",
                       "is " + std::to_string(h.dim[i]) + " (must be >= 1)");
    }
  }
  const int bytes = nifti_bytes_per_voxel(h.datatype);
  if (bytes == 0) {
    const char* name = nifti_datatype_string(h.datatype);
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + ": voxel type " + std::to_string(h.datatype) + " (" +
                             (name ? name : "unknown") +
                             ") is not supported for label images (integers or float32/64)");
  }
  if (h.bitpix != 8 * bytes) {
    return bad_field(ErrorCode::kCorruptFile, path, "bitpix",
                     "is " + std::to_string(h.bitpix) + " but datatype " +
                         std::to_string(h.datatype) + " (" + nifti_datatype_string(h.datatype) +
                         ") has " + std::to_string(8 * bytes) + " bits");
  }
  if (!std::isfinite(h.vox_offset) || h.vox_offset < 0 ||
      (!h.two_file && h.vox_offset < static_cast<double>(h.header_bytes))) {
    return bad_field(ErrorCode::kCorruptFile, path, "vox_offset",
                     "is " + num(h.vox_offset) +
                         (h.two_file ? " (must be >= 0)"
                                     : " (must lie past the " + std::to_string(h.header_bytes) +
                                           "-byte header)"));
  }
  if (!std::isfinite(h.scl_slope)) {
    return bad_field(ErrorCode::kCorruptFile, path, "scl_slope", "is " + num(h.scl_slope));
  }
  if (h.scl_slope != 0 && !std::isfinite(h.scl_inter)) {
    return bad_field(ErrorCode::kCorruptFile, path, "scl_inter", "is " + num(h.scl_inter));
  }
  return Status::ok();
}

Result<NiftiPlacement> nifti_placement(const NiftiHeader& h, NiftiFrame frame,
                                       const std::string& path) {
  const bool has_s = h.sform_code > 0;
  const bool has_q = h.qform_code > 0;
  if (frame == NiftiFrame::kSform && !has_s) {
    return Status::error(ErrorCode::kInvalidArgument,
                         path + ": --frame sform, but the file has no sform (sform_code " +
                             std::to_string(h.sform_code) + ")");
  }
  if (frame == NiftiFrame::kQform && !has_q) {
    return Status::error(ErrorCode::kInvalidArgument,
                         path + ": --frame qform, but the file has no qform (qform_code " +
                             std::to_string(h.qform_code) + ")");
  }
  const bool use_s = frame == NiftiFrame::kSform || (frame == NiftiFrame::kAuto && has_s);
  const bool use_q = !use_s && has_q;

  NiftiPlacement out;
  Affine used;
  if (use_s) {
    auto a = sform_affine(h, path);
    if (!a) return a.status();
    used = *a;
    out.frame = FrameSource::kSform;
  } else if (use_q) {
    auto a = qform_affine(h, path);
    if (!a) return a.status();
    used = *a;
    out.frame = FrameSource::kQform;
  } else {
    VOXMESH_RETURN_IF_ERROR(check_pixdim(h, path, "(no qform or sform)"));
    used = pixdim_affine(h);
    out.frame = FrameSource::kPixdim;
  }
  auto g = geometry_of_affine(h, used, path, frame_source_name(out.frame));
  if (!g) return g.status();
  out.geometry = std::move(g).value();

  // The transform set but not used: say when it puts the image elsewhere.
  if (has_s && has_q) {
    auto other = use_s ? qform_affine(h, path) : sform_affine(h, path);
    const char* unused = use_s ? "qform" : "sform";
    if (!other) {
      out.warnings.push_back("the " + std::string(unused) +
                             " (not used) is invalid: " + other.status().message());
    } else {
      double mm = 0, degrees = 0;
      disagreement(used, *other, h.dim, &mm, &degrees);
      // float32 headers round rotations and offsets at about 1e-7 relative.
      if (mm > 1e-3 || degrees > 1e-3) {
        out.warnings.push_back(path + ": the sform (code " + std::to_string(h.sform_code) +
                               ") and the qform (code " + std::to_string(h.qform_code) +
                               ") disagree by up to " + num(mm, 4) + " mm and " + num(degrees, 4) +
                               " degrees; the image is placed by the " +
                               frame_source_name(out.frame) +
                               (use_s ? " (NIfTI standard, as nibabel/FSL/SimNIBS)" : "") +
                               ", --frame " + unused + " uses the " + unused);
      }
    }
  }
  return out;
}

}  // namespace voxmesh::io::detail
