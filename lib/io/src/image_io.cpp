// Label images through ITK (NIfTI/Analyze, NRRD, MetaImage) and libvistaio (.v).
//
// Reading works on itk::ImageIOBase directly instead of itk::ImageFileReader: the header
// is read first (ReadImageInformation) and every property that makes the file unusable
// as a label image (dimension, components, voxel type, geometry, size) is refused before
// a single voxel buffer is allocated; only then is the raw buffer read, in its own
// component type, and converted to 16-bit labels with a range check.
//
// The ImageIO is chosen by extension, not by ITK's factory probing: the extension is the
// contract of image_io.h, a file named .nii.gz that is not NIfTI is then reported as a
// corrupt NIfTI file rather than silently read as something else, and no IO factory
// registration (which depends on how ITK was configured into the build) is needed.

#include "voxmesh/io/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

// ITK 5.2 from Debian bundles Eigen 3.3 ("itkeigen") and reaches it from itkImageIOBase.h;
// our headers bring the system Eigen 3.4 first, and the two cannot share one translation
// unit (same include guards, different macros). Pointing ITK at the system Eigen keeps a
// single Eigen here and everywhere else in the build (ITK's binaries expose no Eigen).
#define ITK_USE_SYSTEM_EIGEN
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageIOBase.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <zlib.h>

#include "label_conversion.h"
#include "vista_image.h"
#include "voxmesh/io/atomic_file.h"

namespace voxmesh::io {

namespace {

namespace fs = std::filesystem;

enum class Format { kUnknown, kNifti, kNrrd, kMeta, kVista };

std::string to_lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Lower-case extension with ".gz" kept together with the one before it (".nii.gz").
std::string lower_extension(const std::string& path) {
  const std::string name = to_lower(fs::path(path).filename().string());
  std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0) return "";
  if (name.compare(dot, std::string::npos, ".gz") == 0 && dot > 0) {
    std::size_t prev = name.rfind('.', dot - 1);
    if (prev != std::string::npos && prev != 0) return name.substr(prev);
  }
  return name.substr(dot);
}

Format format_of(const std::string& ext) {
  if (ext == ".nii" || ext == ".nii.gz" || ext == ".hdr" || ext == ".img" || ext == ".img.gz") {
    return Format::kNifti;
  }
  if (ext == ".nrrd" || ext == ".nhdr") return Format::kNrrd;
  if (ext == ".mha" || ext == ".mhd") return Format::kMeta;
  if (ext == ".v") return Format::kVista;
  return Format::kUnknown;
}

const char* format_name(Format f) {
  switch (f) {
    case Format::kNifti:
      return "NIfTI/Analyze";
    case Format::kNrrd:
      return "NRRD";
    case Format::kMeta:
      return "MetaImage";
    case Format::kVista:
      return "Vista";
    case Format::kUnknown:
      break;
  }
  return "unknown";
}

Status unknown_extension(const std::string& path) {
  return Status::error(ErrorCode::kUnsupportedFormat,
                       "cannot tell the image format of " + path + " from its extension \"" +
                           lower_extension(path) +
                           "\": use .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd or .v");
}

itk::ImageIOBase::Pointer make_itk_io(Format f) {
  switch (f) {
    case Format::kNifti:
      return itk::NiftiImageIO::New().GetPointer();
    case Format::kNrrd:
      return itk::NrrdImageIO::New().GetPointer();
    case Format::kMeta:
      return itk::MetaImageIO::New().GetPointer();
    default:
      return nullptr;
  }
}

// ITK descriptions span several lines with file/line context; the first line that says
// something is what a user needs.
std::string first_line(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::size_t b = line.find_first_not_of(" \t");
    if (b != std::string::npos) return line.substr(b);
  }
  return text;
}

std::string itk_reason(const itk::ExceptionObject& e) {
  const char* d = e.GetDescription();
  return first_line(d != nullptr && *d != '\0' ? std::string(d) : std::string(e.what()));
}

