// A smooth, invertible random deformation for the synthetic knee (knee_phantom.h).
//
// The deformation is stored as the map from phantom (image, world) space BACK to template
// space,
//     phi(x) = x + d(x),     d(x) = sum_k a_k exp(-|x - c_k|^2 / (2 s_k^2)),
// a sum of Gaussian radial basis functions with centres c_k (mm), vector amplitudes a_k
// (mm) and widths s_k (mm). This direction makes voxelisation exact: a voxel centre x of
// the phantom gets the label of the template solid that contains phi(x), an exact inside
// test at one point. The forward map (template -> phantom, what a fitter is scored
// against) is the inverse phi^-1, computed by fixed-point iteration.
//
// Bounds (why phi is a diffeomorphism). The Jacobian of one term is the rank-one matrix
//     J_k(x) = -a_k (x - c_k)^T / s_k^2 * exp(-|x - c_k|^2 / (2 s_k^2)),
// whose spectral norm is |a_k| * (r / s_k^2) exp(-r^2 / (2 s_k^2)), r = |x - c_k|. With
// q = r / s_k that is (|a_k| / s_k) q exp(-q^2 / 2), and q exp(-q^2 / 2) has its maximum
// e^{-1/2} at q = 1. So for every x
//     |grad d(x)|_2 <= sum_k |J_k(x)|_2 <= L := e^{-1/2} sum_k |a_k| / s_k,
//     |d(x)| <= D := sum_k |a_k|.
// make_random_deformation scales the amplitudes so that L <= gradient_bound (< 1) and
// D <= max_displacement_mm. Then, for any y, the map g(x) = y - d(x) is a contraction
// of R^3 (|g(x) - g(x')| <= L |x - x'| by the mean value inequality on the convex R^3),
// so by Banach's fixed-point theorem phi(x) = y has exactly one solution: phi is a
// bijection. Its Jacobian I + grad d has singular values in [1 - L, 1 + L], so
// det >= (1 - L)^3 > 0: phi is an orientation-preserving diffeomorphism, and so is its
// inverse. The fixed-point iteration x_{n+1} = y - d(x_n) converges linearly with rate L,
// and |x_{n+1} - x*| <= L / (1 - L) |x_{n+1} - x_n| (a priori bound of the Banach
// iteration), which is the stopping rule of `inverse`.
//
// Determinism: the RNG is std::mt19937_64 (its output sequence is fixed by the C++
// standard) mapped to doubles by our own arithmetic (rng_uniform below), never by std::
// distributions, whose output differs between standard libraries.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

// Uniform in [0, 1): the top 53 bits of one draw (same on every platform).
double rng_uniform(std::mt19937_64& rng);
// Uniform in [lo, hi).
double rng_uniform(std::mt19937_64& rng, double lo, double hi);
// A uniformly distributed unit vector (rejection sampling in the cube: arithmetic only).
Eigen::Vector3d rng_unit_vector(std::mt19937_64& rng);

struct RadialBasisTerm {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     // c_k, mm
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  // a_k, mm
  double width = 1;                                     // s_k, mm, > 0
};

struct DeformationOptions {
  int count = 12;                    // number of Gaussian terms, >= 0 (0: identity)
  double max_displacement_mm = 3.0;  // D: |d(x)| <= this everywhere, >= 0
  double gradient_bound = 0.3;       // L: |grad d(x)|_2 <= this everywhere, in [0, 0.9]
  double min_width_mm = 20;          // widths s_k uniform in [min, max], > 0
  double max_width_mm = 35;
  Status validate() const;
};

class Deformation {
 public:
  Deformation() = default;  // the identity
  explicit Deformation(std::vector<RadialBasisTerm> terms) : terms_(std::move(terms)) {}

  const std::vector<RadialBasisTerm>& terms() const { return terms_; }
  // d(x), mm.
  Eigen::Vector3d displacement(const Eigen::Vector3d& x) const;
  // grad d(x): rows = components of d, columns = derivatives.
  Eigen::Matrix3d gradient(const Eigen::Vector3d& x) const;
  // phi(x) = x + d(x): phantom -> template space.
  Eigen::Vector3d to_template(const Eigen::Vector3d& x) const { return x + displacement(x); }
  // phi^-1(y): template -> phantom space, by fixed-point iteration to `tolerance_mm` (the
  // a priori error bound above; requires gradient_bound() < 1). kInternal if it does not
  // converge in 200 iterations (impossible when the bound holds).
  Result<Eigen::Vector3d> to_phantom(const Eigen::Vector3d& y, double tolerance_mm = 1e-9) const;
  // L = e^{-1/2} sum |a_k| / s_k and D = sum |a_k| (the proven bounds).
  double gradient_bound() const;
  double displacement_bound() const;

  // The same field seen through an isometry m(x) = R x + t (R orthogonal, e.g. the
  // mirror of a left knee): the deformation d' with x + d'(x) = m(phi(m^-1(x))), i.e.
  // d'(x) = R d(m^-1(x)): centres c -> m(c), amplitudes a -> R a, widths kept. Same bounds.
  Deformation transformed(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& shift) const;

  // {"type": "gaussian_rbf", "direction": "phantom_to_template", "terms": [{"centre",
  // "amplitude", "width"}, ...], "gradient_bound", "displacement_bound"}.
  nlohmann::json to_json() const;
  static Result<Deformation> from_json(const nlohmann::json& json);

 private:
  std::vector<RadialBasisTerm> terms_;
};

// `count` terms with centres uniform in `region`, widths uniform in [min, max], amplitude
// directions uniform on the sphere and magnitudes uniform in [0, 1), then all amplitudes
// scaled by one factor so that the bounds are max_displacement_mm and gradient_bound
// (the tighter one is reached with equality).
Result<Deformation> make_random_deformation(const DeformationOptions& options, const Box& region,
                                            std::mt19937_64& rng);

}  // namespace voxmesh::templates
