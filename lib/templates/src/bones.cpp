#include "voxmesh/templates/bones.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "shape_support.h"

namespace voxmesh::templates {

namespace {

using support::key_error;
using support::num;
using support::world_box;

void grow(Eigen::Vector3d* lo, Eigen::Vector3d* hi, const Superellipsoid& e) {
  for (int k = 0; k < 3; ++k) {
    (*lo)[k] = std::min((*lo)[k], e.center[k] - e.radii[k]);
    (*hi)[k] = std::max((*hi)[k], e.center[k] + e.radii[k]);
  }
}

void grow(Eigen::Vector3d* lo, Eigen::Vector3d* hi, const Frustum& f) {
  for (int k = 0; k < 2; ++k) {
    (*lo)[k] = std::min(
        {(*lo)[k], f.center_bottom[k] - f.radii_bottom[k], f.center_top[k] - f.radii_top[k]});
    (*hi)[k] = std::max(
        {(*hi)[k], f.center_bottom[k] + f.radii_bottom[k], f.center_top[k] + f.radii_top[k]});
  }
  (*lo)[2] = std::min((*lo)[2], f.lower_end());
  (*hi)[2] = std::max((*hi)[2], f.upper_end());
}

// The frustum's implicit function (negative inside), roughly in mm.
double frustum_level(const Frustum& f, const Eigen::Vector3d& p) {
  const auto [cx, cy] = f.center_at(p.z());
  const auto [ra, rb] = f.radii_at(p.z());
  const double dx = (p.x() - cx) / ra, dy = (p.y() - cy) / rb;
  const double radial = (std::sqrt(dx * dx + dy * dy) - 1.0) * std::min(ra, rb);
  return std::max({radial, f.lower_end() - p.z(), p.z() - f.upper_end()});
}

double ellipsoid_mm(const Superellipsoid& e, const Eigen::Vector3d& p) {
  const double r = std::min({e.radii[0], e.radii[1], e.radii[2]});
  return e.level_local(p) * 0.5 * r;
}

Status check_positive(const JsonPath& at, double x) {
  if (!(x > 0)) return key_error(at, "must be > 0, got " + num(x));
  return Status::ok();
}

template <std::size_t N>
Status check_positive(const JsonPath& at, const std::array<double, N>& x) {
  for (std::size_t i = 0; i < N; ++i) VOXMESH_RETURN_IF_ERROR(check_positive(at.index(i), x[i]));
  return Status::ok();
}

Status validate_superellipsoid(const Superellipsoid& e, const JsonPath& at) {
  VOXMESH_RETURN_IF_ERROR(check_positive(at.child("radii"), e.radii));
  if (!(e.exponent >= 2 && e.exponent <= 20)) {
    return key_error(at.child("exponent"), "must be in [2, 20], got " + num(e.exponent));
  }
  return Status::ok();
}

Status validate_frustum(const Frustum& f, const JsonPath& at) {
  VOXMESH_RETURN_IF_ERROR(check_positive(at.child("radii_bottom"), f.radii_bottom));
  VOXMESH_RETURN_IF_ERROR(check_positive(at.child("radii_top"), f.radii_top));
  if (!(f.z_bottom < f.z_top)) {
    return key_error(at.child("z_top"),
                     "must be > z_bottom (" + num(f.z_bottom) + "), got " + num(f.z_top));
  }
  for (const auto* cut : {&f.cut_bottom, &f.cut_top}) {
    if (cut->has_value() && !std::isfinite(**cut)) {
      return key_error(at.child(cut == &f.cut_bottom ? "cut_bottom" : "cut_top"), "must be finite");
    }
  }
  if (!(f.lower_end() < f.upper_end())) {
    return key_error(at.child("cut_top"), "the top end (" + num(f.upper_end()) +
                                              ") must lie above the bottom end (" +
                                              num(f.lower_end()) + ")");
  }
  return Status::ok();
}

// ---- JSON ----

template <std::size_t N>
Status read_array(const nlohmann::json& o, const JsonPath& at, const std::string& key,
                  std::array<double, N>* out) {
  auto v = get_numbers<N>(o, at, key);
  if (!v) return v.status();
  *out = *v;
  return Status::ok();
}

Status read_number(const nlohmann::json& o, const JsonPath& at, const std::string& key,
                   double* out) {
  auto v = get_number(o, at, key);
  if (!v) return v.status();
  *out = *v;
  return Status::ok();
}

Result<const nlohmann::json*> object_key(const nlohmann::json& o, const JsonPath& at,
                                         const std::string& key) {
  auto v = require_key(o, at, key);
  if (!v) return v.status();
  if (!(*v)->is_object()) {
    return key_error(at.child(key), "expected an object, got " + json_type_phrase(**v));
  }
  return *v;
}

Status parse_superellipsoid(const nlohmann::json& root, const JsonPath& root_at,
                            const std::string& key, bool with_exponent, Superellipsoid* e) {
  auto o = object_key(root, root_at, key);
  if (!o) return o.status();
  const JsonPath at = root_at.child(key);
  VOXMESH_RETURN_IF_ERROR(
      check_known_keys(**o, at,
                       with_exponent ? std::vector<std::string>{"center", "radii", "exponent"}
                                     : std::vector<std::string>{"center", "radii"}));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "center", &e->center));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "radii", &e->radii));
  e->exponent = 2;
  if (with_exponent) {
    auto n = get_number_or(**o, at, "exponent", 2.0);
    if (!n) return n.status();
    e->exponent = *n;
  }
  return validate_superellipsoid(*e, at);
}