// Sizes and the product check shared with the Vista reader.
bool checked_product(const std::array<std::int64_t, 3>& size, std::int64_t* out) {
  std::int64_t n = 1;
  for (std::int64_t s : size) {
    if (s <= 0 || __builtin_mul_overflow(n, s, &n)) return false;
  }
  *out = n;
  return true;
}

Status convert_component(itk::IOComponentEnum type, const void* data, std::int64_t n,
                         const std::string& path, std::vector<Label>* labels) {
  using C = itk::IOComponentEnum;
  switch (type) {
    case C::UCHAR:
      return convert_to_labels<unsigned char>(data, n, path, labels);
    case C::CHAR:
      return convert_to_labels<signed char>(data, n, path, labels);
    case C::USHORT:
      return convert_to_labels<unsigned short>(data, n, path, labels);
    case C::SHORT:
      return convert_to_labels<short>(data, n, path, labels);
    case C::UINT:
      return convert_to_labels<unsigned int>(data, n, path, labels);
    case C::INT:
      return convert_to_labels<int>(data, n, path, labels);
    case C::ULONG:
      return convert_to_labels<unsigned long>(data, n, path, labels);
    case C::LONG:
      return convert_to_labels<long>(data, n, path, labels);
    case C::ULONGLONG:
      return convert_to_labels<unsigned long long>(data, n, path, labels);
    case C::LONGLONG:
      return convert_to_labels<long long>(data, n, path, labels);
    case C::FLOAT:
      return convert_to_labels<float>(data, n, path, labels);
    case C::DOUBLE:
      return convert_to_labels<double>(data, n, path, labels);
    default:
      break;
  }
  return Status::error(ErrorCode::kUnsupportedFormat,
                       path + ": voxel type " + itk::ImageIOBase::GetComponentTypeAsString(type) +
                           " is not supported for label images");
}

// ---- truncation checks -------------------------------------------------------------
// NIfTI (niftilib) fills missing voxel data with zeros and MetaImage (MetaIO) prints a
// message and keeps the partial buffer: neither tells ITK, so a truncated file would read
// "successfully". Before reading we therefore count the voxel bytes the file really holds
// and compare with what the header needs. NRRD (teem) detects short data itself.

Status truncated(const std::string& path, std::int64_t need, std::int64_t have) {
  return Status::error(ErrorCode::kCorruptFile,
                       path + " is truncated: its voxel data needs " + std::to_string(need) +
                           " bytes but the file holds " + std::to_string(have));
}

// Bytes a possibly gzip-compressed file decompresses to (its size when not compressed);
// kCorruptFile when the gzip stream is damaged or cut short.
Result<std::int64_t> content_size(const std::string& path) {
  std::error_code ec;
  const auto raw_size = fs::file_size(path, ec);
  if (ec) {
    return Status::error(ErrorCode::kCorruptFile, "cannot open " + path + ": " + ec.message());
  }
  gzFile gz = gzopen(path.c_str(), "rb");
  if (gz == nullptr) return Status::error(ErrorCode::kCorruptFile, "cannot open " + path);
  gzbuffer(gz, 1 << 20);
  // gzread passes uncompressed files through unchanged; no need to read those.
  if (gzdirect(gz) != 0) {
    gzclose(gz);
    return static_cast<std::int64_t>(raw_size);
  }
  std::vector<char> scratch(1 << 20);
  std::int64_t total = 0;
  int n = 0;
  while ((n = gzread(gz, scratch.data(), static_cast<unsigned>(scratch.size()))) > 0) total += n;
  int err = Z_OK;
  const char* msg = gzerror(gz, &err);
  const std::string reason = msg ? msg : "";
  gzclose(gz);
  if (n < 0 || (err != Z_OK && err != Z_STREAM_END)) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + " is damaged or truncated (gzip: " + reason + ")");
  }
  return total;
}

// Where a NIfTI-1/-2 (or Analyze) header puts the voxels and how wide they are on disk
// (which is not ITK's component type when scl_slope makes ITK report float).
struct NiftiLayout {
  std::int64_t vox_offset = -1;  // -1: header not recognised (ITK accepted it: no check)
  int bitpix = 0;
};

