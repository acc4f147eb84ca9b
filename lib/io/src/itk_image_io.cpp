// NRRD and MetaImage. (NIfTI goes through nifticlib: nifti_image_io.h.)
//
// Reading works on itk::ImageIOBase directly instead of itk::ImageFileReader: the header
// is read first (ReadImageInformation) and every property that makes the file unusable
// as a label image (dimension, components, voxel type, geometry, size) is refused before
// a single voxel buffer is allocated; only then is the raw buffer read, in its own
// component type, and converted to 16-bit labels with a range check.
//
// The ImageIO is chosen by extension (image_format.h), not by ITK's factory probing, so
// no IO factory registration (which depends on how ITK was configured into the build) is
// needed.

#include "itk_image_io.h"

#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageIOBase.h>
#include <itkMetaImageIO.h>
#include <itkNrrdImageIO.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "image_checks.h"
#include "label_conversion.h"
#include "text_header_checks.h"
#include "voxmesh/io/atomic_file.h"
#include "voxmesh/itk/bridge.h"
#include "voxmesh/itk/exception.h"

namespace voxmesh::io {

namespace {

itk::ImageIOBase::Pointer make_itk_io(ImageFormat f) {
  switch (f) {
    case ImageFormat::kNrrd:
      return itk::NrrdImageIO::New().GetPointer();
    case ImageFormat::kMeta:
      return itk::MetaImageIO::New().GetPointer();
    default:
      return nullptr;
  }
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

template <class T>
Status write_itk_typed(const image::LabelImage& image, const std::string& path, ImageFormat format,
                       bool compress) {
  using ImageType = itk::Image<T, 3>;
  typename ImageType::Pointer itk_image = ImageType::New();
  VOXMESH_RETURN_IF_ERROR(itk_bridge::set_geometry(image.geometry(), itk_image.GetPointer()));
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
    return Status::error(ErrorCode::kIoError,
                         "cannot write " + path + ": " + itk_bridge::exception_reason(e));
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": " + e.what());
  }
  return file.commit();
}

}  // namespace

Result<image::LabelImage> read_itk_image(const std::string& path, ImageFormat format) {
  itk::ImageIOBase::Pointer io = make_itk_io(format);
  const std::string kind = format_name(format);
  if (io == nullptr) {
    return Status::error(ErrorCode::kUnsupportedFormat, path + ": not a NRRD or MetaImage file");
  }
  // Non-finite geometry numbers never reach ITK or VNL.
  VOXMESH_RETURN_IF_ERROR(format == ImageFormat::kNrrd ? detail::check_nrrd_header_numbers(path)
                                                       : detail::check_meta_header_numbers(path));
  // Header flaws that crash or stall the ITK/teem/MetaIO parsers are refused first.
  if (format == ImageFormat::kMeta) VOXMESH_RETURN_IF_ERROR(detail::check_meta_header(path));
  if (format == ImageFormat::kNrrd) VOXMESH_RETURN_IF_ERROR(detail::check_nrrd_header(path));
  try {
    if (!io->CanReadFile(path.c_str())) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + " is not a readable " + kind + " file (bad or missing header)");
    }
    io->SetFileName(path);
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kCorruptFile, "cannot read the " + kind + " header of " + path +
                                                      ": " + itk_bridge::exception_reason(e));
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
  // GetComponentSize throws for an unknown type (a MetaImage header without a valid
  // ElementType passes ReadImageInformation), so it is asked only for a known one.
  const std::size_t component_size =
      component == itk::IOComponentEnum::UNKNOWNCOMPONENTTYPE ? 0 : io->GetComponentSize();
  if (component_size == 0 || component_size > 8) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + ": voxel type " +
                             itk::ImageIOBase::GetComponentTypeAsString(component) +
                             " is not supported for label images");
  }

  // The geometry of the first three axes (a 2-D image is one slice of a 3-D one).
  auto geometry = itk_bridge::geometry_of_header(*io);
  if (!geometry) {
    return Status::error(geometry.status().code(), path + ": " + geometry.status().message());
  }
  // Truncation before memory: a header claiming far more data than the file holds is a
  // damaged file, not a big one. (Counts that overflow or exceed the voxel limit are left
  // to check_image_size.)
  std::int64_t nvox = 0, data_bytes = 0;
  const auto& size = geometry->size();
  const bool countable = !__builtin_mul_overflow(size[0], size[1], &nvox) &&
                         !__builtin_mul_overflow(nvox, size[2], &nvox) &&
                         nvox <= detail::kMaxVoxels;
  if (countable) {
    data_bytes = nvox * static_cast<std::int64_t>(component_size);
    if (format == ImageFormat::kMeta) {
      VOXMESH_RETURN_IF_ERROR(detail::check_meta_data(path, data_bytes));
    } else {
      VOXMESH_RETURN_IF_ERROR(detail::check_nrrd_data(path, data_bytes, nvox));
    }
  }
  VOXMESH_RETURN_IF_ERROR(
      detail::check_image_size(geometry->size(), static_cast<std::int64_t>(component_size), path));

  // The raw buffer in the file's own component type. Undecodable data (and short NRRD
  // data) make ITK throw, which becomes kCorruptFile; short raw data was refused above.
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
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot read the voxel data of " + path +
                             " (truncated or damaged?): " + itk_bridge::exception_reason(e));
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

Status write_itk_image(const image::LabelImage& image, const std::string& path, ImageFormat format,
                       bool compress) {
  const Label max_label = *std::max_element(image.labels().begin(), image.labels().end());
  if (max_label <= 255) return write_itk_typed<std::uint8_t>(image, path, format, compress);
  return write_itk_typed<std::uint16_t>(image, path, format, compress);
}

}  // namespace voxmesh::io
