// Analytic multi-layer sphere references (shared/docs/validation.md sections 1 and 2).
#include "voxmesh/fem/analytic.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace voxmesh::fem {
namespace {

constexpr double kPi = 3.14159265358979323846;

Status invalid(const std::string& message) {
  return Status::error(ErrorCode::kInvalidArgument, message);
}

// Radial exponent of the order-n solutions r^nu and r^-(nu+1) of
// (sigma_r r^2 y')' = n (n+1) sigma_t y (doc section 2): the roots of
// sigma_r nu (nu + 1) = n (n + 1) sigma_t.
double radial_exponent(int n, double sigma_radial, double sigma_tangential) {
  const double nn = static_cast<double>(n) * (n + 1);
  return 0.5 * (-1.0 + std::sqrt(1.0 + 4.0 * nn * sigma_tangential / sigma_radial));
}

double norm3(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

// ---------------------------------------------------------------------------------------
// l = 1 uniform field

Result<UniformFieldSolution> solve_uniform_field(const ShellModel& model,
                                                 UniformFieldSolution::Variant variant,
                                                 double sigma_exterior, double amplitude) {
  VOXMESH_RETURN_IF_ERROR(model.validate());
  const bool embedded = variant == UniformFieldSolution::Variant::kEmbedded;
  if (embedded && !(std::isfinite(sigma_exterior) && sigma_exterior > 0)) {
    return invalid("uniform field: exterior conductivity must be finite and > 0 S/m");
  }
  if (!std::isfinite(amplitude)) return invalid("uniform field: amplitude must be finite");

  const int n = model.num_shells();
  const int regions = embedded ? n + 1 : n;
  const double r_outer = model.radii_mm.back() * 1e-3;  // m

  UniformFieldSolution s;
  s.variant = variant;
  s.model = model;
  s.sigma_exterior = sigma_exterior;
  s.amplitude = amplitude;
  std::vector<double> sr(regions), st(regions);
  for (int k = 0; k < regions; ++k) {
    sr[k] = k < n ? model.sigma_radial[k] : sigma_exterior;
    st[k] = k < n ? model.sigma_tangential[k] : sigma_exterior;
    s.nu.push_back(radial_exponent(1, sr[k], st[k]));
  }

  // Unknowns in the scaled form u = (a_k rho^nu + b_k rho^-(nu+1)) cos t, rho = r / R_N,
  // which keeps the matrix entries O(1) even for large exponents (strong anisotropy):
  // x = [a_0, a_1, b_1, ..., a_{N-1}, b_{N-1}] and, embedded, b_N (a_N = -E0 R_N is known).
  // Column of a_k: 2k - 1 (k >= 1) or 0; column of b_k: 2k, the exterior's b_N: 2N - 1.
  auto col_a = [](int k) { return k == 0 ? 0 : 2 * k - 1; };
  auto col_b = [n](int k) { return k == n ? 2 * n - 1 : 2 * k; };
  const int unknowns = embedded ? 2 * n : 2 * n - 1;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  const double a_exterior = -amplitude * r_outer;

  // Adds region k's terms at rho (sign +1 or -1) to the value row and the current row.
  auto add_terms = [&](int k, double rho, double sign, int row_u, int row_j) {
    const double nu = s.nu[k];
    const double pa = std::pow(rho, nu), pb = std::pow(rho, -(nu + 1));
    const double da = sr[k] * nu * pa / rho, db = -sr[k] * (nu + 1) * pb / rho;
    if (k < regions - 1 || !embedded) {
      m(row_u, col_a(k)) += sign * pa;
      if (row_j >= 0) m(row_j, col_a(k)) += sign * da;
    } else {  // exterior: a_N known, moves to the right-hand side
      rhs(row_u) -= sign * pa * a_exterior;
      if (row_j >= 0) rhs(row_j) -= sign * da * a_exterior;
    }
    if (k > 0) {
      m(row_u, col_b(k)) += sign * pb;
      if (row_j >= 0) m(row_j, col_b(k)) += sign * db;
    }
  };
  int row = 0;
  for (int k = 0; k + 1 < regions; ++k) {  // interface between region k and k + 1
    const double rho = model.radii_mm[k] / model.radii_mm.back();
    add_terms(k, rho, 1.0, row, row + 1);
    add_terms(k + 1, rho, -1.0, row, row + 1);
    row += 2;
  }
  if (!embedded) {  // u = U0 cos t on rho = 1
    add_terms(n - 1, 1.0, 1.0, row, -1);
    rhs(row) = amplitude;
    ++row;
  }
  // Partial pivoting: FullPivLU::solve zeroes components of pivots under its rank
  // threshold, which strong anisotropy could trigger; the residual check below stays.
  const Eigen::VectorXd x = m.partialPivLu().solve(rhs);
  if (!x.allFinite() || !(m * x).isApprox(rhs, 1e-9)) {
    return Status::error(ErrorCode::kInternal, "uniform field: singular interface system");
  }
  // Back to r in metres: A = a / R_N^nu, B = b R_N^(nu+1).
  s.a.assign(regions, 0.0);
  s.b.assign(regions, 0.0);
  for (int k = 0; k < regions; ++k) {
    const double a = (embedded && k == n) ? a_exterior : x(col_a(k));
    const double b = k == 0 ? 0.0 : x(col_b(k));
    s.a[k] = a / std::pow(r_outer, s.nu[k]);
    s.b[k] = b * std::pow(r_outer, s.nu[k] + 1);
  }
  return s;
}

namespace {
// Radial factors of region k at r (m): u = g(r) z, g = A r^(nu-1) + B r^-(nu+2), and
// g'(r) / r. Isotropic regions (nu = 1, the common case, called per quadrature point by
// the error norms) avoid pow: g = A + B / r^3, g' / r = -3 B / r^5.
struct UniformRadial {
  double g, gp_over_r;
};
UniformRadial uniform_radial(const UniformFieldSolution& s, int k, double r) {
  const double a = s.a[k], b = s.b[k], nu = s.nu[k];
  if (nu == 1.0) {
    const double r3 = r * r * r;
    return {a + b / r3, -3.0 * b / (r3 * r * r)};
  }
  return {a * std::pow(r, nu - 1) + b * std::pow(r, -(nu + 2)),
          (nu - 1) * a * std::pow(r, nu - 3) - (nu + 2) * b * std::pow(r, -(nu + 4))};
}

// The offset from the centre in metres and the region (shell, or the exterior; beyond
// R_N the outer shell in the Dirichlet variant) holding it; -1 at the exact centre.
int uniform_locate(const UniformFieldSolution& s, const Vec3& x_mm, Vec3& d_m, double& r_m) {
  const Vec3 d_mm{x_mm[0] - s.model.centre_mm[0], x_mm[1] - s.model.centre_mm[1],
                  x_mm[2] - s.model.centre_mm[2]};
  const double r_mm = norm3(d_mm);
  d_m = {d_mm[0] * 1e-3, d_mm[1] * 1e-3, d_mm[2] * 1e-3};
  r_m = r_mm * 1e-3;
  if (r_mm == 0) return -1;
  return std::min(s.model.shell_of(r_mm), static_cast<int>(s.a.size()) - 1);
}
}  // namespace

double UniformFieldSolution::potential(const Vec3& x_mm) const {
  if (a.empty()) return 0;
  Vec3 d;
  double r;
  const int k = uniform_locate(*this, x_mm, d, r);
  if (k < 0) return 0;  // nu > 0 and B_0 = 0: f(0) = 0
  return uniform_radial(*this, k, r).g * d[2];
}

// grad(g(r) z) = g e_z + g'(r) z x / r. At the exact centre (shell 0, B = 0): A e_z when
// nu = 1 (isotropic), the limit 0 when nu > 1 (sigma_t > sigma_r) and 0 as well when
// nu < 1, where the field is singular.
Vec3 UniformFieldSolution::gradient(const Vec3& x_mm) const {
  if (a.empty()) return {0, 0, 0};
  Vec3 d;
  double r;
  const int k = uniform_locate(*this, x_mm, d, r);
  if (k < 0) return {0, 0, nu[0] == 1.0 ? a[0] : 0.0};
  const UniformRadial f = uniform_radial(*this, k, r);
  return {f.gp_over_r * d[2] * d[0], f.gp_over_r * d[2] * d[1], f.g + f.gp_over_r * d[2] * d[2]};
}

// ---------------------------------------------------------------------------------------
// Dipole series (doc section 2; de Munck & Peters 1993 for the anisotropic sweep).
//
// With radii normalised by R_N (rho = r / R_N), the order-n term of the outer-surface
// potential is (2n+1) / (4 pi sigma_r^N R_N^2 Y'(1)) [Y'(rho0) P_n(x) p_r +
// Y(rho0)/rho0 P_n'(x) (p.e - x p_r)] with Y(rho) = y(r); only the ratios
// q = Y(rho0)/Y'(1) matter, so the sweep runs with a running log scale and never
// overflows, even for large n and strong anisotropy.

Result<std::vector<double>> dipole_surface_potentials(const ShellModel& model, const Dipole& dipole,
                                                      const std::vector<Vec3>& directions,
                                                      const DipoleSeriesOptions& options,
                                                      DipoleSeriesReport* report) {
  VOXMESH_RETURN_IF_ERROR(model.validate());
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance)) {
    return invalid("dipole series: tolerance must be finite and > 0");
  }
  if (options.max_terms < 1) return invalid("dipole series: max_terms must be >= 1");
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(dipole.position_mm[i]) || !std::isfinite(dipole.moment_am[i])) {
      return invalid("dipole series: dipole position and moment must be finite");
    }
  }
  const int shells = model.num_shells();
  const double r_outer_mm = model.radii_mm.back();
  const Vec3 d{dipole.position_mm[0] - model.centre_mm[0],
               dipole.position_mm[1] - model.centre_mm[1],
               dipole.position_mm[2] - model.centre_mm[2]};
  const double r0_mm = norm3(d);
  if (!(r0_mm < model.radii_mm[0])) {
    return invalid("dipole series: the dipole (" + std::to_string(r0_mm) +
                   " mm from the centre) must lie strictly inside the innermost shell (r < " +
                   std::to_string(model.radii_mm[0]) + " mm)");
  }
  std::vector<Vec3> unit(directions.size());
  for (std::size_t i = 0; i < directions.size(); ++i) {
    const double len = norm3(directions[i]);
    if (!(len > 0) || !std::isfinite(len)) {
      return invalid("dipole series: direction " + std::to_string(i) + " is zero or not finite");
    }
    unit[i] = {directions[i][0] / len, directions[i][1] / len, directions[i][2] / len};
  }
  // Radial unit vector of the dipole; at the exact centre any axis will do (only n = 1
  // contributes there and its term p . e does not depend on it).
  const Vec3 r0_hat = r0_mm > 0 ? Vec3{d[0] / r0_mm, d[1] / r0_mm, d[2] / r0_mm} : Vec3{0, 0, 1};
  const Vec3& p = dipole.moment_am;
  const double p_r = dot3(p, r0_hat);
  const double p_t = std::sqrt(std::max(0.0, dot3(p, p) - p_r * p_r));
  const double rho0 = r0_mm / r_outer_mm;
  const double rho1 = model.radii_mm[0] / r_outer_mm;
  const double r_outer = r_outer_mm * 1e-3;
  const double scale = 1.0 / (4.0 * kPi * model.sigma_radial[shells - 1] * r_outer * r_outer);

  // Pass 1: per order n, the coefficients of P_n p_r (radial_c) and of P_n' (p.e - x p_r)
  // (tangential_c), until the estimated tail of the term bound
  // |radial_c p_r| + |tangential_c| n |p_t| stays below tolerance x (sum of the bounds)
  // for kQuiet consecutive orders.
  constexpr int kQuiet = 3;
  std::vector<double> radial_c, tangential_c;
  double bound_sum = 0, prev_bound = 0;
  int quiet = 0;
  bool converged = false;
  for (int n = 1; n <= options.max_terms; ++n) {
    // Shell 0: Y = (rho / rho1)^nu (regular at 0), at rho1: Y = 1, Y' = nu / rho1.
    double nu = radial_exponent(n, model.sigma_radial[0], model.sigma_tangential[0]);
    const double nu0 = nu;
    double y = 1.0, yp = nu / rho1, log_scale = 0;  // true Y = exp(log_scale) y
    for (int k = 1; k < shells; ++k) {
      yp *= model.sigma_radial[k - 1] / model.sigma_radial[k];  // sigma_r Y' continuous
      nu = radial_exponent(n, model.sigma_radial[k], model.sigma_tangential[k]);
      const double a = model.radii_mm[k - 1] / r_outer_mm, b = model.radii_mm[k] / r_outer_mm;
      const double c1 = (a * yp + (nu + 1) * y) / (2 * nu + 1);
      const double c2 = (nu * y - a * yp) / (2 * nu + 1);
      // y(b) = (b/a)^nu [c1 + c2 (a/b)^(2nu+1)]: the growing factor goes into the scale.
      const double decay = std::pow(a / b, 2 * nu + 1);
      const double yb = c1 + c2 * decay;
      const double ypb = (nu * c1 - (nu + 1) * c2 * decay) / b;
      const double norm = std::max(std::abs(yb), std::abs(ypb));
      log_scale += nu * std::log(b / a) + std::log(norm);
      y = yb / norm;
      yp = ypb / norm;
    }
    // Now Y'(1) = exp(log_scale) yp; Y(rho0) = (rho0/rho1)^nu0, Y'(rho0) = nu0 Y / rho0.
    double y_over_rho0 = 0, yp_rho0 = 0;  // Y(rho0)/rho0 and Y'(rho0), both / Y'(1)
    if (rho0 > 0) {
      const double q = std::exp(nu0 * std::log(rho0 / rho1) - log_scale) / yp;
      y_over_rho0 = q / rho0;
      yp_rho0 = nu0 * q / rho0;
    } else if (nu0 == 1.0) {  // Y = rho / rho1: Y/rho = Y' = 1 / rho1 at the centre
      y_over_rho0 = yp_rho0 = std::exp(-log_scale) / (rho1 * yp);
    } else if (nu0 < 1.0) {
      return invalid(
          "dipole series: a dipole at the exact centre of an innermost shell with "
          "sigma_t < sigma_r has a singular field");
    }  // nu0 > 1 at the centre: Y ~ rho^nu0, both vanish
    const double factor = (2.0 * n + 1) * scale;
    const double rc = factor * yp_rho0, tc = factor * y_over_rho0;
    if (!std::isfinite(rc) || !std::isfinite(tc)) {
      return Status::error(ErrorCode::kInternal,
                           "dipole series: non-finite term at order " + std::to_string(n));
    }
    radial_c.push_back(rc);
    tangential_c.push_back(tc);
    const double bound = std::abs(rc * p_r) + std::abs(tc) * n * p_t;
    bound_sum += bound;
    // The bounds decay geometrically (ratio ~ rho0 / rho1 for large n), so the neglected
    // tail is ~ bound q / (1 - q): that, not the last term, must be below the tolerance
    // (it matters near the interface, e.g. q = 0.99 in a homogeneous sphere).
    const double q = prev_bound > 0 ? bound / prev_bound : 1.0;
    const double tail = q < 1 ? bound * std::max(1.0, q / (1 - q)) : bound;
    prev_bound = bound;
    quiet = (q < 1 || bound == 0) && tail <= options.tolerance * bound_sum ? quiet + 1 : 0;
    if (quiet >= kQuiet) {
      converged = true;
      break;
    }
  }
  if (!converged) {
    return invalid("dipole series: no convergence to " + std::to_string(options.tolerance) +
                   " within " + std::to_string(options.max_terms) +
                   " terms (dipole too close to the innermost interface?)");
  }

  // Pass 2: the Legendre sums per direction, P_n by Bonnet's recurrence and
  // P_n' = x P_{n-1}' + n P_{n-1} (exact at x = +-1, where P_n'(1) = n (n+1) / 2).
  const int terms = static_cast<int>(radial_c.size());
  if (report != nullptr) report->terms = terms;
  std::vector<double> out(unit.size(), 0.0);
  for (std::size_t i = 0; i < unit.size(); ++i) {
    const Vec3& e = unit[i];
    const double x = std::clamp(dot3(r0_hat, e), -1.0, 1.0);
    const double w = dot3(p, e) - x * p_r;  // p . e - x p_r = tangential p . e
    double p_prev = 1.0, p_cur = x;         // P_0, P_1
    double dp_cur = 1.0;                    // P_1'
    double sum = radial_c[0] * p_r * p_cur + tangential_c[0] * w * dp_cur;
    for (int n = 2; n <= terms; ++n) {
      const double p_next = ((2.0 * n - 1) * x * p_cur - (n - 1.0) * p_prev) / n;
      dp_cur = x * dp_cur + n * p_cur;
      p_prev = p_cur;
      p_cur = p_next;
      sum += radial_c[n - 1] * p_r * p_cur + tangential_c[n - 1] * w * dp_cur;
    }
    out[i] = sum;
  }
  return out;
}

// Fibonacci spiral: z at the centres of `count` equal-area bands, longitude advancing by
// the golden angle pi (3 - sqrt 5).
std::vector<Vec3> sphere_directions(int count) {
  std::vector<Vec3> dirs;
  if (count < 1) return dirs;
  dirs.reserve(count);
  const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / count;
    const double rxy = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    dirs.push_back({rxy * std::cos(phi), rxy * std::sin(phi), z});
  }
  return dirs;
}

}  // namespace voxmesh::fem
