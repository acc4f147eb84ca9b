#include "voxmesh/templates/cartilage.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "shape_support.h"

namespace voxmesh::templates {

namespace {

using support::key_error;
using support::num;
using support::world_box;

constexpr double kRootTolerance = 1e-10;  // mm
constexpr double kMarchStep = 0.5;        // mm; thinner bone features along a ray are missed

Box local_box_of(const Shape& s, const Frame& f) {
  // The world box's corners back in local coordinates: loose but sufficient.
  const Box w = s.bounds();
  Box b;
  b.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  b.hi = -b.lo;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1) ? w.hi.x() : w.lo.x(), (i & 2) ? w.hi.y() : w.lo.y(),
                            (i & 4) ? w.hi.z() : w.lo.z());
    const Eigen::Vector3d l = f.to_local(c);
    b.lo = b.lo.cwiseMin(l);
    b.hi = b.hi.cwiseMax(l);
  }
  return b;
}

// The largest distance from the flexion axis of any femur point.
double femur_ray_reach(const FemurParams& p) {
  const Box b = local_box_of(*make_femur_shape(p), p.frame);
  double r = 0;
  for (double y : {b.lo.y(), b.hi.y()}) {
    for (double z : {b.lo.z(), b.hi.z()}) r = std::max(r, std::hypot(y, z));
  }
  return r + 1.0;
}

// Outermost exit along a ray: march inwards from `reach` to the first inside point, then
// bisect the bracket [inside, outside].
template <class Inside>
Result<double> outermost_exit(const Inside& inside, double reach, double lowest) {
  double r = reach;
  while (r > lowest && !inside(r)) r -= kMarchStep;
  if (r <= lowest) return Status::error(ErrorCode::kInvalidArgument, "the ray misses the bone");
  double lo = r, hi = r + kMarchStep;
  while (hi - lo > kRootTolerance) {
    const double mid = 0.5 * (lo + hi);
    (inside(mid) ? lo : hi) = mid;
  }
  return lo;
}

// Reads the bone file named by "bone" and checks its type.
Result<nlohmann::json> load_bone(const nlohmann::json& object, const JsonPath& at,
                                 const std::string& base_dir, const char* type,
                                 std::string* bone_file, std::string* bone_path) {
  auto b = get_string(object, at, "bone");
  if (!b) return b.status();
  *bone_file = *b;
  const std::filesystem::path p = std::filesystem::path(*b).is_absolute()
                                      ? std::filesystem::path(*b)
                                      : std::filesystem::path(base_dir) / *b;
  *bone_path = p.string();
  auto j = read_json_file(*bone_path);
  if (!j) {
    return Status::error(j.status().code(),
                         at.child("bone").prefix() + "the bone template: " + j.status().message());
  }
  if (!j->is_object() || !j->contains("type") || !(*j)["type"].is_string() ||
      (*j)["type"].get<std::string>() != type) {
    return key_error(at.child("bone"), *bone_path + " is not a \"" + type + "\" template");
  }
  return j;
}