NiftiLayout nifti_layout(const std::string& header_path) {
  NiftiLayout out;
  gzFile gz = gzopen(header_path.c_str(), "rb");
  if (gz == nullptr) return out;
  unsigned char h[544] = {};
  const int n = gzread(gz, h, sizeof(h));
  gzclose(gz);
  if (n < 348) return out;
  auto u32 = [&](int at, bool swap) {
    std::uint32_t v;
    std::memcpy(&v, h + at, 4);
    return swap ? __builtin_bswap32(v) : v;
  };
  auto i16 = [&](int at, bool swap) {
    std::uint16_t v;
    std::memcpy(&v, h + at, 2);
    return static_cast<std::int16_t>(swap ? __builtin_bswap16(v) : v);
  };
  for (bool swap : {false, true}) {
    const std::uint32_t sizeof_hdr = u32(0, swap);
    if (sizeof_hdr == 348) {
      const std::uint32_t bits = u32(108, swap);
      float f;
      std::memcpy(&f, &bits, 4);
      if (std::isfinite(f) && f >= 0) out.vox_offset = static_cast<std::int64_t>(f);
      out.bitpix = i16(72, swap);
      return out;
    }
    if (sizeof_hdr == 540 && n >= 176) {
      std::uint64_t v;
      std::memcpy(&v, h + 168, 8);
      if (swap) v = __builtin_bswap64(v);
      out.vox_offset = static_cast<std::int64_t>(v);
      out.bitpix = i16(14, swap);
      return out;
    }
  }
  return out;
}

std::string with_extension(const std::string& path, const std::string& ext_lower,
                           const std::string& replacement) {
  return path.substr(0, path.size() - ext_lower.size()) + replacement;
}

Status check_nifti_data(const std::string& path, std::int64_t nvox, std::int64_t component_size) {
  const std::string ext = lower_extension(path);
  std::string header = path;
  std::string data = path;
  if (ext == ".hdr" || ext == ".img" || ext == ".img.gz") {
    // Analyze / NIfTI pair: header in .hdr, voxels in .img (maybe gzipped).
    header = with_extension(path, ext, ".hdr");
    if (ext == ".hdr") {
      data = with_extension(path, ext, ".img");
      if (!fs::exists(data) && fs::exists(data + ".gz")) data += ".gz";
    }
    if (!fs::exists(data)) {
      return Status::error(ErrorCode::kCorruptFile,
                           "the voxel data file " + data + " of " + path + " is missing");
    }
  }
  const NiftiLayout layout = nifti_layout(header);
  if (layout.vox_offset < 0) return Status::ok();
  const std::int64_t offset = layout.vox_offset;
  const std::int64_t data_bytes =
      layout.bitpix >= 8 ? nvox * (layout.bitpix / 8) : nvox * component_size;
  auto have = content_size(data);
  if (!have) return have.status();
  if (*have < offset + data_bytes) return truncated(path, offset + data_bytes, *have - offset);
  return Status::ok();
}

// Bytes a zlib (deflate) stream starting at `start` of `path` inflates to; kCorruptFile
// when the stream is damaged or ends early.
Result<std::int64_t> inflated_size(const std::string& path, std::int64_t start) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(start);
  z_stream z{};
  if (!in || inflateInit(&z) != Z_OK) {
    return Status::error(ErrorCode::kCorruptFile, "cannot read the compressed data of " + path);
  }
  std::vector<unsigned char> input(1 << 16), output(1 << 20);
  std::int64_t total = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (z.avail_in == 0) {
      in.read(reinterpret_cast<char*>(input.data()), static_cast<std::streamsize>(input.size()));
      z.avail_in = static_cast<uInt>(in.gcount());
      z.next_in = input.data();
      if (z.avail_in == 0) break;  // input exhausted before the end of the stream
    }
    z.next_out = output.data();
    z.avail_out = static_cast<uInt>(output.size());
    rc = inflate(&z, Z_NO_FLUSH);
    total += static_cast<std::int64_t>(output.size() - z.avail_out);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) break;
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + ": compressed voxel data is damaged or truncated");
  }
  return total;
}

