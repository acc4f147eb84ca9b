#include "voxmesh/itk/distance_map.h"

#include <itkSignedMaurerDistanceMapImageFilter.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/itk/bridge.h"
#include "voxmesh/itk/exception.h"

namespace voxmesh::itk_bridge {

namespace {

using itk_bridge::ItkLabelImage;
using itk_bridge::ItkScalarImage;

// The Maurer map (mm, negative inside) of the non-zero voxels of `binary`.
Result<std::vector<float>> maurer(const image::LabelImage& binary) {
  auto itk_image = itk_bridge::to_itk(binary);
  if (!itk_image) return itk_image.status();
  using Filter = itk::SignedMaurerDistanceMapImageFilter<ItkLabelImage, ItkScalarImage>;
  auto filter = Filter::New();
  filter->SetInput(itk_image.value());
  filter->SetBackgroundValue(0);
  filter->SetUseImageSpacing(true);
  filter->SetSquaredDistance(false);
  filter->SetInsideIsPositive(false);
  filter->SetNumberOfWorkUnits(1);  // deterministic, and the machine's cores are the caller's
  try {
    filter->Update();
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory for a distance map of " +
                                                   std::to_string(binary.num_voxels()) + " voxels");
  } catch (const itk::ExceptionObject& e) {
    return Status::error(ErrorCode::kInternal,
                         "distance map failed: " + itk_bridge::exception_reason(e));
  }
  auto result = itk_bridge::from_itk(*filter->GetOutput());
  if (!result) return result.status();
  return result->values();
}

}  // namespace

LabelBox label_box(const image::LabelImage& image, Label label) {
  LabelBox box;
  box.lo = image.size();
  const auto& n = image.size();
  const auto& labels = image.labels();
  std::int64_t flat = 0;
  for (std::int64_t k = 0; k < n[2]; ++k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i, ++flat) {
        if (labels[flat] != label) continue;
        ++box.count;
        const std::int64_t ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          box.lo[a] = std::min(box.lo[a], ijk[a]);
          box.hi[a] = std::max(box.hi[a], ijk[a]);
        }
      }
    }
  }
  if (box.count == 0) return LabelBox{};
  return box;
}

Status DistanceMapOptions::validate() const {
  if (!std::isfinite(margin_mm) || margin_mm < 0 || margin_mm > 100) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "distance map margin must be in [0, 100] mm, got " + std::to_string(margin_mm));
  }
  return Status::ok();
}

Result<image::ScalarImage> signed_distance_map(const image::LabelImage& image, Label label,
                                               const DistanceMapOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const LabelBox box = label_box(image, label);
  if (box.count == 0) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "label " + std::to_string(label) + " is not in the segmentation");
  }
  const auto& geometry = image.geometry();
  // The crop: the box grown by the margin (at least one voxel, so the contour is inside).
  std::array<std::int64_t, 3> lo{}, size{};
  for (int a = 0; a < 3; ++a) {
    const auto pad =
        static_cast<std::int64_t>(std::ceil(options.margin_mm / geometry.spacing()[a])) + 1;
    lo[a] = box.lo[a] - pad;
    size[a] = box.hi[a] - box.lo[a] + 1 + 2 * pad;
  }
  const Eigen::Vector3d origin = geometry.index_to_physical(Eigen::Vector3d(
      static_cast<double>(lo[0]), static_cast<double>(lo[1]), static_cast<double>(lo[2])));
  auto crop_geometry =
      image::ImageGeometry::create(size, geometry.spacing(), origin, geometry.direction());
  if (!crop_geometry) return crop_geometry.status();
  const double count =
      static_cast<double>(size[0]) * static_cast<double>(size[1]) * static_cast<double>(size[2]);
  if (count > 2147483647.0) {
    return Status::error(ErrorCode::kTooLarge, "distance map grid too large");
  }
  image::LabelImage object(crop_geometry.value());
  const auto& n = image.size();
  std::int64_t flat = 0;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i, ++flat) {
        const std::int64_t si = lo[0] + i, sj = lo[1] + j, sk = lo[2] + k;
        const bool in_image = si >= 0 && sj >= 0 && sk >= 0 && si < n[0] && sj < n[1] && sk < n[2];
        object.labels()[flat] = in_image && image.at(si, sj, sk) == label ? 1 : 0;
      }
    }
  }
  auto values = face_signed_distance(object);
  if (!values) return values.status();
  return image::ScalarImage::create(crop_geometry.value(), std::move(values).value());
}

Result<std::vector<float>> face_signed_distance(const image::LabelImage& mask) {
  image::LabelImage background(mask.geometry());
  for (std::size_t q = 0; q < mask.labels().size(); ++q) {
    background.labels()[q] = mask.labels()[q] != 0 ? 0 : 1;
  }
  auto d_object = maurer(mask);
  if (!d_object) return d_object.status();
  auto d_background = maurer(background);
  if (!d_background) return d_background.status();
  std::vector<float> values(d_object->size());
  for (std::size_t q = 0; q < values.size(); ++q) {
    values[q] = 0.5f * ((*d_object)[q] - (*d_background)[q]);
  }
  return values;
}

}  // namespace voxmesh::itk_bridge