nlohmann::json superellipsoid_json(const Superellipsoid& e, bool with_exponent) {
  nlohmann::json j = {{"center", e.center}, {"radii", e.radii}};
  if (with_exponent) j["exponent"] = e.exponent;
  return j;
}

Status parse_frustum(const nlohmann::json& root, const JsonPath& root_at, Frustum* f) {
  auto o = object_key(root, root_at, "shaft");
  if (!o) return o.status();
  const JsonPath at = root_at.child("shaft");
  VOXMESH_RETURN_IF_ERROR(
      check_known_keys(**o, at,
                       {"center_bottom", "center_top", "radii_bottom", "radii_top", "z_bottom",
                        "z_top", "cut_bottom", "cut_top"}));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "center_bottom", &f->center_bottom));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "center_top", &f->center_top));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "radii_bottom", &f->radii_bottom));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "radii_top", &f->radii_top));
  VOXMESH_RETURN_IF_ERROR(read_number(**o, at, "z_bottom", &f->z_bottom));
  VOXMESH_RETURN_IF_ERROR(read_number(**o, at, "z_top", &f->z_top));
  for (const char* key : {"cut_bottom", "cut_top"}) {
    if (!(*o)->contains(key)) continue;
    double v = 0;
    VOXMESH_RETURN_IF_ERROR(read_number(**o, at, key, &v));
    (std::string(key) == "cut_bottom" ? f->cut_bottom : f->cut_top) = v;
  }
  return validate_frustum(*f, at);
}

nlohmann::json frustum_json(const Frustum& f) {
  nlohmann::json j = {{"center_bottom", f.center_bottom}, {"center_top", f.center_top},
                      {"radii_bottom", f.radii_bottom},   {"radii_top", f.radii_top},
                      {"z_bottom", f.z_bottom},           {"z_top", f.z_top}};
  if (f.cut_bottom) j["cut_bottom"] = *f.cut_bottom;
  if (f.cut_top) j["cut_top"] = *f.cut_top;
  return j;
}