Status check_meta_data(const std::string& path, std::int64_t data_bytes) {
  // The header is "Key = Value" lines; ElementDataFile is the last one.
  std::ifstream in(path, std::ios::binary);
  std::string line, data_file;
  bool compressed = false;
  std::int64_t header_size = 0;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string t) {
      const std::size_t b = t.find_first_not_of(" \t\r");
      const std::size_t e = t.find_last_not_of(" \t\r");
      return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
    };
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key == "CompressedData") compressed = to_lower(value) == "true";
    if (key == "HeaderSize") header_size = std::atoll(value.c_str());
    if (key == "ElementDataFile") {
      data_file = value;
      break;
    }
  }
  if (data_file.empty()) return Status::ok();  // ITK accepted it; nothing we can check
  std::int64_t start = 0;
  std::string data = path;
  if (data_file == "LOCAL") {
    start = static_cast<std::int64_t>(in.tellg());
    if (start < 0) return truncated(path, data_bytes, 0);
  } else {
    // Lists ("LIST") and printf-style patterns ("slice%03d.raw 1 64 1") of slice files:
    // left to MetaIO.
    if (data_file.compare(0, 4, "LIST") == 0 || data_file.find(' ') != std::string::npos ||
        data_file.find('%') != std::string::npos) {
      return Status::ok();
    }
    const fs::path p(data_file);
    data = (p.is_absolute() ? p : fs::path(path).parent_path() / p).string();
    if (!fs::exists(data)) {
      return Status::error(ErrorCode::kCorruptFile,
                           "the voxel data file " + data + " named by " + path + " is missing");
    }
    if (header_size > 0) start = header_size;
  }
  if (compressed) {
    auto have = inflated_size(data, start);
    if (!have) return have.status();
    if (*have < data_bytes) return truncated(path, data_bytes, *have);
    return Status::ok();
  }
  std::error_code ec;
  const std::int64_t size = static_cast<std::int64_t>(fs::file_size(data, ec));
  if (ec) {
    return Status::error(ErrorCode::kCorruptFile, "cannot open " + data + ": " + ec.message());
  }
  if (size - start < data_bytes) {
    return truncated(path, data_bytes, std::max<std::int64_t>(0, size - start));
  }
  return Status::ok();
}