double gauss_nodes[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
double gauss_weights[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};

class FemoralCartilageShape : public Shape {
 public:
  explicit FemoralCartilageShape(const FemoralCartilageParams& p)
      : p_(p), bone_(make_femur_shape(p.bone)) {
    const Box b = local_box_of(*make_femur_shape(p.bone), p.bone.frame);
    const double t = p.max_thickness();
    box_ = world_box(p.bone.frame, b.lo - Eigen::Vector3d::Constant(t),
                     b.hi + Eigen::Vector3d::Constant(t));
  }
  bool inside(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.bone.frame.to_local(world);
    const Eigen::Vector3d s = FemoralCartilageParams::ray_coordinates(q);
    if (!p_.in_domain(s[0], s[1])) return false;
    if (femur_inside_local(p_.bone, q)) return false;
    const double below = s[2] - p_.thickness(s[0], s[1]);
    if (below <= 0) return false;
    return femur_inside_local(p_.bone, FemoralCartilageParams::local_point(s[0], s[1], below));
  }
  // Zero exactly where inside() changes: outside the bone (-bone level) and the point
  // one thickness further in along the ray inside it (bone level there), plus the
  // domain's walls. No root finding (the bone distance along the ray is not needed), so
  // quadrature and voxelisation, which call level() for step sizes and normals, stay
  // as fast as on the bone itself (a level by root finding made `template info` take
  // 78 s on the default). The gradient is normal to the zero set, as measure_shape needs.
  double level(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.bone.frame.to_local(world);
    const Eigen::Vector3d s = FemoralCartilageParams::ray_coordinates(q);
    const double rho = s[2];
    const double deg = M_PI / 180.0 * rho;  // mm per degree at this radius
    const double s1 = std::clamp(s[0], p_.s1[0], p_.s1[1]);
    const double s2 = std::clamp(s[1], p_.s2_deg[0], p_.s2_deg[1]);
    const Eigen::Vector3d below = p_.bone.frame.to_world(
        FemoralCartilageParams::local_point(s[0], s[1], rho - p_.thickness(s1, s2)));
    double l = std::max(-bone_->level(world), bone_->level(below));
    l = std::max({l, p_.s1[0] - s[0], s[0] - p_.s1[1], (p_.s2_deg[0] - s[1]) * deg,
                  (s[1] - p_.s2_deg[1]) * deg});
    const double notch =
        std::max({p_.notch_s1[0] - s[0], s[0] - p_.notch_s1[1], (p_.notch_s2_deg - s[1]) * deg});
    return std::max(l, -notch);
  }
  Box bounds() const override { return box_; }

 private:
  FemoralCartilageParams p_;
  std::unique_ptr<Shape> bone_;
  Box box_;
};

class TibialCartilageShape : public Shape {
 public:
  explicit TibialCartilageShape(const TibialCartilageParams& p)
      : p_(p), bone_(make_tibia_shape(p.bone)) {
    const Box b = local_box_of(*make_tibia_shape(p.bone), p.bone.frame);
    box_ = world_box(p.bone.frame,
                     Eigen::Vector3d(p.center[0] - p.radii[0], p.center[1] - p.radii[1], b.lo.z()),
                     Eigen::Vector3d(p.center[0] + p.radii[0], p.center[1] + p.radii[1],
                                     b.hi.z() + std::max(p.thickness_center, p.thickness_rim)));
  }
  bool inside(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.bone.frame.to_local(world);
    if (!p_.in_footprint(q.x(), q.y())) return false;
    if (tibia_inside_local(p_.bone, q)) return false;
    const Eigen::Vector3d below(q.x(), q.y(), q.z() - p_.thickness(q.x(), q.y()));
    return tibia_inside_local(p_.bone, below);
  }
  // As the femoral level: zero exactly where inside() changes, without root finding.
  double level(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.bone.frame.to_local(world);
    const double dx = (q.x() - p_.center[0]) / p_.radii[0];
    const double dy = (q.y() - p_.center[1]) / p_.radii[1];
    const double qn = std::sqrt(dx * dx + dy * dy);
    const double foot = (qn - 1.0) * std::min(p_.radii[0], p_.radii[1]);
    // The thickness at the nearest footprint point (it falls below the rim value outside).
    const double s = qn > 1.0 ? 1.0 / qn : 1.0;
    const double x = p_.center[0] + s * (q.x() - p_.center[0]);
    const double y = p_.center[1] + s * (q.y() - p_.center[1]);
    const Eigen::Vector3d below =
        p_.bone.frame.to_world(Eigen::Vector3d(q.x(), q.y(), q.z() - p_.thickness(x, y)));
    return std::max({foot, -bone_->level(world), bone_->level(below)});
  }
  Box bounds() const override { return box_; }

 private:
  TibialCartilageParams p_;
  std::unique_ptr<Shape> bone_;
  Box box_;
};

}  // namespace

// ---- femoral ----