Status parse_compartment(const nlohmann::json& root, const JsonPath& root_at,
                         const std::string& key, TibiaCompartment* c) {
  auto o = object_key(root, root_at, key);
  if (!o) return o.status();
  const JsonPath at = root_at.child(key);
  VOXMESH_RETURN_IF_ERROR(check_known_keys(**o, at, {"center", "radii", "depth"}));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "center", &c->center));
  VOXMESH_RETURN_IF_ERROR(read_array(**o, at, "radii", &c->radii));
  VOXMESH_RETURN_IF_ERROR(read_number(**o, at, "depth", &c->depth));
  return Status::ok();
}

const std::vector<std::string> kCommonKeys = {"schema", "type", "name", "label"};

std::vector<std::string> with_common(std::vector<std::string> keys) {
  keys.insert(keys.end(), kCommonKeys.begin(), kCommonKeys.end());
  return keys;
}

// ---- shapes ----

class FemurShape : public Shape {
 public:
  explicit FemurShape(const FemurParams& p) : p_(p) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
    Eigen::Vector3d hi = -lo;
    grow(&lo, &hi, p.condyle_medial);
    grow(&lo, &hi, p.condyle_lateral);
    grow(&lo, &hi, p.trochlea);
    grow(&lo, &hi, p.shaft);
    box_ = world_box(p.frame, lo, hi);
  }
  bool inside(const Eigen::Vector3d& world) const override {
    return femur_inside_local(p_, p_.frame.to_local(world));
  }
  double level(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.frame.to_local(world);
    double troch = ellipsoid_mm(p_.trochlea, q);
    if (p_.has_groove) {
      const double dx = q.x() - p_.groove_center[0], dy = q.y() - p_.groove_center[1];
      troch = std::max(troch, p_.groove_radius - std::sqrt(dx * dx + dy * dy));
    }
    return std::min({ellipsoid_mm(p_.condyle_medial, q), ellipsoid_mm(p_.condyle_lateral, q), troch,
                     frustum_level(p_.shaft, q)});
  }
  Box bounds() const override { return box_; }

 private:
  FemurParams p_;
  Box box_;
};

class TibiaShape : public Shape {
 public:
  explicit TibiaShape(const TibiaParams& p) : p_(p) {
    Eigen::Vector3d lo(p.plateau_center[0] - p.plateau_radii[0],
                       p.plateau_center[1] - p.plateau_radii[1], p.plateau_z_bottom);
    Eigen::Vector3d hi(p.plateau_center[0] + p.plateau_radii[0],
                       p.plateau_center[1] + p.plateau_radii[1], 0.0);
    grow(&lo, &hi, p.eminence);
    grow(&lo, &hi, p.shaft);
    box_ = world_box(p.frame, lo, hi);
  }
  bool inside(const Eigen::Vector3d& world) const override {
    return tibia_inside_local(p_, p_.frame.to_local(world));
  }
  double level(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d q = p_.frame.to_local(world);
    const double n = p_.plateau_exponent;
    const double fx = std::fabs(q.x() - p_.plateau_center[0]) / p_.plateau_radii[0];
    const double fy = std::fabs(q.y() - p_.plateau_center[1]) / p_.plateau_radii[1];
    const double foot = (std::pow(std::pow(fx, n) + std::pow(fy, n), 1.0 / n) - 1.0) *
                        std::min(p_.plateau_radii[0], p_.plateau_radii[1]);
    const double slab =
        std::max({foot, p_.plateau_z_bottom - q.z(), q.z() - p_.plateau_top(q.x(), q.y())});
    return std::min({slab, ellipsoid_mm(p_.eminence, q), frustum_level(p_.shaft, q)});
  }
  Box bounds() const override { return box_; }

 private:
  TibiaParams p_;
  Box box_;
};

}  // namespace

std::array<double, 2> Frustum::center_at(double z) const {
  const double t = std::clamp((z - z_bottom) / (z_top - z_bottom), 0.0, 1.0);
  return {center_bottom[0] + t * (center_top[0] - center_bottom[0]),
          center_bottom[1] + t * (center_top[1] - center_bottom[1])};
}

