// Analytic potentials in multi-layer spheres (shared/docs/validation.md), in SI units at
// the interface: positions in mm (the mesh's), potentials in V, gradients in V/m, dipole
// moments in A m, conductivities in S/m. Radial/tangential anisotropy is exact in both.
#pragma once

#include <array>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/sphere_model.h"

namespace voxmesh::fem {

using Vec3 = std::array<double, 3>;

// The l = 1 (uniform-field) solution: in shell k, u = (A_k r^nu_k + B_k r^-(nu_k+1)) cos t,
// r in metres from the centre, t the angle to +z, nu_k = (-1 + sqrt(1 + 8 st/sr)) / 2
// (1 when isotropic), B_0 = 0. Continuity of u and of sigma_r du/dr at every interface.
struct UniformFieldSolution {
  enum class Variant {
    // Spheres in an exterior isotropic medium (sigma_exterior) that fills the rest of
    // space: the coefficient of the last (exterior) term is A_N = -E0, B_N unknown;
    // N + 1 coefficient pairs.
    kEmbedded,
    // u = U0 cos t on the outer sphere r = R_N, no exterior; N coefficient pairs.
    kDirichletOuterSphere,
  };
  Variant variant = Variant::kEmbedded;
  ShellModel model;
  double sigma_exterior = 0.33;  // S/m, kEmbedded only
  // kEmbedded: E0 in V/m, the field far away is E0 along +z (u -> -E0 z).
  // kDirichletOuterSphere: U0 in V, u = U0 cos t on r = R_N.
  double amplitude = 1.0;
  std::vector<double> a, b, nu;  // per shell (+ exterior): SI (r in metres)

  // Potential (V) and gradient (V/m) at a point in mm. Beyond R_N (kDirichletOuterSphere)
  // the outer shell's expression is continued. On an interface r = R_k the outer shell's
  // expression is used (both agree in u). At the exact centre the gradient is A_0 e_z
  // when nu_0 = 1 (isotropic shell 0), the limit 0 when nu_0 > 1 (sigma_t > sigma_r), and
  // 0 as well when nu_0 < 1, where the field is singular (|grad u| ~ r^(nu_0 - 1)).
  double potential(const Vec3& x_mm) const;
  Vec3 gradient(const Vec3& x_mm) const;
};

// Solves the interface conditions as one small dense system (LU with partial pivoting),
// coefficients scaled by R_N so it stays well conditioned under strong anisotropy:
// embedded 2N unknowns (A_0..A_{N-1}, B_1..B_N), Dirichlet 2N - 1 (A_0..A_{N-1},
// B_1..B_{N-1}). kInvalidArgument for an invalid model, a non-finite amplitude or
// (kEmbedded) a non-positive sigma_exterior; kInternal if the system is singular.
// Matches the doc's check values to their 7 printed digits and an independent sweep to
// 1e-12.
Result<UniformFieldSolution> solve_uniform_field(const ShellModel& model,
                                                 UniformFieldSolution::Variant variant,
                                                 double sigma_exterior = 0.33,
                                                 double amplitude = 1.0);

struct Dipole {
  Vec3 position_mm{0, 0, 0};
  Vec3 moment_am{0, 0, 1};  // A m
};

struct DipoleSeriesOptions {
  // Relative: the estimated tail of the direction-independent term bound, against the
  // sum of the bounds (see dipole_surface_potentials), > 0.
  double tolerance = 1e-12;
  int max_terms = 20000;  // more needed: kInvalidArgument, never a silently truncated sum
};

// What a series evaluation did (optional output).
struct DipoleSeriesReport {
  int terms = 0;  // orders n = 1..terms summed
};

// Potentials (V) on the outer sphere r = R_N at the `directions` (from the centre; any
// non-zero length, normalised here), from the series (doc section 2): radii normalised by
// R_N, per order n the radial functions once (an outward sweep with a running log scale,
// so large n and strong anisotropy never overflow), then P_n and P_n' by recurrences per
// direction. About 0.2 ms per dipole for 200 directions at eccentricity 0.99 (Release,
// this 2-core machine); thread-safe (no state).
//
// Eccentricity convention of the doc's check values: r0 = ecc x R_1, the INNERMOST radius
// (ecc 0.99 of the 4-shell model: 77.22 mm; 0.99 R_N = 91.08 mm would lie in the scalp).
//
// Convergence: the order-n term is bounded for every direction by
// T_n = |c_n p_r| + |d_n| n |p_t| (|P_n| <= 1 and Bernstein's sqrt(1 - x^2) |P_n'| <= n);
// the bounds decay geometrically with a ratio q ~ r0 / R_1, so the neglected tail is
// ~ T_n q / (1 - q); the sum stops once that stays below options.tolerance x (sum of
// the T_n so far) for 3 consecutive orders. At tolerance 1e-12 in the standard 4-shell
// model: 35 / 109 / 170 terms at eccentricity 0.5 / 0.9 / 0.99, radial or tangential (the
// doc: 35 / 110 / 170-190); with a 10:1 anisotropic skull 30 / 70 / 90.
//
// The dipole must lie strictly inside the innermost shell (anisotropy there included; at
// the exact centre only n = 1 contributes). No reference: add a constant or
// average-reference (measures.h) before comparing.
// kInvalidArgument for a dipole outside shell 0, a zero or non-finite direction, an
// invalid model or options, no convergence within options.max_terms, or a dipole at the
// exact centre of an innermost shell with sigma_t < sigma_r (singular there).
Result<std::vector<double>> dipole_surface_potentials(const ShellModel& model, const Dipole& dipole,
                                                      const std::vector<Vec3>& directions,
                                                      const DipoleSeriesOptions& options = {},
                                                      DipoleSeriesReport* report = nullptr);

// `count` near-uniform unit directions (a Fibonacci spiral: z at the centres of `count`
// equal-area bands, longitude advancing by the golden angle), deterministic; empty for
// count < 1. For 200: nearest-neighbour distances 0.87..0.99 x sqrt(4 pi / count).
std::vector<Vec3> sphere_directions(int count);

}  // namespace voxmesh::fem
