// Cartilage templates: layers of given thickness over a bone template, defined in RAY
// coordinates relative to the bone so that the bone-cartilage interface coincides exactly
// with the bone's surface, and the inside test, the volume and the layer pre-mesh
// (layer_mesh.h) all follow from one parametrisation.
//
// Femoral cartilage, in the femur's local frame (bones.h; x along the flexion axis):
// rays perpendicular to the axis, from the axis point (s1, 0, 0) in the direction
//     d(s2) = (0, cos s2, -sin s2)
// (s1 mm along the axis; s2 the angle around it from anterior (0) over distal (90 deg) to
// posterior (180 deg)). rho_b(s1, s2) is where the ray leaves the femur for the last time
// (root finding on the exact inside test, to 1e-10 mm). With the thickness t(s1, s2) the
// cartilage is
//     { a(s1) + rho d(s2) : (s1, s2) in D, rho_b < rho <= rho_b + t }
// with the domain D = [s1_lo, s1_hi] x [s2_lo, s2_hi] minus the notch
// [notch_s1_lo, notch_s1_hi] x [notch_s2, s2_hi] (the intercondylar notch, where the rays
// do not meet the trochlea). Thickness t = base + extra sin(pi u) sin(pi v), with (u, v) in
// [0, 1]^2 the point's fractions of the rectangle: base at the border, thicker centrally.
//
// Tibial cartilage, in the tibia's local frame: vertical rays (along local z) over the
// footprint ellipse ((x - cx)/a)^2 + ((y - cy)/b)^2 <= 1; z_b(x, y) the tibia's top along
// the ray; thickness t = t_rim + (t_center - t_rim)(1 - q^2) with q the normalised elliptic
// radius; the cartilage is { (x, y, z) : (x, y) in the footprint, z_b < z <= z_b + t }.
//
// Exactness: validate() checks, on a grid of rays (femur: every 1 mm x 1 deg; tibia: every
// 0.5 mm), that the bone along each ray is solid from rho_b - t_max - 1 mm up to rho_b
// (the bone is star-shaped along the rays near its surface); it refuses otherwise. Given
// that, a point p at ray coordinate rho lies in the cartilage iff its ray is in the domain,
// p is outside the bone and the point at rho - t(s1, s2) is inside it: two exact inside
// tests of the bone, no root finding.
//
// Each cartilage file names its bone ("bone": "distal_femur.json", relative to the
// cartilage file), reads it, and keeps a copy of the bone's parameters (`bone`). Whoever
// perturbs or moves the bone (the knee phantom, fit-params) must write the perturbed bone
// into the cartilage's copy too (set `bone` to the new FemurParams / TibiaParams), or the
// interface no longer coincides.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/bones.h"
#include "voxmesh/templates/json_fields.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

// The thinnest cartilage a template may have anywhere (mm): below it the layer mesh's
// elements would be flatter than the quality target allows at the default size.
inline constexpr double kMinCartilageThickness = 0.5;

struct FemoralCartilageParams {
  std::string bone_file = "distal_femur.json";  // as written in the file
  FemurParams bone;                             // the copy the layer is defined on
  std::array<double, 2> s1{-30, 30};            // mm along the flexion axis
  std::array<double, 2> s2_deg{-40, 190};       // deg, -90 < lo < hi < 270
  std::array<double, 2> notch_s1{-8, 8};        // mm, inside (s1_lo, s1_hi)
  double notch_s2_deg = 60;                     // deg, in (s2_lo, s2_hi)
  double thickness_base = 2.0;                  // mm, >= kMinCartilageThickness
  double thickness_extra = 0.5;                 // mm, >= 0

  // Keys and the star-shapedness of the bone along the domain's rays (see above); the
  // message names the key ("domain.s2_deg[1]") or the ray ("the femur is not star-shaped
  // along the ray s1 = 31 mm, s2 = 200 deg").
  Status validate() const;

  // The ray geometry (local coordinates of the bone's frame).
  static Eigen::Vector3d direction(double s2_rad) {
    return {0.0, std::cos(s2_rad), -std::sin(s2_rad)};
  }
  bool in_domain(double s1, double s2_deg) const;
  double thickness(double s1, double s2_deg) const;
  double max_thickness() const { return thickness_base + thickness_extra; }
  // rho_b: where the ray (s1, s2) leaves the femur for the last time, to 1e-10 mm;
  // kInvalidArgument when it misses the bone.
  Result<double> bone_distance(double s1, double s2_deg) const;
  // (s1 mm, s2 deg in [-90, 270), rho mm) of a local point.
  static Eigen::Vector3d ray_coordinates(const Eigen::Vector3d& local);
  // The local point of ray coordinates.
  static Eigen::Vector3d local_point(double s1, double s2_deg, double rho) {
    return Eigen::Vector3d(s1, 0, 0) + rho * direction(s2_deg * M_PI / 180.0);
  }
};