std::array<double, 2> Frustum::radii_at(double z) const {
  const double t = std::clamp((z - z_bottom) / (z_top - z_bottom), 0.0, 1.0);
  return {radii_bottom[0] + t * (radii_top[0] - radii_bottom[0]),
          radii_bottom[1] + t * (radii_top[1] - radii_bottom[1])};
}

bool Frustum::inside_local(const Eigen::Vector3d& p) const {
  if (p.z() < lower_end() || p.z() > upper_end()) return false;
  const auto [cx, cy] = center_at(p.z());
  const auto [ra, rb] = radii_at(p.z());
  const double dx = (p.x() - cx) / ra, dy = (p.y() - cy) / rb;
  return dx * dx + dy * dy <= 1.0;
}

double Superellipsoid::level_local(const Eigen::Vector3d& p) const {
  const double dx = std::fabs(p.x() - center[0]) / radii[0];
  const double dy = (p.y() - center[1]) / radii[1];
  const double dz = (p.z() - center[2]) / radii[2];
  const double fx = exponent == 2 ? dx * dx : std::pow(dx, exponent);
  return fx + dy * dy + dz * dz - 1.0;
}

bool Superellipsoid::inside_local(const Eigen::Vector3d& p) const { return level_local(p) <= 0; }

bool femur_inside_local(const FemurParams& p, const Eigen::Vector3d& q) {
  if (p.condyle_medial.inside_local(q) || p.condyle_lateral.inside_local(q)) return true;
  if (p.shaft.inside_local(q)) return true;
  if (!p.trochlea.inside_local(q)) return false;
  if (!p.has_groove) return true;
  const double dx = q.x() - p.groove_center[0], dy = q.y() - p.groove_center[1];
  return dx * dx + dy * dy >= p.groove_radius * p.groove_radius;
}

double TibiaParams::plateau_top(double x, double y) const {
  for (const TibiaCompartment* c : {&compartment_medial, &compartment_lateral}) {
    const double dx = (x - c->center[0]) / c->radii[0], dy = (y - c->center[1]) / c->radii[1];
    const double q2 = dx * dx + dy * dy;
    if (q2 < 1.0) return -c->depth * (1.0 - q2);
  }
  return 0.0;
}

bool tibia_inside_local(const TibiaParams& p, const Eigen::Vector3d& q) {
  if (p.eminence.inside_local(q) || p.shaft.inside_local(q)) return true;
  if (q.z() < p.plateau_z_bottom || q.z() > 0) return false;
  const double n = p.plateau_exponent;
  const double fx = std::fabs(q.x() - p.plateau_center[0]) / p.plateau_radii[0];
  const double fy = std::fabs(q.y() - p.plateau_center[1]) / p.plateau_radii[1];
  if (std::pow(fx, n) + std::pow(fy, n) > 1.0) return false;
  return q.z() <= p.plateau_top(q.x(), q.y());
}

Status FemurParams::validate() const {
  const JsonPath root;
  VOXMESH_RETURN_IF_ERROR(validate_superellipsoid(condyle_medial, root.child("condyle_medial")));
  VOXMESH_RETURN_IF_ERROR(validate_superellipsoid(condyle_lateral, root.child("condyle_lateral")));
  VOXMESH_RETURN_IF_ERROR(validate_superellipsoid(trochlea, root.child("trochlea")));
  if (has_groove)
    VOXMESH_RETURN_IF_ERROR(check_positive(root.child("groove.radius"), groove_radius));
  VOXMESH_RETURN_IF_ERROR(validate_frustum(shaft, root.child("shaft")));
  const double med_inner = condyle_medial.center[0] - condyle_medial.radii[0];
  const double lat_inner = condyle_lateral.center[0] + condyle_lateral.radii[0];
  if (!(condyle_medial.center[0] > 0 && condyle_lateral.center[0] < 0)) {
    return key_error(root.child("condyle_medial.center[0]"),
                     "the medial condyle must lie at x > 0 and the lateral at x < 0, got " +
                         num(condyle_medial.center[0]) + " and " + num(condyle_lateral.center[0]));
  }
  if (!(med_inner > lat_inner)) {
    return key_error(root.child("condyle_medial.radii[0]"),
                     "the condyles overlap: no intercondylar notch (medial inner edge x = " +
                         num(med_inner) + " <= lateral inner edge x = " + num(lat_inner) + ")");
  }
  return Status::ok();
}

