// Reading: the raw header is read and validated first (nifti_header.h), the geometry is
// computed from it by the standard's precedence, the data size is compared with the file
// (truncated files are named so, before any memory check), and only then are the voxels
// read (by zlib, see read_nifti_voxels for why not by nifticlib).

#include "nifti_image_io.h"

#include <nifti2_io.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <new>
#include <vector>

#include "image_checks.h"
#include "label_conversion.h"
#include "nifti_header.h"
#include "voxmesh/io/atomic_file.h"

namespace voxmesh::io {

namespace {

namespace fs = std::filesystem;

// nifticlib prints its diagnostics to stderr unless its debug level is 0; its failures
// come back as null pointers and become one Status each here.
void quiet_nifticlib() {
  static std::once_flag once;
  std::call_once(once, [] { nifti_set_debug_level(0); });
}

struct NimDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NimPtr = std::unique_ptr<nifti_image, NimDeleter>;

Status convert_nifti_data(int datatype, const void* data, std::int64_t n, const std::string& path,
                          std::vector<Label>* labels) {
  switch (datatype) {
    case DT_UINT8:
      return convert_to_labels<std::uint8_t>(data, n, path, labels);
    case DT_INT8:
      return convert_to_labels<std::int8_t>(data, n, path, labels);
    case DT_UINT16:
      return convert_to_labels<std::uint16_t>(data, n, path, labels);
    case DT_INT16:
      return convert_to_labels<std::int16_t>(data, n, path, labels);
    case DT_UINT32:
      return convert_to_labels<std::uint32_t>(data, n, path, labels);
    case DT_INT32:
      return convert_to_labels<std::int32_t>(data, n, path, labels);
    case DT_UINT64:
      return convert_to_labels<std::uint64_t>(data, n, path, labels);
    case DT_INT64:
      return convert_to_labels<std::int64_t>(data, n, path, labels);
    case DT_FLOAT32:
      return convert_to_labels<float>(data, n, path, labels);
    case DT_FLOAT64:
      return convert_to_labels<double>(data, n, path, labels);
    default:
      break;
  }
  return Status::error(ErrorCode::kUnsupportedFormat,
                       path + ": voxel type " + std::to_string(datatype) + " is not supported");
}

template <class T>
void scale_into(const void* data, std::int64_t n, double slope, double inter, double* out) {
  const T* src = static_cast<const T*>(data);
  for (std::int64_t i = 0; i < n; ++i) out[i] = slope * static_cast<double>(src[i]) + inter;
}

// value = scl_slope * stored + scl_inter, in double (NaN and Inf survive, and are
// refused with their counts by convert_to_labels).
Status scale_nifti_data(int datatype, const void* data, std::int64_t n, double slope, double inter,
                        std::vector<double>* out) {
  out->resize(static_cast<std::size_t>(n));
  switch (datatype) {
    case DT_UINT8:
      scale_into<std::uint8_t>(data, n, slope, inter, out->data());
      break;
    case DT_INT8:
      scale_into<std::int8_t>(data, n, slope, inter, out->data());
      break;
    case DT_UINT16:
      scale_into<std::uint16_t>(data, n, slope, inter, out->data());
      break;
    case DT_INT16:
      scale_into<std::int16_t>(data, n, slope, inter, out->data());
      break;
    case DT_UINT32:
      scale_into<std::uint32_t>(data, n, slope, inter, out->data());
      break;
    case DT_INT32:
      scale_into<std::int32_t>(data, n, slope, inter, out->data());
      break;
    case DT_UINT64:
      scale_into<std::uint64_t>(data, n, slope, inter, out->data());
      break;
    case DT_INT64:
      scale_into<std::int64_t>(data, n, slope, inter, out->data());
      break;
    case DT_FLOAT32:
      scale_into<float>(data, n, slope, inter, out->data());
      break;
    case DT_FLOAT64:
      scale_into<double>(data, n, slope, inter, out->data());
      break;
    default:
      return Status::error(ErrorCode::kUnsupportedFormat,
                           "voxel type " + std::to_string(datatype) + " is not supported");
  }
  return Status::ok();
}

// The voxels are read here, not by nifti_image_read: nifticlib's nifti_read_buffer
// silently replaces NaN and Inf float voxels by 0 (deleting tissue), and they must be
// counted and refused instead. zlib's gz* functions read .gz and plain files alike.
Result<std::vector<unsigned char>> read_nifti_voxels(const std::string& path,
                                                     const detail::NiftiHeader& h,
                                                     std::int64_t nbytes) {
  std::string data_file = path;
  if (h.two_file) {
    char* img = nifti_findimgname(path.c_str(),
                                  h.version == 2 ? NIFTI_FTYPE_NIFTI2_2 : NIFTI_FTYPE_NIFTI1_2);
    if (img == nullptr) {
      return Status::error(ErrorCode::kCorruptFile,
                           "the voxel data file (.img) of " + path + " is missing");
    }
    data_file = img;
    std::free(img);
  }
  const bool swap = h.swapped;
  std::vector<unsigned char> out;
  try {
    out.resize(static_cast<std::size_t>(nbytes));
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory to read " + path + " (" +
                                                   std::to_string(nbytes) + " bytes)");
  }
  gzFile gz = gzopen(data_file.c_str(), "rb");
  if (gz == nullptr) return Status::error(ErrorCode::kCorruptFile, "cannot open " + data_file);
  gzbuffer(gz, 1 << 20);
  const auto offset = static_cast<z_off_t>(h.vox_offset);
  bool ok = gzseek(gz, offset, SEEK_SET) == offset;
  std::int64_t done = 0;
  while (ok && done < nbytes) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::int64_t>(nbytes - done, 1 << 30));
    const int n = gzread(gz, out.data() + done, chunk);
    if (n <= 0) ok = false;
    done += std::max(n, 0);
  }
  gzclose(gz);
  if (!ok) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + " is truncated or damaged: its voxel data needs " +
                             std::to_string(nbytes) + " bytes, " + std::to_string(done) +
                             " could be read");
  }
  const int width = detail::nifti_bytes_per_voxel(h.datatype);
  if (swap && width > 1) {
    for (std::int64_t i = 0; i + width <= nbytes; i += width) {
      std::reverse(out.begin() + i, out.begin() + i + width);
    }
  }
  return out;
}

}  // namespace