struct TibialCartilageParams {
  std::string bone_file = "proximal_tibia.json";
  TibiaParams bone;
  std::array<double, 2> center{18, 0};  // footprint centre (x, y), tibia local, mm
  std::array<double, 2> radii{12, 17};  // footprint half-axes, mm
  double thickness_rim = 1.5;           // mm, >= kMinCartilageThickness
  double thickness_center = 3.0;        // mm, >= thickness_rim

  Status validate() const;
  bool in_footprint(double x, double y) const;
  double thickness(double x, double y) const;
  // z_b: the tibia's top along the vertical line through (x, y), to 1e-10 mm.
  Result<double> bone_height(double x, double y) const;
};

// Parsing, as parse_femur: `object` is the template root, `base_dir` the directory the
// bone path is relative to. Errors name the key; a missing bone file is kFileNotFound
// naming the "bone" key, a bone of the wrong type kInvalidArgument.
Result<FemoralCartilageParams> parse_femoral_cartilage(const nlohmann::json& object,
                                                       const JsonPath& at,
                                                       const std::string& base_dir);
Result<TibialCartilageParams> parse_tibial_cartilage(const nlohmann::json& object,
                                                     const JsonPath& at,
                                                     const std::string& base_dir);
// The type-specific keys ("bone" as the file path, not the copy).
nlohmann::json femoral_cartilage_to_json(const FemoralCartilageParams& p);
nlohmann::json tibial_cartilage_to_json(const TibialCartilageParams& p);

std::unique_ptr<Shape> make_femoral_cartilage_shape(const FemoralCartilageParams& p);
std::unique_ptr<Shape> make_tibial_cartilage_shape(const TibialCartilageParams& p);

// Analytic volumes (mm^3). Femoral: integral over D of (rho_b t + t^2 / 2) ds1 ds2 (the
// polar area element), by 3x3 Gauss-Legendre on cells of about 1 mm x 1 deg (rho_b is
// only piecewise smooth); tibial: closed form pi a b (t_rim + (t_center - t_rim) / 2).
Result<double> femoral_cartilage_volume(const FemoralCartilageParams& p);
double tibial_cartilage_volume(const TibialCartilageParams& p);

// The cartilage's own shape parameters (ParamRef, bones.h): domain and thickness. The
// bone's parameters are not included (they belong to the bone template).
std::vector<ParamRef> femoral_cartilage_param_refs(FemoralCartilageParams* p);
std::vector<ParamRef> tibial_cartilage_param_refs(TibialCartilageParams* p);

// The hooks of the template-file machinery (template.h). A cartilage's frame is its bone
// copy's frame; its param_refs are its own (domain, thickness), not the bone's.
inline const char* params_type_name(const FemoralCartilageParams&) { return "femoral_cartilage"; }
inline const char* params_type_name(const TibialCartilageParams&) { return "tibial_cartilage"; }
inline std::unique_ptr<Shape> make_params_shape(const FemoralCartilageParams& p) {
  return make_femoral_cartilage_shape(p);
}
inline std::unique_ptr<Shape> make_params_shape(const TibialCartilageParams& p) {
  return make_tibial_cartilage_shape(p);
}
inline nlohmann::json params_to_json(const FemoralCartilageParams& p) {
  return femoral_cartilage_to_json(p);
}
inline nlohmann::json params_to_json(const TibialCartilageParams& p) {
  return tibial_cartilage_to_json(p);
}
inline std::vector<ParamRef> param_refs(FemoralCartilageParams* p) {
  return femoral_cartilage_param_refs(p);
}
inline std::vector<ParamRef> param_refs(TibialCartilageParams* p) {
  return tibial_cartilage_param_refs(p);
}
inline Frame* params_frame(FemoralCartilageParams* p) { return &p->bone.frame; }
inline Frame* params_frame(TibialCartilageParams* p) { return &p->bone.frame; }

}  // namespace voxmesh::templates