Status TibiaParams::validate() const {
  const JsonPath root;
  VOXMESH_RETURN_IF_ERROR(check_positive(root.child("plateau.radii"), plateau_radii));
  if (!(plateau_exponent >= 2 && plateau_exponent <= 20)) {
    return key_error(root.child("plateau.exponent"),
                     "must be in [2, 20], got " + num(plateau_exponent));
  }
  if (!(plateau_z_bottom < 0)) {
    return key_error(root.child("plateau.z_bottom"),
                     "must be < 0 (the plateau's top is z = 0), got " + num(plateau_z_bottom));
  }
  const char* names[2] = {"compartment_medial", "compartment_lateral"};
  const TibiaCompartment* cs[2] = {&compartment_medial, &compartment_lateral};
  for (int i = 0; i < 2; ++i) {
    const JsonPath at = root.child(names[i]);
    VOXMESH_RETURN_IF_ERROR(check_positive(at.child("radii"), cs[i]->radii));
    if (!(cs[i]->depth >= 0 && cs[i]->depth < -plateau_z_bottom)) {
      return key_error(at.child("depth"), "must be in [0, plateau thickness " +
                                              num(-plateau_z_bottom) + "), got " +
                                              num(cs[i]->depth));
    }
    // The rim ellipse inside the plateau footprint: sample its boundary finely (the
    // footprint is convex, so the rim's boundary decides).
    const double n = plateau_exponent;
    for (int k = 0; k < 720; ++k) {
      const double a = 2 * M_PI * k / 720;
      const double x = cs[i]->center[0] + cs[i]->radii[0] * std::cos(a);
      const double y = cs[i]->center[1] + cs[i]->radii[1] * std::sin(a);
      const double fx = std::fabs(x - plateau_center[0]) / plateau_radii[0];
      const double fy = std::fabs(y - plateau_center[1]) / plateau_radii[1];
      if (std::pow(fx, n) + std::pow(fy, n) > 1.0) {
        return key_error(at.child("radii"), "the compartment's rim leaves the plateau");
      }
    }
  }
  if (!(compartment_medial.center[0] - compartment_medial.radii[0] >
        compartment_lateral.center[0] + compartment_lateral.radii[0])) {
    return key_error(root.child("compartment_medial.center[0]"),
                     "the compartments overlap or lie on the wrong sides (medial at +x)");
  }
  VOXMESH_RETURN_IF_ERROR(validate_superellipsoid(eminence, root.child("eminence")));
  VOXMESH_RETURN_IF_ERROR(validate_frustum(shaft, root.child("shaft")));
  if (!(shaft.upper_end() > plateau_z_bottom)) {
    return key_error(root.child("shaft.z_top"), "the shaft must reach into the plateau (z_top > " +
                                                    num(plateau_z_bottom) + ")");
  }
  return Status::ok();
}

