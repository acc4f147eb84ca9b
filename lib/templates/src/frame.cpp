#include "voxmesh/templates/frame.h"

#include <cmath>
#include <string>

namespace voxmesh::templates {

Status Frame::validate() const {
  const char* names[3] = {"u", "v", "w"};
  const Eigen::Vector3d* axis[3] = {&u, &v, &w};
  if (!origin.allFinite()) {
    return Status::error(ErrorCode::kInvalidArgument, "frame.origin: not finite");
  }
  for (int i = 0; i < 3; ++i) {
    if (!axis[i]->allFinite() || std::fabs(axis[i]->norm() - 1.0) > 1e-6) {
      return Status::error(ErrorCode::kInvalidArgument, std::string("frame.axes: axis ") +
                                                            names[i] +
                                                            " is not a unit vector (length " +
                                                            std::to_string(axis[i]->norm()) + ")");
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const double d = axis[i]->dot(*axis[j]);
      if (std::fabs(d) > 1e-6) {
        return Status::error(ErrorCode::kInvalidArgument,
                             std::string("frame.axes: ") + names[i] + " and " + names[j] +
                                 " are not orthogonal (dot product " + std::to_string(d) + ")");
      }
    }
  }
  return Status::ok();
}

}  // namespace voxmesh::templates

namespace voxmesh::templates {

Result<Frame> parse_frame(const nlohmann::json& object, const JsonPath& at) {
  VOXMESH_RETURN_IF_ERROR(check_known_keys(object, at, {"origin", "axes"}));
  auto origin = get_numbers<3>(object, at, "origin");
  if (!origin) return origin.status();
  auto axes = require_key(object, at, "axes");
  if (!axes) return axes.status();
  const JsonPath axes_at = at.child("axes");
  if (!(*axes)->is_array() || (*axes)->size() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         axes_at.prefix() + "expected an array of three axes [u, v, w]");
  }
  Frame f;
  f.origin = Eigen::Vector3d(origin->data());
  Eigen::Vector3d* dst[3] = {&f.u, &f.v, &f.w};
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& a = (**axes)[i];
    const JsonPath ai = axes_at.index(i);
    if (!a.is_array() || a.size() != 3) {
      return Status::error(
          ErrorCode::kInvalidArgument,
          ai.prefix() + "expected an array of 3 numbers, got " + json_type_phrase(a));
    }
    for (int k = 0; k < 3; ++k) {
      if (!a[k].is_number() || !std::isfinite(a[k].get<double>())) {
        return Status::error(ErrorCode::kInvalidArgument,
                             ai.index(k).prefix() + "expected a finite number");
      }
      (*dst[i])[k] = a[k].get<double>();
    }
  }
  if (auto s = f.validate(); !s) {
    return Status::error(ErrorCode::kInvalidArgument, at.prefix() + s.message());
  }
  return f;
}

nlohmann::json frame_to_json(const Frame& frame) {
  auto vec = [](const Eigen::Vector3d& x) { return nlohmann::json::array({x[0], x[1], x[2]}); };
  return {{"origin", vec(frame.origin)}, {"axes", {vec(frame.u), vec(frame.v), vec(frame.w)}}};
}

}  // namespace voxmesh::templates
