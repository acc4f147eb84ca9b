// Physical frame of mesh coordinates. ITK's LPS is the default (what ITK, ITK-SNAP and
// 3D Slicer's model files use); RAS (NIfTI world, FreeSurfer, MNI) negates x and y.
// The flip has determinant +1, so element orientation does not change.
#pragma once

#include <Eigen/Core>

namespace voxmesh::image {

enum class Convention { kLps, kRas };

inline Eigen::Vector3d lps_to(Convention c, const Eigen::Vector3d& p) {
  return c == Convention::kRas ? Eigen::Vector3d(-p[0], -p[1], p[2]) : p;
}
// The flip is its own inverse.
inline Eigen::Vector3d to_lps(Convention c, const Eigen::Vector3d& p) { return lps_to(c, p); }

inline const char* convention_name(Convention c) { return c == Convention::kRas ? "RAS" : "LPS"; }

}  // namespace voxmesh::image