Result<FemurParams> parse_femur(const nlohmann::json& object, const JsonPath& at) {
  VOXMESH_RETURN_IF_ERROR(check_known_keys(
      object, at,
      with_common({"frame", "condyle_medial", "condyle_lateral", "trochlea", "groove", "shaft"})));
  FemurParams p;
  auto frame_json = object_key(object, at, "frame");
  if (!frame_json) return frame_json.status();
  auto frame = parse_frame(**frame_json, at.child("frame"));
  if (!frame) return frame.status();
  p.frame = *frame;
  VOXMESH_RETURN_IF_ERROR(
      parse_superellipsoid(object, at, "condyle_medial", true, &p.condyle_medial));
  VOXMESH_RETURN_IF_ERROR(
      parse_superellipsoid(object, at, "condyle_lateral", true, &p.condyle_lateral));
  VOXMESH_RETURN_IF_ERROR(parse_superellipsoid(object, at, "trochlea", true, &p.trochlea));
  p.has_groove = object.contains("groove");
  if (p.has_groove) {
    auto g = object_key(object, at, "groove");
    if (!g) return g.status();
    const JsonPath gat = at.child("groove");
    VOXMESH_RETURN_IF_ERROR(check_known_keys(**g, gat, {"center", "radius"}));
    VOXMESH_RETURN_IF_ERROR(read_array(**g, gat, "center", &p.groove_center));
    VOXMESH_RETURN_IF_ERROR(read_number(**g, gat, "radius", &p.groove_radius));
  }
  VOXMESH_RETURN_IF_ERROR(parse_frustum(object, at, &p.shaft));
  if (auto s = p.validate(); !s) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        JsonPath{at.file, ""}.prefix() + (at.key.empty() ? "" : at.key + ".") + s.message());
  }
  return p;
}

Result<TibiaParams> parse_tibia(const nlohmann::json& object, const JsonPath& at) {
  VOXMESH_RETURN_IF_ERROR(
      check_known_keys(object, at,
                       with_common({"frame", "plateau", "compartment_medial", "compartment_lateral",
                                    "eminence", "shaft"})));
  TibiaParams p;
  auto frame_json = object_key(object, at, "frame");
  if (!frame_json) return frame_json.status();
  auto frame = parse_frame(**frame_json, at.child("frame"));
  if (!frame) return frame.status();
  p.frame = *frame;
  auto pl = object_key(object, at, "plateau");
  if (!pl) return pl.status();
  const JsonPath pat = at.child("plateau");
  VOXMESH_RETURN_IF_ERROR(check_known_keys(**pl, pat, {"center", "radii", "exponent", "z_bottom"}));
  VOXMESH_RETURN_IF_ERROR(read_array(**pl, pat, "center", &p.plateau_center));
  VOXMESH_RETURN_IF_ERROR(read_array(**pl, pat, "radii", &p.plateau_radii));
  VOXMESH_RETURN_IF_ERROR(read_number(**pl, pat, "exponent", &p.plateau_exponent));
  VOXMESH_RETURN_IF_ERROR(read_number(**pl, pat, "z_bottom", &p.plateau_z_bottom));
  VOXMESH_RETURN_IF_ERROR(
      parse_compartment(object, at, "compartment_medial", &p.compartment_medial));
  VOXMESH_RETURN_IF_ERROR(
      parse_compartment(object, at, "compartment_lateral", &p.compartment_lateral));
  VOXMESH_RETURN_IF_ERROR(parse_superellipsoid(object, at, "eminence", false, &p.eminence));
  VOXMESH_RETURN_IF_ERROR(parse_frustum(object, at, &p.shaft));
  if (auto s = p.validate(); !s) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        JsonPath{at.file, ""}.prefix() + (at.key.empty() ? "" : at.key + ".") + s.message());
  }
  return p;
}

nlohmann::json femur_to_json(const FemurParams& p) {
  nlohmann::json j = {{"frame", frame_to_json(p.frame)},
                      {"condyle_medial", superellipsoid_json(p.condyle_medial, true)},
                      {"condyle_lateral", superellipsoid_json(p.condyle_lateral, true)},
                      {"trochlea", superellipsoid_json(p.trochlea, true)},
                      {"shaft", frustum_json(p.shaft)}};
  if (p.has_groove) j["groove"] = {{"center", p.groove_center}, {"radius", p.groove_radius}};
  return j;
}