Eigen::Vector3d FemoralCartilageParams::ray_coordinates(const Eigen::Vector3d& q) {
  double s2 = std::atan2(-q.z(), q.y()) * 180.0 / M_PI;
  if (s2 < -90.0) s2 += 360.0;
  return {q.x(), s2, std::hypot(q.y(), q.z())};
}

bool FemoralCartilageParams::in_domain(double a, double b) const {
  if (a < s1[0] || a > s1[1] || b < s2_deg[0] || b > s2_deg[1]) return false;
  return !(a > notch_s1[0] && a < notch_s1[1] && b > notch_s2_deg);
}

double FemoralCartilageParams::thickness(double a, double b) const {
  const double u = std::clamp((a - s1[0]) / (s1[1] - s1[0]), 0.0, 1.0);
  const double v = std::clamp((b - s2_deg[0]) / (s2_deg[1] - s2_deg[0]), 0.0, 1.0);
  return thickness_base + thickness_extra * std::sin(M_PI * u) * std::sin(M_PI * v);
}

Result<double> FemoralCartilageParams::bone_distance(double a, double b) const {
  const Eigen::Vector3d d = direction(b * M_PI / 180.0);
  const Eigen::Vector3d o(a, 0, 0);
  auto inside = [&](double r) { return femur_inside_local(bone, o + r * d); };
  auto r = outermost_exit(inside, femur_ray_reach(bone), 0.0);
  if (!r) {
    return Status::error(ErrorCode::kInvalidArgument, "the ray s1 = " + num(a) + " mm, s2 = " +
                                                          num(b) + " deg misses the femur");
  }
  return r;
}

Status FemoralCartilageParams::validate() const {
  const JsonPath dom = JsonPath{}.child("domain");
  if (!(s1[0] < s1[1])) return key_error(dom.child("s1"), "expected lo < hi");
  if (!(s2_deg[0] > -90 && s2_deg[0] < s2_deg[1] && s2_deg[1] < 270)) {
    return key_error(dom.child("s2_deg"), "expected -90 < lo < hi < 270 (degrees), got [" +
                                              num(s2_deg[0]) + ", " + num(s2_deg[1]) + "]");
  }
  if (!(s1[0] < notch_s1[0] && notch_s1[0] < notch_s1[1] && notch_s1[1] < s1[1])) {
    return key_error(dom.child("notch_s1"), "expected s1_lo < lo < hi < s1_hi");
  }
  if (!(notch_s2_deg > s2_deg[0] && notch_s2_deg < s2_deg[1])) {
    return key_error(dom.child("notch_s2_deg"), "must lie inside s2_deg, got " + num(notch_s2_deg));
  }
  const JsonPath th = JsonPath{}.child("thickness");
  if (!(thickness_base >= kMinCartilageThickness)) {
    return key_error(th.child("base"), "must be >= " + num(kMinCartilageThickness) + " mm, got " +
                                           num(thickness_base));
  }
  if (!(thickness_extra >= 0)) {
    return key_error(th.child("extra"), "must be >= 0, got " + num(thickness_extra));
  }
  // Star-shapedness along the rays near the surface (see cartilage.h).
  const double reach = femur_ray_reach(bone);
  const int n1 = static_cast<int>(std::ceil(s1[1] - s1[0]));
  const int n2 = static_cast<int>(std::ceil(s2_deg[1] - s2_deg[0]));
  const double tmax = max_thickness();
  for (int i = 0; i <= n1; ++i) {
    const double a = s1[0] + (s1[1] - s1[0]) * i / n1;
    for (int j = 0; j <= n2; ++j) {
      const double b = s2_deg[0] + (s2_deg[1] - s2_deg[0]) * j / n2;
      if (!in_domain(a, b)) continue;
      const Eigen::Vector3d d = direction(b * M_PI / 180.0);
      const Eigen::Vector3d o(a, 0, 0);
      auto inside = [&](double r) { return femur_inside_local(bone, o + r * d); };
      auto rb = outermost_exit(inside, reach, 0.0);
      const std::string ray = "the ray s1 = " + num(a) + " mm, s2 = " + num(b) + " deg";
      if (!rb) return key_error(dom, ray + " misses the femur");
      if (*rb < tmax + 1.0) {
        return key_error(dom,
                         "the femur is too thin along " + ray + " (rho_b = " + num(*rb) + " mm)");
      }
      for (double r = *rb - tmax - 1.0; r < *rb; r += 0.05) {
        if (!inside(r)) {
          return key_error(dom, "the femur is not star-shaped along " + ray +
                                    " (outside at rho = " + num(r) + " mm, below its surface at " +
                                    num(*rb) + " mm)");
        }
      }
    }
  }
  return Status::ok();
}

