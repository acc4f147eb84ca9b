#include "voxmesh/image/geometry.h"

#include <Eigen/LU>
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
  // Columns should be unit vectors; we only refuse (near) singular matrices, scaled
  // by column norms so tiny-but-valid frames are not refused.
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
  ImageGeometry g;
  g.size_ = size;
  g.spacing_ = spacing;
  g.origin_ = origin;
  g.direction_ = direction;
  g.index_to_physical_ = direction * spacing.asDiagonal();
  g.physical_to_index_ = g.index_to_physical_.inverse();
  return g;
}

Result<ImageGeometry> ImageGeometry::axis_aligned(const std::array<std::int64_t, 3>& size,
                                                  const Eigen::Vector3d& spacing,
                                                  const Eigen::Vector3d& origin) {
  return create(size, spacing, origin, Eigen::Matrix3d::Identity());
}

}  // namespace voxmesh::image