Result<image::LabelImage> read_itk_image(const std::string& path, Format format) {
  itk::ImageIOBase::Pointer io = make_itk_io(format);
  const std::string kind = format_name(format);
  try {
    if (!io->CanReadFile(path.c_str())) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + " is not a readable " + kind + " file (bad or missing header)");
    }
    io->SetFileName(path);
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot read the " + kind + " header of " + path + ": " + itk_reason(e));
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot read the " + kind + " header of " + path + ": " + e.what());
  }

  // Dimension: 2-D images become one slice; a 4-D image is accepted when its fourth axis
  // holds a single volume (NIfTI writers often emit dim[4] = 1).
  const unsigned ndims = io->GetNumberOfDimensions();
  if (ndims < 2 || ndims > 4 || (ndims == 4 && io->GetDimensions(3) != 1)) {
    std::string dims;
    for (unsigned d = 0; d < ndims; ++d) {
      dims += (d ? " x " : "") + std::to_string(io->GetDimensions(d));
    }
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " has " + std::to_string(ndims) + " dimensions (" + dims +
                             "): a label image must be 3-D (or 2-D, or 4-D with one volume)");
  }
  if (io->GetNumberOfComponents() != 1) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " has " + std::to_string(io->GetNumberOfComponents()) +
                             " components per voxel (" +
                             itk::ImageIOBase::GetPixelTypeAsString(io->GetPixelType()) +
                             "): a label image has one value per voxel");
  }
  const itk::IOComponentEnum component = io->GetComponentType();
  const std::size_t component_size = io->GetComponentSize();
  if (component == itk::IOComponentEnum::UNKNOWNCOMPONENTTYPE || component_size == 0 ||
      component_size > 8) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + ": voxel type " +
                             itk::ImageIOBase::GetComponentTypeAsString(component) +
                             " is not supported for label images");
  }

  const unsigned nd = std::min(ndims, 3u);
  std::array<std::int64_t, 3> size{1, 1, 1};
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  for (unsigned a = 0; a < nd; ++a) {
    const itk::SizeValueType dim = io->GetDimensions(a);
    if (dim == 0 ||
        dim > static_cast<itk::SizeValueType>(std::numeric_limits<std::int64_t>::max())) {
      return Status::error(
          ErrorCode::kCorruptFile,
          path + ": image size along axis " + std::to_string(a) + " is " + std::to_string(dim));
    }
    size[a] = static_cast<std::int64_t>(dim);
    spacing[a] = io->GetSpacing(a);
    origin[a] = io->GetOrigin(a);
    const std::vector<double> column = io->GetDirection(a);
    for (unsigned r = 0; r < nd && r < column.size(); ++r) direction(r, a) = column[r];
  }
  auto geometry = image::ImageGeometry::create(size, spacing, origin, direction);
  if (!geometry) {
    return Status::error(ErrorCode::kInvalidGeometry, path + ": " + geometry.status().message());
  }
  VOXMESH_RETURN_IF_ERROR(
      detail::check_image_size(size, static_cast<std::int64_t>(component_size), path));
  const std::int64_t nvox = geometry->num_voxels();
  const std::int64_t data_bytes = nvox * static_cast<std::int64_t>(component_size);
  if (format == Format::kNifti) {
    VOXMESH_RETURN_IF_ERROR(
        check_nifti_data(path, nvox, static_cast<std::int64_t>(component_size)));
  }
  if (format == Format::kMeta) VOXMESH_RETURN_IF_ERROR(check_meta_data(path, data_bytes));

  // The raw buffer in the file's own component type. Undecodable data (and short NRRD
  // data) make ITK throw, which becomes kCorruptFile; short NIfTI/MetaImage data, which
  // ITK would not notice, were refused just above.
  std::vector<unsigned char> buffer;
  try {
    buffer.resize(static_cast<std::size_t>(nvox) * component_size);
    itk::ImageIORegion region(ndims);
    for (unsigned d = 0; d < ndims; ++d) {
      region.SetIndex(d, 0);
      region.SetSize(d, io->GetDimensions(d));
    }
    io->SetIORegion(region);
    io->Read(buffer.data());
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kCorruptFile, "cannot read the voxel data of " + path +
                                                      " (truncated or damaged?): " + itk_reason(e));
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory to read " + path + " (" +
                                                   std::to_string(nvox) + " voxels)");
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot read the voxel data of " + path + ": " + e.what());
  }

  std::vector<Label> labels;
  VOXMESH_RETURN_IF_ERROR(convert_component(component, buffer.data(), nvox, path, &labels));
  return image::LabelImage(std::move(geometry).value(), std::move(labels));
}