Result<image::LabelImage> read_nifti_image(const std::string& path, const ReadImageOptions& options,
                                           ImageReadReport* report) {
  quiet_nifticlib();
  auto header = detail::read_nifti_header(path);
  if (!header) return header.status();
  const detail::NiftiHeader& h = *header;
  VOXMESH_RETURN_IF_ERROR(detail::validate_nifti_header(h, path));

  // 2-D images become one slice; more than three axes only when the extra ones hold a
  // single volume (writers often emit dim[4] = 1).
  if (h.dim[0] < 2) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " has 1 dimension: a label image must be 3-D (or 2-D)");
  }
  for (int i = 4; i <= h.dim[0]; ++i) {
    if (h.dim[i] != 1) {
      std::string dims;
      for (int d = 1; d <= h.dim[0]; ++d) dims += (d > 1 ? " x " : "") + std::to_string(h.dim[d]);
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path + " has " + std::to_string(h.dim[0]) + " dimensions (" + dims +
                               "): a label image must be 3-D (or 2-D, or 4-D with one volume)");
    }
  }

  auto placement = detail::nifti_placement(h, options.frame, path);
  if (!placement) return placement.status();
  const image::ImageGeometry& g = placement->geometry;
  const std::int64_t bytes = detail::nifti_bytes_per_voxel(h.datatype);
  std::int64_t nvox = 0;
  if (__builtin_mul_overflow(g.size()[0], g.size()[1], &nvox) ||
      __builtin_mul_overflow(nvox, g.size()[2], &nvox)) {
    nvox = -1;
  }
  // Truncation before memory: a header claiming far more data than the file holds is a
  // damaged file, not a big one.
  if (nvox > 0 && nvox <= detail::kMaxVoxels) {
    VOXMESH_RETURN_IF_ERROR(
        detail::check_nifti_data(path, nvox, static_cast<std::int64_t>(h.vox_offset), bytes));
  }
  const bool scaled = h.scl_slope != 0 && (h.scl_slope != 1 || h.scl_inter != 0);
  VOXMESH_RETURN_IF_ERROR(detail::check_image_size(g.size(), bytes + (scaled ? 8 : 0), path));

  auto voxels = read_nifti_voxels(path, h, nvox * bytes);
  if (!voxels) return voxels.status();
  std::vector<Label> labels;
  if (scaled) {
    std::vector<double> values;
    VOXMESH_RETURN_IF_ERROR(
        scale_nifti_data(h.datatype, voxels->data(), nvox, h.scl_slope, h.scl_inter, &values));
    voxels->clear();
    voxels->shrink_to_fit();
    VOXMESH_RETURN_IF_ERROR(convert_to_labels<double>(values.data(), nvox, path, &labels));
  } else {
    VOXMESH_RETURN_IF_ERROR(convert_nifti_data(h.datatype, voxels->data(), nvox, path, &labels));
  }
  if (report != nullptr) {
    report->frame = placement->frame;
    report->warnings = placement->warnings;
  }
  return image::LabelImage(g, std::move(labels));
}

