// ScalarImage: a value type holding geometry + one float per voxel, x fastest:
// flat index = i + nx * (j + ny * k), as in LabelImage. For continuous fields sampled at
// the voxel centres of an image grid, e.g. the signed distance maps (mm) registration
// works on.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/geometry.h"

namespace voxmesh::image {

class ScalarImage {
 public:
  ScalarImage() = default;
  // Allocates size[0]*size[1]*size[2] values, all `fill`.
  explicit ScalarImage(ImageGeometry geometry, float fill = 0.0f);
  // kInvalidArgument unless values.size() == geometry.num_voxels(): a field is never
  // padded or cut to fit its grid.
  static Result<ScalarImage> create(ImageGeometry geometry, std::vector<float> values);

  const ImageGeometry& geometry() const { return geometry_; }
  const std::array<std::int64_t, 3>& size() const { return geometry_.size(); }
  std::int64_t num_voxels() const { return static_cast<std::int64_t>(values_.size()); }

  std::int64_t flat_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + size()[0] * (j + size()[1] * k);
  }
  float at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return values_[flat_index(i, j, k)];
  }
  float& at(std::int64_t i, std::int64_t j, std::int64_t k) { return values_[flat_index(i, j, k)]; }
  // num_voxels() values in flat-index order. The array itself is not handed out mutable,
  // so its length always matches the geometry.
  const std::vector<float>& values() const { return values_; }
  float* data() { return values_.data(); }

 private:
  ScalarImage(ImageGeometry geometry, std::vector<float> values)
      : geometry_(std::move(geometry)), values_(std::move(values)) {}

  ImageGeometry geometry_;
  std::vector<float> values_;
};

}  // namespace voxmesh::image
