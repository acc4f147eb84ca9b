// Bone templates: the distal femur and the proximal tibia, each a union (and difference)
// of simple solids with closed-form inside tests, so that the inside test is exact and
// voxelisation needs no approximation. Keys, units and the drawings of both shapes are in
// templates/README.md ("Distal femur", "Proximal tibia").
//
// Local frames (frame.h; a mirrored, left-handed frame is allowed, e.g. a right knee in
// LPS): x medial-lateral (+x medial), y anterior, z proximal.
//
// Femur (origin on the flexion axis, which is the local x axis):
//   condyles   |x - cx|^n / a^n + (y - cy)^2 / b^2 + (z - cz)^2 / c^2 <= 1, one medial, one
//              lateral (a superellipsoid: flat across, round in the sagittal plane, n >= 2);
//   trochlea   a superellipsoid (as the condyles) anterior-proximal of the condyles, its
//              sagittal ellipse containing the flexion axis (so that the rays of the
//              femoral cartilage never graze it), minus the patellar groove
//              (x - gx)^2 + (y - gy)^2 < gr^2 (a cylinder along z; optional);
//   shaft      an elliptic cone frustum along z, centre and radii linear in z between
//              z_bottom and z_top (the cut plane, the image top in the defaults).
//   The intercondylar notch is the gap between the condyles distally and posteriorly.
// Tibia (origin at the centre of the plateau's top plane z = 0):
//   plateau    |x - px|^n / a^n + |y - py|^n / b^n <= 1 with z_bottom <= z <= top(x, y), where
//              top = 0 outside the compartments and -d (1 - q^2) inside a compartment's
//              rim ellipse (q the normalised elliptic radius: a paraboloid dish, depth d);
//   eminence   an ellipsoid (the intercondylar ridge), added;
//   shaft      an elliptic cone frustum along z, cut at z_bottom (the image bottom).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/frame.h"
#include "voxmesh/templates/json_fields.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

// Elliptic cone frustum along local z: at height z in [z_bottom, z_top], the ellipse with
// centre and radii interpolated linearly between the bottom and top values. mm.
struct Frustum {
  std::array<double, 2> center_bottom{0, 0};
  std::array<double, 2> center_top{0, 0};
  std::array<double, 2> radii_bottom{15, 15};
  std::array<double, 2> radii_top{15, 15};
  double z_bottom = 0;
  double z_top = 50;
  // Where the solid ends along z (its cut planes), by default z_bottom and z_top. A cut
  // beyond the frustum continues it as an elliptic cylinder with that end's centre and
  // radii; a cut inside it shortens it with the rest unchanged. A bone's shaft is cut where
  // the image ends, so a fit gives the template the patient's length this way
  // (fit_structure.h, open ends). JSON keys "cut_bottom", "cut_top", optional.
  std::optional<double> cut_bottom, cut_top;
  double lower_end() const { return cut_bottom.value_or(z_bottom); }
  double upper_end() const { return cut_top.value_or(z_top); }
  // The axis point at height z (the end's centre beyond the frustum) and the radii there.
  std::array<double, 2> center_at(double z) const;
  std::array<double, 2> radii_at(double z) const;
  bool inside_local(const Eigen::Vector3d& p) const;
};

// |x - cx|^n / a^n + (y - cy)^2 / b^2 + (z - cz)^2 / c^2 <= 1 (n = 2: an ellipsoid). mm.
struct Superellipsoid {
  std::array<double, 3> center{0, 0, 0};
  std::array<double, 3> radii{10, 10, 10};
  double exponent = 2;  // n >= 2, in x only
  bool inside_local(const Eigen::Vector3d& p) const;
  // The implicit function F - 1 (negative inside).
  double level_local(const Eigen::Vector3d& p) const;
};

struct FemurParams {
  Superellipsoid condyle_medial;   // centre on or near the flexion axis, +x side
  Superellipsoid condyle_lateral;  // -x side
  Superellipsoid trochlea;         // flat across (exponent 4..8), round sagittally
  bool has_groove = true;
  std::array<double, 2> groove_center{0, 50};  // (x, y) of the cylinder axis, mm
  double groove_radius = 12;                   // mm; the groove removes it from the trochlea
  Frustum shaft;
  Frame frame;