Status write_nifti_image(const image::LabelImage& image, const std::string& path) {
  quiet_nifticlib();
  const image::ImageGeometry& g = image.geometry();
  const Label max_label = *std::max_element(image.labels().begin(), image.labels().end());
  const int datatype = max_label <= 255 ? DT_UINT8 : DT_UINT16;
  const int64_t dims[8] = {3, g.size()[0], g.size()[1], g.size()[2], 1, 1, 1, 1};
  NimPtr nim(nifti_make_new_nim(dims, datatype, 1));
  if (!nim || nim->data == nullptr) {
    return Status::error(ErrorCode::kTooLarge,
                         "cannot write " + path + ": not enough memory for the NIfTI image");
  }
  const std::size_t n = image.labels().size();
  if (datatype == DT_UINT8) {
    auto* dst = static_cast<std::uint8_t*>(nim->data);
    for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<std::uint8_t>(image.labels()[i]);
  } else {
    std::memcpy(nim->data, image.labels().data(), n * sizeof(Label));
  }

  // LPS -> RAS: negate the first two rows. sform and qform carry the same transform.
  const Eigen::Matrix3d lin = g.index_to_physical_matrix();
  nifti_dmat44 m{};
  for (int r = 0; r < 3; ++r) {
    const double sign = r < 2 ? -1.0 : 1.0;
    for (int c = 0; c < 3; ++c) m.m[r][c] = sign * lin(r, c);
    m.m[r][3] = sign * g.origin()[r];
  }
  m.m[3][3] = 1;
  nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  nim->sto_xyz = m;
  nim->sto_ijk = nifti_dmat44_inverse(m);
  double dx = 0, dy = 0, dz = 0;
  nifti_dmat44_to_quatern(m, &nim->quatern_b, &nim->quatern_c, &nim->quatern_d, &nim->qoffset_x,
                          &nim->qoffset_y, &nim->qoffset_z, &dx, &dy, &dz, &nim->qfac);
  nim->qto_xyz = m;
  nim->qto_ijk = nim->sto_ijk;
  nim->dx = nim->pixdim[1] = g.spacing()[0];
  nim->dy = nim->pixdim[2] = g.spacing()[1];
  nim->dz = nim->pixdim[3] = g.spacing()[2];
  nim->pixdim[0] = nim->qfac;
  nim->xyz_units = NIFTI_UNITS_MM;

  AtomicFile file(path, AtomicFile::TempLayout::kDirectory);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  if (nifti_set_filenames(nim.get(), file.temp_path().c_str(), 0, 1) != 0) {
    return Status::error(ErrorCode::kIoError,
                         "cannot write " + path + ": nifticlib does not accept the file name");
  }
  nifti_image_write(nim.get());
  // nifti_image_write reports nothing: check that the files it should write are there.
  for (const char* name : {nim->fname, nim->iname}) {
    std::error_code ec;
    if (name == nullptr || !fs::exists(name, ec) || fs::file_size(name, ec) == 0 || ec) {
      return Status::error(ErrorCode::kIoError, "cannot write " + path + " (nifticlib failed)");
    }
  }
  return file.commit();
}

}  // namespace voxmesh::io
