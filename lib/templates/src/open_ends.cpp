#include "voxmesh/templates/open_ends.h"

#include <algorithm>
#include <variant>

namespace voxmesh::templates {

Eigen::Vector3d OpenEnd::axis_local(double distance) const {
  return center_local - Eigen::Vector3d(0, 0, direction * distance);
}

namespace {

OpenEnd shaft_end(const Frustum& shaft, const Frame& frame, bool top) {
  OpenEnd e;
  e.frame = frame;
  e.key = top ? "shaft.cut_top" : "shaft.cut_bottom";
  e.level = top ? shaft.upper_end() : shaft.lower_end();
  e.direction = top ? 1 : -1;
  const auto c = shaft.center_at(e.level);
  const auto r = shaft.radii_at(e.level);
  e.center_local = Eigen::Vector3d(c[0], c[1], e.level);
  e.radii = r;
  e.radius = std::max(r[0], r[1]);
  return e;
}

}  // namespace

std::vector<OpenEnd> open_ends(const Template& t) {
  if (const auto* f = std::get_if<FemurParams>(&t.params))
    return {shaft_end(f->shaft, f->frame, true)};
  if (const auto* b = std::get_if<TibiaParams>(&t.params))
    return {shaft_end(b->shaft, b->frame, false)};
  return {};
}

Result<Template> with_open_end(const Template& t, const std::string& key, double level) {
  Template out = t;
  Status status = Status::ok();
  bool found = false;
  const auto move = [&](auto* params, bool top) {
    if (key != (top ? "shaft.cut_top" : "shaft.cut_bottom")) return;
    found = true;
    (top ? params->shaft.cut_top : params->shaft.cut_bottom) = level;
    status = params->validate();
  };
  if (auto* f = std::get_if<FemurParams>(&out.params)) move(f, true);
  if (auto* b = std::get_if<TibiaParams>(&out.params)) move(b, false);
  if (!found) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "template " + t.name + " has no open end '" + key + "'");
  }
  if (!status) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "template " + t.name + ": moving " + key + ": " + status.message());
  }
  return out;
}

}  // namespace voxmesh::templates
