#include "voxmesh/itk/bridge.h"

#include <algorithm>
#include <array>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/itk/exception.h"

namespace voxmesh::itk_bridge {

namespace {

using ImageBase3 = itk::ImageBase<3>;

std::string size_text(const ImageBase3::SizeType& size) {
  return std::to_string(size[0]) + " x " + std::to_string(size[1]) + " x " +
         std::to_string(size[2]);
}

std::string index_text(const ImageBase3::IndexType& index) {
  return "(" + std::to_string(index[0]) + ", " + std::to_string(index[1]) + ", " +
         std::to_string(index[2]) + ")";
}

template <class ItkImage, class Values>
Result<typename ItkImage::Pointer> new_itk_image(const image::ImageGeometry& geometry,
                                                 const Values& values) {
  const std::int64_t n = static_cast<std::int64_t>(values.size());
  if (n != geometry.num_voxels() || n == 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot convert to an ITK image: the image holds " + std::to_string(n) +
                             " values for " + std::to_string(geometry.num_voxels()) + " voxels");
  }
  typename ItkImage::Pointer out = ItkImage::New();
  VOXMESH_RETURN_IF_ERROR(set_geometry(geometry, out.GetPointer()));
  try {
    out->Allocate();
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge,
                         "not enough memory for an ITK image of " + std::to_string(n) + " voxels");
  } catch (const itk::ExceptionObject& e) {
    return Status::error(
        ErrorCode::kTooLarge,
        "cannot allocate an ITK image of " + std::to_string(n) + " voxels: " + exception_reason(e));
  }
  std::copy(values.begin(), values.end(), out->GetBufferPointer());
  return out;
}

// The pixels of the whole image, x fastest (ITK's buffer order for a fully buffered
// region).
template <class ItkImage>
Result<std::vector<typename ItkImage::PixelType>> copy_pixels(const ItkImage& image,
                                                              std::int64_t n) {
  const auto& largest = image.GetLargestPossibleRegion();
  const auto& buffered = image.GetBufferedRegion();
  if (buffered != largest) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot convert an ITK image that buffers " +
                             size_text(buffered.GetSize()) + " pixels at " +
                             index_text(buffered.GetIndex()) + " of its " +
                             size_text(largest.GetSize()) + " at " +
                             index_text(largest.GetIndex()) + ": only whole images convert");
  }
  const auto* container = image.GetPixelContainer();
  const auto* src = image.GetBufferPointer();
  if (container == nullptr || src == nullptr || static_cast<std::int64_t>(container->Size()) < n) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "cannot convert an ITK image of " + size_text(largest.GetSize()) +
                             " pixels that has no pixel buffer (not allocated)");
  }
  try {
    return std::vector<typename ItkImage::PixelType>(src, src + n);
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory to copy an ITK image of " +
                                                   std::to_string(n) + " voxels");
  }
}

}  // namespace

Result<image::ImageGeometry> geometry_of(const itk::ImageBase<3>& image) {
  const auto& region = image.GetLargestPossibleRegion();
  std::array<std::int64_t, 3> size{};
  std::int64_t count = 1;
  for (unsigned a = 0; a < 3; ++a) {
    const itk::SizeValueType s = region.GetSize(a);
    if (s > static_cast<itk::SizeValueType>(std::numeric_limits<std::int64_t>::max())) {
      return Status::error(ErrorCode::kTooLarge, "ITK image size along axis " + std::to_string(a) +
                                                     " is " + std::to_string(s) +
                                                     ": beyond a 64-bit voxel index");
    }
    size[a] = static_cast<std::int64_t>(s);
    if (__builtin_mul_overflow(count, size[a], &count)) {
      return Status::error(ErrorCode::kTooLarge, "ITK image of " + size_text(region.GetSize()) +
                                                     " voxels overflows a 64-bit voxel count");
    }
  }
  Eigen::Vector3d spacing;
  Eigen::Vector3d origin;
  Eigen::Matrix3d direction;
  // Our index 0 is ITK's start index: a region that does not start at 0 moves the origin.
  const ImageBase3::IndexType& start = region.GetIndex();
  ImageBase3::PointType start_point = image.GetOrigin();
  if (start != ImageBase3::IndexType::Filled(0)) {
    image.TransformIndexToPhysicalPoint(start, start_point);
  }
  for (unsigned a = 0; a < 3; ++a) {
    spacing[a] = image.GetSpacing()[a];
    origin[a] = start_point[a];
    for (unsigned b = 0; b < 3; ++b) direction(a, b) = image.GetDirection()(a, b);
  }
  return image::ImageGeometry::create(size, spacing, origin, direction);
}

Status set_geometry(const image::ImageGeometry& geometry, itk::ImageBase<3>* image) {
  ImageBase3::RegionType region;  // index 0
  ImageBase3::SpacingType spacing;
  ImageBase3::PointType origin;
  ImageBase3::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    region.SetSize(a, static_cast<itk::SizeValueType>(geometry.size()[a]));
    spacing[a] = geometry.spacing()[a];
    origin[a] = geometry.origin()[a];
    for (unsigned b = 0; b < 3; ++b) direction(a, b) = geometry.direction()(a, b);
  }
  try {
    image->SetRegions(region);
    image->SetSpacing(spacing);
    image->SetOrigin(origin);
    image->SetDirection(direction);
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kInvalidGeometry,
                         "ITK refuses the image geometry: " + exception_reason(e));
  }
  return Status::ok();
}

Result<image::ImageGeometry> geometry_of_header(const itk::ImageIOBase& io) {
  const unsigned nd = std::min(io.GetNumberOfDimensions(), 3u);
  std::array<std::int64_t, 3> size{1, 1, 1};
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  for (unsigned a = 0; a < nd; ++a) {
    const itk::SizeValueType dim = io.GetDimensions(a);
    if (dim == 0 ||
        dim > static_cast<itk::SizeValueType>(std::numeric_limits<std::int64_t>::max())) {
      return Status::error(ErrorCode::kCorruptFile, "image size along axis " + std::to_string(a) +
                                                        " is " + std::to_string(dim));
    }
    size[a] = static_cast<std::int64_t>(dim);
    spacing[a] = io.GetSpacing(a);
    origin[a] = io.GetOrigin(a);
    const std::vector<double> column = io.GetDirection(a);
    for (unsigned r = 0; r < nd && r < column.size(); ++r) direction(r, a) = column[r];
  }
  return image::ImageGeometry::create(size, spacing, origin, direction);
}

Result<ItkLabelImage::Pointer> to_itk(const image::LabelImage& image) {
  return new_itk_image<ItkLabelImage>(image.geometry(), image.labels());
}

Result<ItkScalarImage::Pointer> to_itk(const image::ScalarImage& image) {
  return new_itk_image<ItkScalarImage>(image.geometry(), image.values());
}

Result<image::LabelImage> from_itk(const ItkLabelImage& image) {
  auto geometry = geometry_of(image);
  if (!geometry) return geometry.status();
  auto labels = copy_pixels(image, geometry->num_voxels());
  if (!labels) return labels.status();
  return image::LabelImage(std::move(geometry).value(), std::move(labels).value());
}

Result<image::ScalarImage> from_itk(const ItkScalarImage& image) {
  auto geometry = geometry_of(image);
  if (!geometry) return geometry.status();
  auto values = copy_pixels(image, geometry->num_voxels());
  if (!values) return values.status();
  return image::ScalarImage::create(std::move(geometry).value(), std::move(values).value());
}

}  // namespace voxmesh::itk_bridge
