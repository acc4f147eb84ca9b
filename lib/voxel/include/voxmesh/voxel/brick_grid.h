// BrickGrid: the label image decomposed into isotropic bricks of edge e_min voxels
// (vgrid's "basic algorithm").
//
// Brick (bi, bj, bk) covers voxels [bi*e, min((bi+1)*e, n)) along each axis. Partial
// bricks at the image border are CLIPPED to the image (their far face lies on the
// image border), so the meshed region never leaves the image and volumes stay exact.
// Each brick takes the majority label of the voxels it covers; ties go to a tissue
// over background (thin structures survive), then to the smallest label.
//
// The lattice nodes are brick corners: lattice node (li, lj, lk) sits at voxel-corner
// coordinate min(li*e, n) along each axis; voxel-corner coordinate c is continuous
// image index c - 1/2 (see image/geometry.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::voxel {

struct BrickOptions {
  int e_min = 1;  // brick edge in voxels, >= 1
  Status validate() const;
};

class BrickGrid {
 public:
  // kInvalidArgument for a bad e_min; kTooLarge when the lattice would not fit 32-bit
  // node ids or memory (checked before allocating).
  static Result<BrickGrid> create(const image::LabelImage& image, const BrickOptions& options);

  const image::ImageGeometry& geometry() const { return geometry_; }
  int e_min() const { return e_min_; }
  // Bricks per axis.
  const std::array<std::int64_t, 3>& size() const { return size_; }
  std::int64_t num_bricks() const { return size_[0] * size_[1] * size_[2]; }
  std::int64_t brick_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + size_[0] * (j + size_[1] * k);
  }
  Label label(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return labels_[brick_index(i, j, k)];
  }
  // Label with indices clamped into the grid: outside the image, the nearest border
  // brick's label is replicated (the image border is a cut, not a tissue surface).
  Label label_clamped(std::int64_t i, std::int64_t j, std::int64_t k) const;
  const std::vector<Label>& labels() const { return labels_; }

  // Lattice nodes per axis (= bricks + 1) and the voxel-corner coordinate of lattice
  // index l along axis a.
  std::int64_t lattice_size(int a) const { return size_[a] + 1; }
  double corner_coordinate(int a, std::int64_t l) const {
    return static_cast<double>(std::min<std::int64_t>(l * e_min_, geometry_.size()[a]));
  }

 private:
  image::ImageGeometry geometry_;
  int e_min_ = 1;
  std::array<std::int64_t, 3> size_{};
  std::vector<Label> labels_;
};

}  // namespace voxmesh::voxel
