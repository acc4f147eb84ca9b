// Frame: where a template sits in physical space (mm, LPS, as every mesh coordinate).
// A template is defined in local coordinates (x, y, z) along the frame's axes u, v, w:
//     world = origin + x u + y v + z w.
// The axes are orthonormal but may be left-handed (a mirrored frame: the same template
// file describes a left and a right knee); meshers then flip element orientation so that
// volumes stay positive, as for mirrored image frames.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/json_fields.h"

namespace voxmesh::templates {

struct Frame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();
  Eigen::Vector3d w = Eigen::Vector3d::UnitZ();

  // Columns u, v, w.
  Eigen::Matrix3d axes() const {
    Eigen::Matrix3d a;
    a << u, v, w;
    return a;
  }
  // det(u, v, w) < 0.
  bool mirrored() const { return axes().determinant() < 0; }
  Eigen::Vector3d to_world(const Eigen::Vector3d& local) const {
    return origin + local.x() * u + local.y() * v + local.z() * w;
  }
  Eigen::Vector3d to_local(const Eigen::Vector3d& world) const {
    const Eigen::Vector3d d = world - origin;
    return {d.dot(u), d.dot(v), d.dot(w)};
  }
  // kInvalidArgument unless every value is finite and the axes are unit length and
  // mutually orthogonal within 1e-6 (the message names the offending axis or pair).
  Status validate() const;
};

// {"origin": [x, y, z], "axes": [[ux, uy, uz], [vx, vy, vz], [wx, wy, wz]]} (mm), validated.
Result<Frame> parse_frame(const nlohmann::json& object, const JsonPath& at);
nlohmann::json frame_to_json(const Frame& frame);

}  // namespace voxmesh::templates
