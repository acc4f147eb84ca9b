// The meniscus template: the 13-parameter C-shaped wedge of the SimBio design.
//
// In the frame's local coordinates (x, y, z) along (u, v, w) (frame.h), the ring axis is
// z, pointing from the tibial to the femoral side. At angle t (radians, from u towards v,
// 0 <= t <= Theta) the cross-section lies in the half-plane spanned by the radial
// direction (cos t, sin t, 0) and z; in (radius r, height h) it is the trapezoid
//
//        h ^            (r_outer, h_outer)
//          |      ..-----+
//   h_inner+ ..---       |      inner rim: r = r_inner(t), outer rim: r = r_outer(t)
//          +             |      tibial (bottom) face: h = 0
//          |             |      femoral (top) face: the line from (r_inner, h_inner)
//          +-------------+-> r                       to (r_outer, h_outer)
//     (r_inner, 0)   (r_outer, 0)
//
// with q(t) = a + b t + c t^2 for q in {r_inner, r_outer, h_inner, h_outer}. Horns: the end
// faces at t = 0 and t = Theta. Valid where 0 < r_inner < r_outer, 0 <= h_inner and
// 0 < h_outer for every t in [0, Theta].
//
// Parametric coordinates of a point of the solid (what pre-mesh nodes carry):
//   tau in [0, 1]: angle fraction, t = tau * Theta;
//   rho in [0, 1]: radial fraction, r = r_inner + rho (r_outer - r_inner);
//   eta in [0, 1]: height fraction, h = eta * (h_inner + rho (h_outer - h_inner)).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/frame.h"
#include "voxmesh/templates/json_fields.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

struct MeniscusParams {
  enum class Side { kMedial, kLateral };
  Side side = Side::kMedial;
  double angle_deg = 270;  // Theta, 0 < Theta <= 360
  // Coefficients [a, b, c] of q(t) = a + b t + c t^2, t in radians; mm.
  std::array<double, 3> r_inner{15, 0, 0};
  std::array<double, 3> r_outer{22, 0, 0};
  std::array<double, 3> h_inner{0.5, 0, 0};
  std::array<double, 3> h_outer{6, 0, 0};
  Frame frame;

  double angle_rad() const { return angle_deg * M_PI / 180.0; }
  // kInvalidArgument naming the key and the angle where the shape degenerates
  // ("r_inner >= r_outer at t = 2.41 rad (138 deg)"); checks the quadratics exactly
  // (their extrema), not by sampling.
  Status validate() const;
};

// The 13 shape parameters as one array, the order Ceres sees them in:
//   [Theta (rad), r_inner a b c, r_outer a b c, h_inner a b c, h_outer a b c].
constexpr int kMeniscusParameterCount = 13;
std::array<double, kMeniscusParameterCount> meniscus_parameter_vector(const MeniscusParams& m);
// Writes the vector back (side and frame kept).
void set_meniscus_parameter_vector(const std::array<double, kMeniscusParameterCount>& x,
                                   MeniscusParams* m);

template <typename T>
T quadratic(const T* abc, const T& t) {
  return abc[0] + t * (abc[1] + t * abc[2]);
}

// The local point (frame coordinates) of parametric coordinates (tau, rho, eta), for any
// scalar type T (double, ceres::Jet): p points at the 13-parameter vector above.
template <typename T>
Eigen::Matrix<T, 3, 1> meniscus_local_point(const T* p, double tau, double rho, double eta) {
  using std::cos;
  using std::sin;
  const T t = p[0] * T(tau);
  const T ri = quadratic(p + 1, t);
  const T ro = quadratic(p + 4, t);
  const T hi = quadratic(p + 7, t);
  const T ho = quadratic(p + 10, t);
  const T r = ri + T(rho) * (ro - ri);
  const T h = T(eta) * (hi + T(rho) * (ho - hi));
  return {r * cos(t), r * sin(t), h};
}

// Volume by Pappus' theorem for a section that varies with the angle: the solid is swept
// by the trapezoid A(t), so V = integral over t of the first moment of A(t) about the ring
// axis, M(t) = h_i (r_o^2 - r_i^2) / 2 + (h_o - h_i)(r_o - r_i)(2 r_o + r_i) / 6 (the
// integral of r over the trapezoid). M is a polynomial of degree 6 in t, integrated exactly
// by 4-point Gauss-Legendre quadrature. mm^3.
double meniscus_volume_pappus(const MeniscusParams& m);
// M(t) above (mm^3 per radian): the integrand of meniscus_volume_pappus.
double meniscus_first_moment(const MeniscusParams& m, double t);

// The per-type hooks template.h dispatches to (each template type provides the same four):
// "meniscus"; the exact solid in world coordinates (frame applied; inside: the local
// point's angle in [0, 2 pi) is <= Theta, r_inner(t) <= r <= r_outer(t), 0 <= h <= top(r, t));
// the type's keys as JSON; and its parser (the keys side, angle_deg, r_inner, r_outer,
// h_inner, h_outer, frame; validated; errors name file and key).
inline const char* params_type_name(const MeniscusParams&) { return "meniscus"; }
std::unique_ptr<Shape> make_params_shape(const MeniscusParams& m);
nlohmann::json params_to_json(const MeniscusParams& m);
// `object` is the whole template object; `known` are the common keys (schema, type, name,
// label) that the unknown-key check must accept besides the meniscus keys.
Result<MeniscusParams> parse_meniscus(const nlohmann::json& object, const JsonPath& at,
                                      const std::vector<std::string>& known);

}  // namespace voxmesh::templates