Result<FemoralCartilageParams> parse_femoral_cartilage(const nlohmann::json& object,
                                                       const JsonPath& at,
                                                       const std::string& base_dir) {
  VOXMESH_RETURN_IF_ERROR(check_known_keys(
      object, at, {"schema", "type", "name", "label", "bone", "domain", "thickness"}));
  FemoralCartilageParams p;
  std::string bone_path;
  auto bj = load_bone(object, at, base_dir, "femur", &p.bone_file, &bone_path);
  if (!bj) return bj.status();
  auto bone = parse_femur(*bj, JsonPath{bone_path, ""});
  if (!bone) return bone.status();
  p.bone = *bone;
  auto dom = require_key(object, at, "domain");
  if (!dom) return dom.status();
  const JsonPath dat = at.child("domain");
  VOXMESH_RETURN_IF_ERROR(
      check_known_keys(**dom, dat, {"s1", "s2_deg", "notch_s1", "notch_s2_deg"}));
  auto s1 = get_numbers<2>(**dom, dat, "s1");
  if (!s1) return s1.status();
  auto s2 = get_numbers<2>(**dom, dat, "s2_deg");
  if (!s2) return s2.status();
  auto n1 = get_numbers<2>(**dom, dat, "notch_s1");
  if (!n1) return n1.status();
  auto n2 = get_number(**dom, dat, "notch_s2_deg");
  if (!n2) return n2.status();
  p.s1 = *s1;
  p.s2_deg = *s2;
  p.notch_s1 = *n1;
  p.notch_s2_deg = *n2;
  auto th = require_key(object, at, "thickness");
  if (!th) return th.status();
  const JsonPath tat = at.child("thickness");
  VOXMESH_RETURN_IF_ERROR(check_known_keys(**th, tat, {"base", "extra"}));
  auto base = get_number(**th, tat, "base");
  if (!base) return base.status();
  auto extra = get_number_or(**th, tat, "extra", 0.0);
  if (!extra) return extra.status();
  p.thickness_base = *base;
  p.thickness_extra = *extra;
  if (auto s = p.validate(); !s) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        JsonPath{at.file, ""}.prefix() + (at.key.empty() ? "" : at.key + ".") + s.message());
  }
  return p;
}

nlohmann::json femoral_cartilage_to_json(const FemoralCartilageParams& p) {
  return {{"bone", p.bone_file},
          {"domain",
           {{"s1", p.s1},
            {"s2_deg", p.s2_deg},
            {"notch_s1", p.notch_s1},
            {"notch_s2_deg", p.notch_s2_deg}}},
          {"thickness", {{"base", p.thickness_base}, {"extra", p.thickness_extra}}}};
}

std::unique_ptr<Shape> make_femoral_cartilage_shape(const FemoralCartilageParams& p) {
  return std::make_unique<FemoralCartilageShape>(p);
}

