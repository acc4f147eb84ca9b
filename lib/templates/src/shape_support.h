// Small helpers the shape sources (bones.cpp, cartilage.cpp) share; private to the module.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <sstream>
#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/frame.h"
#include "voxmesh/templates/json_fields.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates::support {

// Shortest round-trip text of a number for messages ("2.5", not "2.500000").
inline std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// A schema error at `at`: kInvalidArgument, "FILE: KEY: what".
inline Status key_error(const JsonPath& at, const std::string& what) {
  return Status::error(ErrorCode::kInvalidArgument, at.prefix() + what);
}

// A local box (lo, hi) as world bounds: the frame's image of its 8 corners.
inline Box world_box(const Frame& f, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Box b;
  b.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  b.hi = -b.lo;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d w = f.to_world(c);
    b.lo = b.lo.cwiseMin(w);
    b.hi = b.hi.cwiseMax(w);
  }
  return b;
}

}  // namespace voxmesh::templates::support