nlohmann::json tibia_to_json(const TibiaParams& p) {
  auto comp = [](const TibiaCompartment& c) {
    return nlohmann::json{{"center", c.center}, {"radii", c.radii}, {"depth", c.depth}};
  };
  return {{"frame", frame_to_json(p.frame)},
          {"plateau",
           {{"center", p.plateau_center},
            {"radii", p.plateau_radii},
            {"exponent", p.plateau_exponent},
            {"z_bottom", p.plateau_z_bottom}}},
          {"compartment_medial", comp(p.compartment_medial)},
          {"compartment_lateral", comp(p.compartment_lateral)},
          {"eminence", superellipsoid_json(p.eminence, false)},
          {"shaft", frustum_json(p.shaft)}};
}

std::unique_ptr<Shape> make_femur_shape(const FemurParams& p) {
  return std::make_unique<FemurShape>(p);
}

std::unique_ptr<Shape> make_tibia_shape(const TibiaParams& p) {
  return std::make_unique<TibiaShape>(p);
}

namespace {

template <std::size_t N>
void add_array(std::vector<ParamRef>* out, const std::string& key, std::array<double, N>* a,
               bool scales, bool positive) {
  for (std::size_t i = 0; i < N; ++i) {
    out->push_back({key + "[" + std::to_string(i) + "]", &(*a)[i], scales, positive});
  }
}

void add_superellipsoid(std::vector<ParamRef>* out, const std::string& key, Superellipsoid* e,
                        bool with_exponent) {
  add_array(out, key + ".center", &e->center, true, false);
  add_array(out, key + ".radii", &e->radii, true, true);
  if (with_exponent) out->push_back({key + ".exponent", &e->exponent, false, true});
}

void add_frustum(std::vector<ParamRef>* out, Frustum* f) {
  add_array(out, "shaft.center_bottom", &f->center_bottom, true, false);
  add_array(out, "shaft.center_top", &f->center_top, true, false);
  add_array(out, "shaft.radii_bottom", &f->radii_bottom, true, true);
  add_array(out, "shaft.radii_top", &f->radii_top, true, true);
  out->push_back({"shaft.z_bottom", &f->z_bottom, true, false});
  out->push_back({"shaft.z_top", &f->z_top, true, false});
}

}  // namespace

std::vector<ParamRef> femur_param_refs(FemurParams* p) {
  std::vector<ParamRef> out;
  add_superellipsoid(&out, "condyle_medial", &p->condyle_medial, true);
  add_superellipsoid(&out, "condyle_lateral", &p->condyle_lateral, true);
  add_superellipsoid(&out, "trochlea", &p->trochlea, true);
  if (p->has_groove) {
    add_array(&out, "groove.center", &p->groove_center, true, false);
    out.push_back({"groove.radius", &p->groove_radius, true, true});
  }
  add_frustum(&out, &p->shaft);
  return out;
}

std::vector<ParamRef> tibia_param_refs(TibiaParams* p) {
  std::vector<ParamRef> out;
  add_array(&out, "plateau.center", &p->plateau_center, true, false);
  add_array(&out, "plateau.radii", &p->plateau_radii, true, true);
  out.push_back({"plateau.exponent", &p->plateau_exponent, false, true});
  out.push_back({"plateau.z_bottom", &p->plateau_z_bottom, true, false});
  for (auto [key, c] :
       {std::pair<std::string, TibiaCompartment*>{"compartment_medial", &p->compartment_medial},
        {"compartment_lateral", &p->compartment_lateral}}) {
    add_array(&out, key + ".center", &c->center, true, false);
    add_array(&out, key + ".radii", &c->radii, true, true);
    out.push_back({key + ".depth", &c->depth, true, false});
  }
  add_superellipsoid(&out, "eminence", &p->eminence, false);
  add_frustum(&out, &p->shaft);
  return out;
}

void scale_param_refs(const std::vector<ParamRef>& refs, double s) {
  for (const ParamRef& r : refs) {
    if (r.scales) *r.value *= s;
  }
}

}  // namespace voxmesh::templates