Result<double> femoral_cartilage_volume(const FemoralCartilageParams& p) {
  const double b1[4] = {p.s1[0], p.notch_s1[0], p.notch_s1[1], p.s1[1]};
  const double b2[3] = {p.s2_deg[0], p.notch_s2_deg, p.s2_deg[1]};
  double volume = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) {
      if (i == 1 && j == 1) continue;  // the notch
      const int m1 = std::max(1, static_cast<int>(std::ceil(b1[i + 1] - b1[i])));
      const int m2 = std::max(1, static_cast<int>(std::ceil(b2[j + 1] - b2[j])));
      const double h1 = (b1[i + 1] - b1[i]) / m1, h2 = (b2[j + 1] - b2[j]) / m2;
      for (int a = 0; a < m1; ++a) {
        for (int b = 0; b < m2; ++b) {
          for (int ga = 0; ga < 3; ++ga) {
            for (int gb = 0; gb < 3; ++gb) {
              const double s1 = b1[i] + h1 * (a + 0.5 + 0.5 * gauss_nodes[ga]);
              const double s2 = b2[j] + h2 * (b + 0.5 + 0.5 * gauss_nodes[gb]);
              auto rb = p.bone_distance(s1, s2);
              if (!rb) return rb.status();
              const double t = p.thickness(s1, s2);
              const double w =
                  gauss_weights[ga] * gauss_weights[gb] * 0.25 * h1 * h2 * M_PI / 180.0;
              volume += w * (*rb * t + 0.5 * t * t);
            }
          }
        }
      }
    }
  }
  return volume;
}

std::vector<ParamRef> femoral_cartilage_param_refs(FemoralCartilageParams* p) {
  return {{"domain.s1[0]", &p->s1[0], true, false},
          {"domain.s1[1]", &p->s1[1], true, false},
          {"domain.s2_deg[0]", &p->s2_deg[0], false, false},
          {"domain.s2_deg[1]", &p->s2_deg[1], false, false},
          {"domain.notch_s1[0]", &p->notch_s1[0], true, false},
          {"domain.notch_s1[1]", &p->notch_s1[1], true, false},
          {"domain.notch_s2_deg", &p->notch_s2_deg, false, false},
          {"thickness.base", &p->thickness_base, true, true},
          {"thickness.extra", &p->thickness_extra, true, false}};
}

// ---- tibial ----

bool TibialCartilageParams::in_footprint(double x, double y) const {
  const double dx = (x - center[0]) / radii[0], dy = (y - center[1]) / radii[1];
  return dx * dx + dy * dy <= 1.0;
}

double TibialCartilageParams::thickness(double x, double y) const {
  const double dx = (x - center[0]) / radii[0], dy = (y - center[1]) / radii[1];
  const double q2 = std::min(1.0, dx * dx + dy * dy);
  return thickness_rim + (thickness_center - thickness_rim) * (1.0 - q2);
}

Result<double> TibialCartilageParams::bone_height(double x, double y) const {
  const Box b = local_box_of(*make_tibia_shape(bone), bone.frame);
  const double top = b.hi.z() + 1.0, depth = top - b.lo.z() + 1.0;
  // Ray parameter r = top - z, marching downwards: "outermost" is the first entry.
  auto inside = [&](double r) {
    return tibia_inside_local(bone, Eigen::Vector3d(x, y, top - (depth - r)));
  };
  // outermost_exit marches r downwards from `depth`, i.e. z downwards from `top`.
  auto r = outermost_exit(inside, depth, 0.0);
  if (!r) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "the vertical ray x = " + num(x) + " mm, y = " + num(y) + " mm misses the tibia");
  }
  return top - (depth - *r);
}