template <class T>
Status write_itk_typed(const image::LabelImage& image, const std::string& path, Format format,
                       bool compress) {
  using ImageType = itk::Image<T, 3>;
  const auto& g = image.geometry();
  typename ImageType::Pointer itk_image = ImageType::New();
  typename ImageType::RegionType region;
  typename ImageType::SpacingType spacing;
  typename ImageType::PointType origin;
  typename ImageType::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    region.SetSize(a, static_cast<itk::SizeValueType>(g.size()[a]));
    spacing[a] = g.spacing()[a];
    origin[a] = g.origin()[a];
    for (unsigned b = 0; b < 3; ++b) direction(a, b) = g.direction()(a, b);
  }
  itk_image->SetRegions(region);
  itk_image->SetSpacing(spacing);
  itk_image->SetOrigin(origin);
  itk_image->SetDirection(direction);
  const std::size_t n = image.labels().size();
  if constexpr (std::is_same_v<T, Label>) {
    // Same pixel type: let ITK read our array in place instead of copying it.
    itk_image->GetPixelContainer()->SetImportPointer(const_cast<T*>(image.labels().data()), n,
                                                     false);
  } else {
    itk_image->Allocate();
    T* dst = itk_image->GetBufferPointer();
    for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<T>(image.labels()[i]);
  }

  AtomicFile file(path, AtomicFile::TempLayout::kDirectory);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  try {
    auto writer = itk::ImageFileWriter<ImageType>::New();
    writer->SetImageIO(make_itk_io(format));
    writer->SetFileName(file.temp_path());
    writer->SetInput(itk_image);
    writer->SetUseCompression(compress);
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": " + itk_reason(e));
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": " + e.what());
  }
  return file.commit();
}

}  // namespace

namespace detail {

std::int64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::int64_t value = 0;
  std::string unit;
  while (in >> key >> value) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return value * 1024;  // the kernel reports kB
  }
  return -1;
}

Status check_image_size(const std::array<std::int64_t, 3>& size,
                        std::int64_t buffer_bytes_per_voxel, const std::string& path) {
  const std::string dims =
      std::to_string(size[0]) + " x " + std::to_string(size[1]) + " x " + std::to_string(size[2]);
  std::int64_t nvox = 0;
  if (!checked_product(size, &nvox)) {
    return Status::error(ErrorCode::kTooLarge,
                         path + ": image dimensions " + dims + " overflow a 64-bit voxel count");
  }
  if (nvox > kMaxVoxels) {
    return Status::error(ErrorCode::kTooLarge, path + ": image of " + dims + " = " +
                                                   std::to_string(nvox) +
                                                   " voxels exceeds the limit of " +
                                                   std::to_string(kMaxVoxels) + " voxels");
  }
  // Labels take 2 bytes per voxel; the read buffer comes on top while converting.
  const std::int64_t need =
      nvox * (static_cast<std::int64_t>(sizeof(Label)) + buffer_bytes_per_voxel);
  const std::int64_t avail = available_memory_bytes();
  if (avail >= 0 && need > avail) {
    return Status::error(ErrorCode::kTooLarge, path + ": reading " + dims + " voxels needs " +
                                                   std::to_string(need >> 20) + " MiB but only " +
                                                   std::to_string(avail >> 20) +
                                                   " MiB of memory is available");
  }
  return Status::ok();
}

}  // namespace detail

Result<image::LabelImage> read_label_image(const std::string& path) {
  const Format format = format_of(lower_extension(path));
  if (format == Format::kUnknown) return unknown_extension(path);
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
  if (format == Format::kVista) return read_vista_image(path);
  return read_itk_image(path, format);
}

Status write_label_image(const image::LabelImage& image, const std::string& path) {
  const std::string ext = lower_extension(path);
  const Format format = format_of(ext);
  if (format == Format::kUnknown) return unknown_extension(path);
  if (image.num_voxels() != image.geometry().num_voxels() || image.num_voxels() == 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot write " + path + ": the image holds " +
                             std::to_string(image.num_voxels()) + " labels for " +
                             std::to_string(image.geometry().num_voxels()) + " voxels");
  }
  if (format == Format::kVista) return write_vista_image(image, path);
  const Label max_label = *std::max_element(image.labels().begin(), image.labels().end());
  // NIfTI compresses by its .gz extension alone; NRRD and MetaImage have a compressed and
  // a raw flavour, and the detached-header forms (.nhdr, .mhd) stay raw so that their
  // data file is usable by tools that only read raw.
  const bool compress = ext == ".nii.gz" || ext == ".nrrd" || ext == ".mha";
  if (max_label <= 255) return write_itk_typed<std::uint8_t>(image, path, format, compress);
  return write_itk_typed<std::uint16_t>(image, path, format, compress);
}

}  // namespace voxmesh::io