  // Positive radii, exponents in [2, 20], shaft z_bottom < z_top; the condyles lie on
  // their sides (medial centre x > lateral centre x, without overlapping); the flexion
  // axis point (0, 0, 0) inside a condyle or between them. Messages name the key.
  Status validate() const;
};

struct TibiaCompartment {
  std::array<double, 2> center{0, 0};   // (x, y) of the dish, mm
  std::array<double, 2> radii{15, 20};  // rim ellipse half-axes, mm
  double depth = 1.5;                   // mm, >= 0
};

struct TibiaParams {
  std::array<double, 2> plateau_center{0, 0};   // (x, y), mm
  std::array<double, 2> plateau_radii{35, 24};  // superellipse half-axes, mm
  double plateau_exponent = 2.5;                // n >= 2
  double plateau_z_bottom = -12;                // mm, < 0 (the top plane is z = 0)
  TibiaCompartment compartment_medial;
  TibiaCompartment compartment_lateral;
  Superellipsoid eminence;  // exponent 2
  Frustum shaft;            // its z_bottom is the cut plane
  Frame frame;

  // Positive sizes; compartments inside the plateau footprint, disjoint, on their sides;
  // dish depth below the slab thickness; the shaft reaching the plateau. Messages name
  // the key.
  Status validate() const;
  // The plateau's top surface top(x, y) (local mm): 0, or inside a compartment's rim the
  // dish -d (1 - q^2).
  double plateau_top(double x, double y) const;
};

// Parsing: `object` is a template's root object (the common keys schema, type, name,
// label, provenance are accepted and left to the caller); the type-specific keys are
// checked and the result validated. Errors name the key ("distal_femur.json:
// condyle_medial.radii[1]: must be > 0").
Result<FemurParams> parse_femur(const nlohmann::json& object, const JsonPath& at);
Result<TibiaParams> parse_tibia(const nlohmann::json& object, const JsonPath& at);
// The type-specific keys (frame included); parse_* of them (with the common keys) gives
// the same parameters back.
nlohmann::json femur_to_json(const FemurParams& p);
nlohmann::json tibia_to_json(const TibiaParams& p);

// The solids in world coordinates (frame applied). Inside tests exact; level() is the
// minimum/maximum combination of the primitives' scaled implicit functions.
std::unique_ptr<Shape> make_femur_shape(const FemurParams& p);
std::unique_ptr<Shape> make_tibia_shape(const TibiaParams& p);
// The same, in local coordinates (what the cartilage templates ray-cast against).
bool femur_inside_local(const FemurParams& p, const Eigen::Vector3d& local);
bool tibia_inside_local(const TibiaParams& p, const Eigen::Vector3d& local);

// The scalar shape parameters of a template, by their JSON key ("condyle_medial.radii[1]",
// "shaft.z_top"), pointing into the struct: what parameters.h turns into ShapeParameter
// lists. `scales`: a length or a local position, multiplied by s under a similarity with
// scale s (exponents and angles are not). `positive`: must stay > 0. The frame is not
// included.
struct ParamRef {
  std::string key;
  double* value;
  bool scales;
  bool positive;
};
std::vector<ParamRef> femur_param_refs(FemurParams* p);
std::vector<ParamRef> tibia_param_refs(TibiaParams* p);
// Multiplies every `scales` parameter by s (> 0); the frame is left to the caller.
void scale_param_refs(const std::vector<ParamRef>& refs, double s);

// The hooks of the template-file machinery (template.h): type name, shape, JSON keys,
// parameter references.
inline const char* params_type_name(const FemurParams&) { return "femur"; }
inline const char* params_type_name(const TibiaParams&) { return "tibia"; }
inline std::unique_ptr<Shape> make_params_shape(const FemurParams& p) {
  return make_femur_shape(p);
}
inline std::unique_ptr<Shape> make_params_shape(const TibiaParams& p) {
  return make_tibia_shape(p);
}
inline nlohmann::json params_to_json(const FemurParams& p) { return femur_to_json(p); }
inline nlohmann::json params_to_json(const TibiaParams& p) { return tibia_to_json(p); }
inline std::vector<ParamRef> param_refs(FemurParams* p) { return femur_param_refs(p); }
inline std::vector<ParamRef> param_refs(TibiaParams* p) { return tibia_param_refs(p); }
inline Frame* params_frame(FemurParams* p) { return &p->frame; }
inline Frame* params_frame(TibiaParams* p) { return &p->frame; }

}  // namespace voxmesh::templates
