// ImageGeometry: size + spacing + origin + direction, as ITK defines them.
//
// A voxel with integer index (i, j, k) has its CENTRE at
//     p = origin + D * diag(spacing) * (i, j, k)^T        (ITK / NIfTI convention)
// so the voxel spans continuous indices [i - 1/2, i + 1/2]. Physical space is ITK's
// LPS (x to the patient's left, y posterior, z superior) in millimetres; NIfTI files
// read through ITK arrive in LPS (ITK negates the first two rows of the sform/qform).
// Index <-> physical conversion goes only through index_to_physical/physical_to_index.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>

#include "voxmesh/core/status.h"

namespace voxmesh::image {

class ImageGeometry {
 public:
  // Largest |(D^T D - I)_ij| of the column-normalised direction D that is accepted as
  // rounding: float32 headers of rotations pass, a shear of more than ~0.006 degrees does
  // not.
  static constexpr double kMaxAxisDeviation = 1e-4;

  // Refuses non-positive/non-finite spacing, non-positive size, and a singular,
  // non-finite or sheared (columns not orthogonal within kMaxAxisDeviation; the message
  // gives the angle between the axes) direction matrix (kInvalidGeometry). The direction
  // kept has its columns normalised and, when they deviate from orthonormal by rounding
  // only, replaced by the nearest rotation (polar decomposition), so voxel_volume() is
  // exact.
  static Result<ImageGeometry> create(const std::array<std::int64_t, 3>& size,
                                      const Eigen::Vector3d& spacing, const Eigen::Vector3d& origin,
                                      const Eigen::Matrix3d& direction);
  // Identity direction, zero origin.
  static Result<ImageGeometry> axis_aligned(
      const std::array<std::int64_t, 3>& size, const Eigen::Vector3d& spacing,
      const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());

  const std::array<std::int64_t, 3>& size() const { return size_; }
  std::int64_t num_voxels() const { return size_[0] * size_[1] * size_[2]; }
  const Eigen::Vector3d& spacing() const { return spacing_; }
  const Eigen::Vector3d& origin() const { return origin_; }
  // Columns are the unit physical directions of the index axes (orthonormal).
  const Eigen::Matrix3d& direction() const { return direction_; }
  // D * diag(spacing): continuous index -> physical offset.
  const Eigen::Matrix3d& index_to_physical_matrix() const { return index_to_physical_; }
  // True when index_to_physical_matrix has a negative determinant (a mirrored frame):
  // meshers flip element orientation so volumes stay positive.
  bool is_mirrored() const { return index_to_physical_.determinant() < 0; }
  double voxel_volume() const { return spacing_.prod(); }

  // Continuous index (voxel centres at integers) -> physical point (mm, LPS).
  Eigen::Vector3d index_to_physical(const Eigen::Vector3d& index) const {
    return origin_ + index_to_physical_ * index;
  }
  Eigen::Vector3d physical_to_index(const Eigen::Vector3d& point) const {
    return physical_to_index_ * (point - origin_);
  }

 private:
  std::array<std::int64_t, 3> size_{};
  Eigen::Vector3d spacing_ = Eigen::Vector3d::Ones();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d direction_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d index_to_physical_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d physical_to_index_ = Eigen::Matrix3d::Identity();
};

}  // namespace voxmesh::image
