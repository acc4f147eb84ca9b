#include "voxmesh/image/geometry.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>

namespace voxmesh::image {

Result<ImageGeometry> ImageGeometry::create(const std::array<std::int64_t, 3>& size,
                                            const Eigen::Vector3d& spacing,
                                            const Eigen::Vector3d& origin,
                                            const Eigen::Matrix3d& direction) {
  for (int a = 0; a < 3; ++a) {
    if (size[a] <= 0) {
      return Status::error(ErrorCode::kInvalidGeometry,
                           "image size along axis " + std::to_string(a) + " is " +
                               std::to_string(size[a]) + " (must be >= 1)");
    }
    if (!std::isfinite(spacing[a]) || spacing[a] <= 0) {
      std::ostringstream os;
      os << "voxel spacing along axis " << a << " is " << spacing[a] << " (must be > 0)";
      return Status::error(ErrorCode::kInvalidGeometry, os.str());
    }
    if (!std::isfinite(origin[a])) {
      return Status::error(ErrorCode::kInvalidGeometry, "image origin is not finite");
    }
  }
  if (!direction.allFinite()) {
    return Status::error(ErrorCode::kInvalidGeometry, "direction matrix is not finite");
  }
  // Columns are normalised first (the tests below are scale-free, and the stored
  // direction has unit columns as ITK's does).
  Eigen::Matrix3d normalized = direction;
  for (int c = 0; c < 3; ++c) {
    double n = direction.col(c).norm();
    if (n == 0)
      return Status::error(ErrorCode::kInvalidGeometry, "direction matrix has a zero column");
    normalized.col(c) /= n;
  }
  if (std::abs(normalized.determinant()) < 1e-6) {
    return Status::error(ErrorCode::kInvalidGeometry, "direction matrix is singular");
  }
  // Sheared grids are refused (decided once for every format): volumes are spacing
  // products and meshes are built on orthogonal bricks, which a shear would make wrong.
  const double deviation =
      (normalized.transpose() * normalized - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (deviation > kMaxAxisDeviation) {
    int worst_a = 0, worst_b = 1;
    double worst_cos = 0;
    for (int a = 0; a < 3; ++a) {
      for (int b = a + 1; b < 3; ++b) {
        const double c = std::abs(normalized.col(a).dot(normalized.col(b)));
        if (c > worst_cos) {
          worst_cos = c;
          worst_a = a;
          worst_b = b;
        }
      }
    }
    const double angle =
        std::acos(std::clamp(normalized.col(worst_a).dot(normalized.col(worst_b)), -1.0, 1.0)) *
        180 / M_PI;
    std::ostringstream os;
    os.precision(6);
    os << "direction matrix is sheared: image axes " << worst_a << " and " << worst_b << " are "
       << angle << " degrees apart, not 90 (voxmesh needs orthogonal axes; resample the image "
       << "onto an orthogonal grid)";
    return Status::error(ErrorCode::kInvalidGeometry, os.str());
  }
  // What is left is rounding (float32 headers): the nearest rotation (polar factor U V^T
  // of the SVD) makes the axes exactly orthonormal, so voxel volumes are spacing products.
  if (deviation > 1e-12) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(normalized, Eigen::ComputeFullU | Eigen::ComputeFullV);
    normalized = svd.matrixU() * svd.matrixV().transpose();
  }
  ImageGeometry g;
  g.size_ = size;
  g.spacing_ = spacing;
  g.origin_ = origin;
  g.direction_ = normalized;
  g.index_to_physical_ = normalized * spacing.asDiagonal();
  g.physical_to_index_ = g.index_to_physical_.inverse();
  return g;
}

Result<ImageGeometry> ImageGeometry::axis_aligned(const std::array<std::int64_t, 3>& size,
                                                  const Eigen::Vector3d& spacing,
                                                  const Eigen::Vector3d& origin) {
  return create(size, spacing, origin, Eigen::Matrix3d::Identity());
}

}  // namespace voxmesh::image