Status TibialCartilageParams::validate() const {
  const JsonPath fp = JsonPath{}.child("footprint");
  for (int i = 0; i < 2; ++i) {
    if (!(radii[i] > 0)) {
      return key_error(fp.child("radii").index(i), "must be > 0, got " + num(radii[i]));
    }
  }
  const JsonPath th = JsonPath{}.child("thickness");
  if (!(thickness_rim >= kMinCartilageThickness)) {
    return key_error(th.child("rim"), "must be >= " + num(kMinCartilageThickness) + " mm, got " +
                                          num(thickness_rim));
  }
  if (!(thickness_center >= thickness_rim)) {
    return key_error(th.child("center"), "must be >= thickness.rim (" + num(thickness_rim) +
                                             "), got " + num(thickness_center));
  }
  const double tmax = thickness_center;
  const int nx = static_cast<int>(std::ceil(2 * radii[0] / 0.5));
  const int ny = static_cast<int>(std::ceil(2 * radii[1] / 0.5));
  for (int i = 0; i <= nx; ++i) {
    for (int j = 0; j <= ny; ++j) {
      const double x = center[0] - radii[0] + 2 * radii[0] * i / nx;
      const double y = center[1] - radii[1] + 2 * radii[1] * j / ny;
      if (!in_footprint(x, y)) continue;
      const std::string ray = "the vertical ray x = " + num(x) + " mm, y = " + num(y) + " mm";
      auto zb = bone_height(x, y);
      if (!zb) return key_error(fp, ray + " misses the tibia");
      for (double z = *zb - tmax - 1.0; z < *zb; z += 0.05) {
        if (!tibia_inside_local(bone, Eigen::Vector3d(x, y, z))) {
          return key_error(fp, "the tibia is not solid below its top along " + ray +
                                   " (outside at z = " + num(z) + " mm, top " + num(*zb) + " mm)");
        }
      }
    }
  }
  return Status::ok();
}

Result<TibialCartilageParams> parse_tibial_cartilage(const nlohmann::json& object,
                                                     const JsonPath& at,
                                                     const std::string& base_dir) {
  VOXMESH_RETURN_IF_ERROR(check_known_keys(
      object, at, {"schema", "type", "name", "label", "bone", "footprint", "thickness"}));
  TibialCartilageParams p;
  std::string bone_path;
  auto bj = load_bone(object, at, base_dir, "tibia", &p.bone_file, &bone_path);
  if (!bj) return bj.status();
  auto bone = parse_tibia(*bj, JsonPath{bone_path, ""});
  if (!bone) return bone.status();
  p.bone = *bone;
  auto fp = require_key(object, at, "footprint");
  if (!fp) return fp.status();
  const JsonPath fat = at.child("footprint");
  VOXMESH_RETURN_IF_ERROR(check_known_keys(**fp, fat, {"center", "radii"}));
  auto c = get_numbers<2>(**fp, fat, "center");
  if (!c) return c.status();
  auto r = get_numbers<2>(**fp, fat, "radii");
  if (!r) return r.status();
  p.center = *c;
  p.radii = *r;
  auto th = require_key(object, at, "thickness");
  if (!th) return th.status();
  const JsonPath tat = at.child("thickness");
  VOXMESH_RETURN_IF_ERROR(check_known_keys(**th, tat, {"rim", "center"}));
  auto rim = get_number(**th, tat, "rim");
  if (!rim) return rim.status();
  auto cen = get_number(**th, tat, "center");
  if (!cen) return cen.status();
  p.thickness_rim = *rim;
  p.thickness_center = *cen;
  if (auto s = p.validate(); !s) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        JsonPath{at.file, ""}.prefix() + (at.key.empty() ? "" : at.key + ".") + s.message());
  }
  return p;
}

nlohmann::json tibial_cartilage_to_json(const TibialCartilageParams& p) {
  return {{"bone", p.bone_file},
          {"footprint", {{"center", p.center}, {"radii", p.radii}}},
          {"thickness", {{"rim", p.thickness_rim}, {"center", p.thickness_center}}}};
}

std::unique_ptr<Shape> make_tibial_cartilage_shape(const TibialCartilageParams& p) {
  return std::make_unique<TibialCartilageShape>(p);
}

double tibial_cartilage_volume(const TibialCartilageParams& p) {
  return M_PI * p.radii[0] * p.radii[1] *
         (p.thickness_rim + 0.5 * (p.thickness_center - p.thickness_rim));
}

std::vector<ParamRef> tibial_cartilage_param_refs(TibialCartilageParams* p) {
  return {{"footprint.center[0]", &p->center[0], true, false},
          {"footprint.center[1]", &p->center[1], true, false},
          {"footprint.radii[0]", &p->radii[0], true, true},
          {"footprint.radii[1]", &p->radii[1], true, true},
          {"thickness.rim", &p->thickness_rim, true, true},
          {"thickness.center", &p->thickness_center, true, true}};
}

}  // namespace voxmesh::templates
