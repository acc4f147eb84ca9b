// LabelImage: a value type holding geometry + one 16-bit label per voxel, x fastest:
// flat index = i + nx * (j + ny * k).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/image/geometry.h"

namespace voxmesh::image {

class LabelImage {
 public:
  LabelImage() = default;
  // Allocates size[0]*size[1]*size[2] labels, all background.
  explicit LabelImage(ImageGeometry geometry);
  LabelImage(ImageGeometry geometry, std::vector<Label> labels);  // labels.size() must match

  const ImageGeometry& geometry() const { return geometry_; }
  const std::array<std::int64_t, 3>& size() const { return geometry_.size(); }
  std::int64_t num_voxels() const { return static_cast<std::int64_t>(labels_.size()); }

  std::int64_t flat_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + size()[0] * (j + size()[1] * k);
  }
  Label at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return labels_[flat_index(i, j, k)];
  }
  Label& at(std::int64_t i, std::int64_t j, std::int64_t k) { return labels_[flat_index(i, j, k)]; }
  const std::vector<Label>& labels() const { return labels_; }
  std::vector<Label>& labels() { return labels_; }

 private:
  ImageGeometry geometry_;
  std::vector<Label> labels_;
};

// Voxel count per label present (background included, key 0).
std::map<Label, std::int64_t> label_counts(const LabelImage& image);

}  // namespace voxmesh::image
