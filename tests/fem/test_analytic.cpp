// Analytic sphere references against the doc's check values (shared/docs/validation.md),
// closed forms and independent re-derivations written here with other algorithms.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "voxmesh/fem/analytic.h"
#include "voxmesh/fem/sphere_model.h"

namespace voxmesh::fem {
namespace {

constexpr double kAnalyticPi = 3.14159265358979323846;
using AnalyticVariant = UniformFieldSolution::Variant;

// The doc prints 7 significant digits: half a unit in the last printed place (the check
// values cannot be met more tightly than they are printed; the independent computations
// below check 1e-10 and better).
double analytic_printed_tol(double printed) {
  if (printed == 0) return 1e-9;
  return 0.5 * std::pow(10.0, std::floor(std::log10(std::abs(printed))) - 6) * (1 + 1e-9);
}

Vec3 analytic_point(double r_mm, double theta, double phi) {
  return {r_mm * std::sin(theta) * std::cos(phi), r_mm * std::sin(theta) * std::sin(phi),
          r_mm * std::cos(theta)};
}

// Independent l = 1 solution by an outward sweep (no global system): start with
// (A, B) = (1, 0) in shell 0, carry u and sigma_r du/dr across each interface by a 2x2
// solve, then scale by the outer condition. Isotropic shells only (nu = 1), r in metres.
void analytic_sweep_l1(const ShellModel& m, AnalyticVariant variant, double sigma_ext,
                       std::vector<double>& a, std::vector<double>& b) {
  const int n = m.num_shells();
  const bool embedded = variant == AnalyticVariant::kEmbedded;
  const int regions = embedded ? n + 1 : n;
  auto sigma = [&](int k) { return k < n ? m.sigma_radial[k] : sigma_ext; };
  a.assign(regions, 0);
  b.assign(regions, 0);
  a[0] = 1;
  for (int k = 0; k + 1 < regions; ++k) {
    const double r = m.radii_mm[k] * 1e-3;
    const double u = a[k] * r + b[k] / (r * r);
    const double j = sigma(k) * (a[k] - 2 * b[k] / (r * r * r)) / sigma(k + 1);
    // a r + b / r^2 = u, a - 2 b / r^3 = j
    b[k + 1] = (u - j * r) * r * r / 3;
    a[k + 1] = j + 2 * b[k + 1] / (r * r * r);
  }
  double scale;
  if (embedded) {
    scale = -1.0 / a[n];
  } else {
    const double r = m.radii_mm.back() * 1e-3;
    scale = 1.0 / (a[n - 1] * r + b[n - 1] / (r * r));
  }
  for (int k = 0; k < regions; ++k) {
    a[k] *= scale;
    b[k] *= scale;
  }
}

TEST(UniformField, EmbeddedCheckValues) {
  auto s = solve_uniform_field(standard_four_shell(), AnalyticVariant::kEmbedded, 0.33, 1.0);
  ASSERT_TRUE(s) << s.status().message();
  const std::vector<double> a_doc{-0.3653587, -0.2660246, -5.124673, -0.9577226, -1};
  const std::vector<double> b_doc{0, -4.713915e-5, 2.440489e-3, -2.099250e-4, -1.770040e-4};
  ASSERT_EQ(s->a.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(s->a[k], a_doc[k], analytic_printed_tol(a_doc[k])) << "A_" << k;
    EXPECT_NEAR(s->b[k], b_doc[k], analytic_printed_tol(b_doc[k])) << "B_" << k;
    EXPECT_EQ(s->nu[k], 1.0);
  }
  // Potentials: from the printed coefficients (to their precision) and from the sweep.
  std::vector<double> a_ref, b_ref;
  analytic_sweep_l1(standard_four_shell(), AnalyticVariant::kEmbedded, 0.33, a_ref, b_ref);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(s->a[k], a_ref[k], 1e-12 * std::abs(a_ref[k])) << "A_" << k;
    EXPECT_NEAR(s->b[k], b_ref[k], 1e-12 * std::abs(b_ref[k])) << "B_" << k;
  }
  const std::vector<double> radii{40, 79, 83, 90, 120};  // one per region, mm
  for (int k = 0; k < 5; ++k) {
    for (double theta : {0.0, 0.4, 1.3, 2.5}) {
      const double r = radii[k] * 1e-3;
      const double exact = (a_ref[k] * r + b_ref[k] / (r * r)) * std::cos(theta);
      const double printed = (a_doc[k] * r + b_doc[k] / (r * r)) * std::cos(theta);
      const double u = s->potential(analytic_point(radii[k], theta, 0.7));
      EXPECT_NEAR(u, exact, 1e-12 * std::abs(a_ref[k] * r) + 1e-15);
      EXPECT_NEAR(u, printed, 1e-6 * std::abs(printed) + 1e-12);
    }
  }
  // Far away: u -> -E0 z.
  EXPECT_NEAR(s->potential({0, 0, 1e5}), -100.0, 1e-6);
}

TEST(UniformField, DirichletCheckValues) {
  auto s =
      solve_uniform_field(standard_four_shell(), AnalyticVariant::kDirichletOuterSphere, 0.33, 1.0);
  ASSERT_TRUE(s) << s.status().message();
  const std::vector<double> a_doc{3.235766, 2.356023, 45.38620, 8.481983};
  const std::vector<double> b_doc{0, 4.174836e-4, -2.161397e-2, 1.859181e-3};
  ASSERT_EQ(s->a.size(), 4u);
  std::vector<double> a_ref, b_ref;
  analytic_sweep_l1(standard_four_shell(), AnalyticVariant::kDirichletOuterSphere, 0, a_ref, b_ref);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(s->a[k], a_doc[k], analytic_printed_tol(a_doc[k])) << "A_" << k;
    EXPECT_NEAR(s->b[k], b_doc[k], analytic_printed_tol(b_doc[k])) << "B_" << k;
    EXPECT_NEAR(s->a[k], a_ref[k], 1e-12 * std::abs(a_ref[k])) << "A_" << k;
    EXPECT_NEAR(s->b[k], b_ref[k], 1e-12 * std::abs(b_ref[k])) << "B_" << k;
  }
  for (double theta : {0.0, 0.3, 1.0, kAnalyticPi / 2, 2.0, kAnalyticPi}) {
    EXPECT_NEAR(s->potential(analytic_point(92, theta, 1.1)), std::cos(theta), 1e-13);
  }
  // Amplitude and centre: u = U0 cos t around the centre.
  ShellModel shifted = standard_four_shell();
  shifted.centre_mm = {10, -5, 3};
  auto s2 = solve_uniform_field(shifted, AnalyticVariant::kDirichletOuterSphere, 0.33, 2.5);
  ASSERT_TRUE(s2);
  const Vec3 p = analytic_point(92, 0.6, 0.2);
  EXPECT_NEAR(s2->potential({p[0] + 10, p[1] - 5, p[2] + 3}), 2.5 * std::cos(0.6), 1e-12);
}

// u and sigma_r du/dr continuous across every interface, from potential()/gradient().
void analytic_expect_interface_conditions(const UniformFieldSolution& s) {
  const ShellModel& m = s.model;
  const int interfaces =
      s.variant == AnalyticVariant::kEmbedded ? m.num_shells() : m.num_shells() - 1;
  auto sigma_r = [&](int k) { return k < m.num_shells() ? m.sigma_radial[k] : s.sigma_exterior; };
  for (int k = 0; k < interfaces; ++k) {
    // Exactly, from the coefficients: f = A r^nu + B r^-(nu+1) and sigma_r f' agree.
    const double rm = m.radii_mm[k] * 1e-3;
    auto f = [&](int j) {
      return s.a[j] * std::pow(rm, s.nu[j]) + s.b[j] * std::pow(rm, -s.nu[j] - 1);
    };
    auto df = [&](int j) {
      return sigma_r(j) * (s.nu[j] * s.a[j] * std::pow(rm, s.nu[j] - 1) -
                           (s.nu[j] + 1) * s.b[j] * std::pow(rm, -s.nu[j] - 2));
    };
    EXPECT_NEAR(f(k), f(k + 1), 1e-12 * std::abs(f(k))) << "interface " << k;
    EXPECT_NEAR(df(k), df(k + 1), 1e-12 * std::abs(df(k))) << "interface " << k;
    const double r = m.radii_mm[k], delta = 1e-10 * r;
    for (double theta : {0.1, 0.8, 1.9, 3.0}) {
      const double phi = 0.3 + theta;
      const Vec3 in = analytic_point(r - delta, theta, phi),
                 out = analytic_point(r + delta, theta, phi);
      const Vec3 n = analytic_point(1, theta, phi);
      const double u_in = s.potential(in), u_out = s.potential(out);
      const Vec3 g_in = s.gradient(in), g_out = s.gradient(out);
      const double j_in = sigma_r(k) * (g_in[0] * n[0] + g_in[1] * n[1] + g_in[2] * n[2]);
      const double j_out = sigma_r(k + 1) * (g_out[0] * n[0] + g_out[1] * n[1] + g_out[2] * n[2]);
      // Numerically: the jump over 2 delta is at most 2 delta |grad u| (delta in metres).
      const double gmax =
          std::max(std::sqrt(g_in[0] * g_in[0] + g_in[1] * g_in[1] + g_in[2] * g_in[2]),
                   std::sqrt(g_out[0] * g_out[0] + g_out[1] * g_out[1] + g_out[2] * g_out[2]));
      EXPECT_NEAR(u_in, u_out, 1e-12 + 2.5 * delta * 1e-3 * gmax)
          << "interface " << k << " theta " << theta;
      const double scale_j = sigma_r(k) * std::abs(s.gradient(analytic_point(r - delta, 0, 0))[2]);
      EXPECT_NEAR(j_in, j_out, 1e-8 * scale_j) << "interface " << k << " theta " << theta;
    }
  }
}

// gradient() against central differences of potential() at points in every region.
void analytic_expect_gradient_matches(const UniformFieldSolution& s) {
  const double h = 1e-4;  // mm
  for (double r_mm : {5.0, 40.0, 77.0, 79.0, 83.0, 85.0, 90.0, 100.0}) {
    if (s.variant == AnalyticVariant::kDirichletOuterSphere && r_mm > 92) continue;
    for (double theta : {0.2, 1.2, 2.7}) {
      const Vec3 x = analytic_point(r_mm, theta, 0.9);
      const Vec3 g = s.gradient(x);
      double gmax = 0;
      for (double v : g) gmax = std::max(gmax, std::abs(v));
      for (int i = 0; i < 3; ++i) {
        Vec3 xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const double fd = (s.potential(xp) - s.potential(xm)) / (2 * h * 1e-3);  // V/m
        EXPECT_NEAR(g[i], fd, 1e-6 * gmax + 1e-12) << "r " << r_mm << " axis " << i;
      }
    }
  }
}

TEST(UniformField, InterfaceConditionsAndGradient) {
  for (AnalyticVariant v : {AnalyticVariant::kEmbedded, AnalyticVariant::kDirichletOuterSphere}) {
    for (const ShellModel& m : {standard_four_shell(), standard_three_shell(),
                                with_anisotropic_shell(standard_four_shell(), 2, 10),
                                with_anisotropic_shell(standard_four_shell(), 0, 3)}) {
      auto s = solve_uniform_field(m, v, 0.33, 1.0);
      ASSERT_TRUE(s) << s.status().message();
      analytic_expect_interface_conditions(*s);
      analytic_expect_gradient_matches(*s);
    }
  }
}

TEST(UniformField, AnisotropicReducesToIsotropicAndSolvesThePde) {
  const ShellModel iso = standard_four_shell();
  for (AnalyticVariant v : {AnalyticVariant::kEmbedded, AnalyticVariant::kDirichletOuterSphere}) {
    auto s_iso = solve_uniform_field(iso, v);
    auto s_one = solve_uniform_field(with_anisotropic_shell(iso, 2, 1.0), v);
    ShellModel near = iso;  // tangential 1 + 1e-9 x radial: the anisotropic code path
    near.sigma_tangential[2] *= 1 + 1e-9;
    auto s_near = solve_uniform_field(near, v);
    ASSERT_TRUE(s_iso && s_one && s_near);
    for (std::size_t k = 0; k < s_iso->a.size(); ++k) {
      EXPECT_NEAR(s_one->a[k], s_iso->a[k], 1e-12 * std::abs(s_iso->a[k]));
      EXPECT_NEAR(s_one->b[k], s_iso->b[k], 1e-12 * std::abs(s_iso->b[k]));
      EXPECT_NEAR(s_near->a[k], s_iso->a[k], 1e-7 * std::abs(s_iso->a[k]));
      EXPECT_NEAR(s_near->b[k], s_iso->b[k], 1e-7 * std::abs(s_iso->b[k]));
    }
  }
  // Ratio 10 in the skull: nu = (-1 + sqrt(1 + 80)) / 2 = 4 there, and
  // div(sigma grad u) = 0 inside the anisotropic shell (central differences of the flux).
  const ShellModel aniso = with_anisotropic_shell(iso, 2, 10);
  auto s = solve_uniform_field(aniso, AnalyticVariant::kEmbedded);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->nu[2], 4.0, 1e-14);
  EXPECT_EQ(s->nu[1], 1.0);
  auto flux = [&](const Vec3& x) {
    const Vec3 g = s->gradient(x);
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const Vec3 n{x[0] / r, x[1] / r, x[2] / r};
    const double gr = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
    const double sr = aniso.sigma_radial[2], st = aniso.sigma_tangential[2];
    return Vec3{st * g[0] + (sr - st) * gr * n[0], st * g[1] + (sr - st) * gr * n[1],
                st * g[2] + (sr - st) * gr * n[2]};
  };
  const double h = 1e-3;  // mm
  for (double theta : {0.3, 1.4, 2.6}) {
    const Vec3 x = analytic_point(84, theta, 0.5);
    double div = 0, scale = 0;
    for (int i = 0; i < 3; ++i) {
      Vec3 xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const double d = (flux(xp)[i] - flux(xm)[i]) / (2 * h * 1e-3);
      div += d;
      scale = std::max(scale, std::abs(d));
    }
    EXPECT_LT(std::abs(div), 1e-6 * scale) << "theta " << theta;
  }
}

TEST(UniformField, CentreAndInvalidInput) {
  auto s = solve_uniform_field(standard_four_shell(), AnalyticVariant::kEmbedded);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->potential({0, 0, 0}), 0.0);
  EXPECT_EQ(s->gradient({0, 0, 0})[2], s->a[0]);  // u = A_0 z in an isotropic shell 0
  ShellModel bad = standard_four_shell();
  bad.radii_mm[1] = 70;
  EXPECT_EQ(solve_uniform_field(bad, AnalyticVariant::kEmbedded).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(
      solve_uniform_field(standard_four_shell(), AnalyticVariant::kEmbedded, 0.0).status().code(),
      ErrorCode::kInvalidArgument);
  EXPECT_EQ(
      solve_uniform_field(standard_four_shell(), AnalyticVariant::kEmbedded, -1).status().code(),
      ErrorCode::kInvalidArgument);
  // The Dirichlet variant does not use sigma_exterior.
  EXPECT_TRUE(
      solve_uniform_field(standard_four_shell(), AnalyticVariant::kDirichletOuterSphere, 0.0));
}

// ---------------------------------------------------------------------------------------
// Dipole series

std::vector<Vec3> analytic_theta_directions() {
  std::vector<Vec3> dirs;
  for (double deg : {0.0, 30.0, 60.0, 90.0, 120.0, 180.0}) {
    dirs.push_back(analytic_point(1, deg * kAnalyticPi / 180, 0));
  }
  return dirs;
}

TEST(DipoleSeries, CheckValuesAtEccentricity099OfTheInnermostRadius) {
  // The doc's eccentricity is relative to R_1 (78 mm): r0 = 77.22 mm on +z.
  const ShellModel m = standard_four_shell();
  const std::vector<double> radial_doc{334.3302,  74.73163,  2.760730,
                                       -18.07338, -25.11936, -28.28092};
  const std::vector<double> tangential_doc{0, 116.6537, 71.51528, 42.48859, 24.14823, 0};
  Dipole radial{{0, 0, 0.99 * 78}, {0, 0, 1}};
  Dipole tangential{{0, 0, 0.99 * 78}, {1, 0, 0}};
  DipoleSeriesReport report;
  auto vr = dipole_surface_potentials(m, radial, analytic_theta_directions(), {}, &report);
  auto vt = dipole_surface_potentials(m, tangential, analytic_theta_directions());
  ASSERT_TRUE(vr) << vr.status().message();
  ASSERT_TRUE(vt) << vt.status().message();
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR((*vr)[i], radial_doc[i], analytic_printed_tol(radial_doc[i])) << i;
    EXPECT_NEAR((*vt)[i], tangential_doc[i], analytic_printed_tol(tangential_doc[i])) << i;
  }
  EXPECT_GT(report.terms, 140);
  EXPECT_LT(report.terms, 220);
  // 0.99 R_N = 91.08 mm lies in the scalp: refused.
  Dipole outer{{0, 0, 0.99 * 92}, {0, 0, 1}};
  EXPECT_EQ(dipole_surface_potentials(m, outer, analytic_theta_directions()).status().code(),
            ErrorCode::kInvalidArgument);
}

// Closed form on the surface of a homogeneous sphere (radius R, conductivity s), summed
// from the series with the generating function of P_n: t = r0 / R, x = cos(angle),
// D = sqrt(1 - 2 t x + t^2):
//   V = [p_r ((1 - t^2) / D^3 - 1) / t + (p.e - x p_r) (2 / D^3 + (1 + D) / (D (1 - t x + D)))]
//       / (4 pi s R^2)
double analytic_homogeneous_closed_form(double radius_m, double sigma, const Vec3& r0_m,
                                        const Vec3& p, const Vec3& e) {
  const double r0 = std::sqrt(r0_m[0] * r0_m[0] + r0_m[1] * r0_m[1] + r0_m[2] * r0_m[2]);
  const Vec3 rh{r0_m[0] / r0, r0_m[1] / r0, r0_m[2] / r0};
  const double t = r0 / radius_m;
  const double x = rh[0] * e[0] + rh[1] * e[1] + rh[2] * e[2];
  const double pr = p[0] * rh[0] + p[1] * rh[1] + p[2] * rh[2];
  const double pe = p[0] * e[0] + p[1] * e[1] + p[2] * e[2];
  const double d = std::sqrt(1 - 2 * t * x + t * t);
  const double radial = pr * ((1 - t * t) / (d * d * d) - 1) / t;
  const double tangential = (pe - x * pr) * (2 / (d * d * d) + (1 + d) / (d * (1 - t * x + d)));
  return (radial + tangential) / (4 * kAnalyticPi * sigma * radius_m * radius_m);
}

TEST(DipoleSeries, HomogeneousSphereClosedForm) {
  ShellModel m;
  m.radii_mm = {92};
  m.sigma_radial = m.sigma_tangential = {0.33};
  m.centre_mm = {1, 2, 3};
  std::vector<Vec3> dirs = sphere_directions(200);
  dirs.push_back({0.3, -0.2, 0.9});
  for (double ecc : {0.1, 0.5, 0.9, 0.99}) {
    const Vec3 dir{0.48, -0.6, 0.64};  // unit
    const Vec3 r0{ecc * 92 * dir[0], ecc * 92 * dir[1], ecc * 92 * dir[2]};
    for (const Vec3& p : {dir, Vec3{0.8, 0.6, 0}, Vec3{0.3, -1.2, 2.0}}) {
      Dipole dip{{r0[0] + 1, r0[1] + 2, r0[2] + 3}, p};
      auto v = dipole_surface_potentials(m, dip, dirs);
      ASSERT_TRUE(v) << v.status().message();
      std::vector<double> ref(dirs.size());
      double vmax = 0;
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        const double len =
            std::sqrt(dirs[i][0] * dirs[i][0] + dirs[i][1] * dirs[i][1] + dirs[i][2] * dirs[i][2]);
        const Vec3 e{dirs[i][0] / len, dirs[i][1] / len, dirs[i][2] / len};
        ref[i] = analytic_homogeneous_closed_form(0.092, 0.33,
                                                  {r0[0] * 1e-3, r0[1] * 1e-3, r0[2] * 1e-3}, p, e);
        vmax = std::max(vmax, std::abs(ref[i]));
      }
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        EXPECT_NEAR((*v)[i], ref[i], 1e-10 * vmax) << "ecc " << ecc << " direction " << i;
      }
    }
  }
  // At the centre only n = 1 remains: V = 3 p.e / (4 pi s R^2).
  Dipole centre{{1, 2, 3}, {0.2, -0.4, 1.0}};
  auto v = dipole_surface_potentials(m, centre, dirs);
  ASSERT_TRUE(v);
  for (std::size_t i = 0; i < 10; ++i) {
    const Vec3& e = dirs[i];
    const double pe = 0.2 * e[0] - 0.4 * e[1] + 1.0 * e[2];
    EXPECT_NEAR((*v)[i], 3 * pe / (4 * kAnalyticPi * 0.33 * 0.092 * 0.092), 1e-12);
  }
}

// Independent multi-shell reference: per order n the regular solution, in shell s >= 1
// a_s (rho/q_s)^nu_s + b_s (q_s/rho)^(nu_s+1) with q_s the shell's inner radius (O(1)
// entries), in shell 0 (rho/q_1)^nu_0, from one dense solve of the interface conditions
// (no sweep); P_n from std::legendre and P_n' from the identity
// (x^2 - 1) P_n' = n (x P_n - P_{n-1}) (directions away from x = +-1 only).
std::vector<double> analytic_direct_series(const ShellModel& m, const Dipole& dip,
                                           const std::vector<Vec3>& dirs, int terms) {
  const int shells = m.num_shells();
  const double rn = m.radii_mm.back();
  const Vec3& q = dip.position_mm;
  const double r0 = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  const Vec3 rh{q[0] / r0, q[1] / r0, q[2] / r0};
  const double rho0 = r0 / rn;
  const Vec3& p = dip.moment_am;
  const double pr = p[0] * rh[0] + p[1] * rh[1] + p[2] * rh[2];
  std::vector<double> out(dirs.size(), 0.0);
  for (int n = 1; n <= terms; ++n) {
    std::vector<double> nu(shells), inner(shells);
    for (int k = 0; k < shells; ++k) {
      nu[k] =
          0.5 * (-1 + std::sqrt(1 + 4.0 * n * (n + 1) * m.sigma_tangential[k] / m.sigma_radial[k]));
      inner[k] = k == 0 ? m.radii_mm[0] / rn : m.radii_mm[k - 1] / rn;
    }
    // Unknowns a_1, b_1, ..., a_{N-1}, b_{N-1}; shell 0's known term on the right.
    const int unknowns = 2 * (shells - 1);
    std::vector<double> a(shells, 0), b(shells, 0);
    a[0] = 1;
    if (unknowns > 0) {
      Eigen::MatrixXd mat = Eigen::MatrixXd::Zero(unknowns, unknowns);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
      for (int k = 0; k + 1 < shells; ++k) {
        const double r = m.radii_mm[k] / rn;
        for (int side = 0; side < 2; ++side) {
          const int s = k + side;
          const double sign = side == 0 ? 1 : -1;
          const double pa = std::pow(r / inner[s], nu[s]);
          const double pb = std::pow(inner[s] / r, nu[s] + 1);
          const double ja = m.sigma_radial[s] * nu[s] * pa / r;
          const double jb = -m.sigma_radial[s] * (nu[s] + 1) * pb / r;
          if (s == 0) {
            rhs(2 * k) -= sign * pa;
            rhs(2 * k + 1) -= sign * ja;
          } else {
            mat(2 * k, 2 * (s - 1)) += sign * pa;
            mat(2 * k + 1, 2 * (s - 1)) += sign * ja;
            mat(2 * k, 2 * (s - 1) + 1) += sign * pb;
            mat(2 * k + 1, 2 * (s - 1) + 1) += sign * jb;
          }
        }
      }
      const Eigen::VectorXd x = mat.partialPivLu().solve(rhs);
      for (int s = 1; s < shells; ++s) {
        a[s] = x(2 * (s - 1));
        b[s] = x(2 * (s - 1) + 1);
      }
    }
    const int o = shells - 1;
    const double yp_outer = a[o] * nu[o] * std::pow(1 / inner[o], nu[o]) -
                            b[o] * (nu[o] + 1) * std::pow(inner[o], nu[o] + 1);  // Y'(1)
    const double y0 = std::pow(rho0 / inner[0], nu[0]), yp0 = nu[0] * y0 / rho0;
    const double f = (2.0 * n + 1) /
                     (4 * kAnalyticPi * m.sigma_radial[o] * (rn * 1e-3) * (rn * 1e-3) * yp_outer);
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const Vec3& e = dirs[i];
      const double x = rh[0] * e[0] + rh[1] * e[1] + rh[2] * e[2];
      const double pe = p[0] * e[0] + p[1] * e[1] + p[2] * e[2];
      const double pn = std::legendre(n, x), pn1 = std::legendre(n - 1, x);
      const double dpn = n * (x * pn - pn1) / (x * x - 1);
      out[i] += f * (yp0 * pn * pr + y0 / rho0 * dpn * (pe - x * pr));
    }
  }
  return out;
}

TEST(DipoleSeries, MultiShellAnisotropicAgainstDirectSolve) {
  std::vector<Vec3> dirs;
  for (const Vec3& e : sphere_directions(60)) {
    if (std::abs(e[2]) < 0.999) dirs.push_back(e);  // the identity for P_n' needs |x| < 1
  }
  for (const ShellModel& m :
       {standard_four_shell(), with_anisotropic_shell(standard_four_shell(), 2, 10),
        with_anisotropic_shell(standard_three_shell(), 0, 2)}) {
    for (double ecc : {0.5, 0.9}) {
      const double r0 = ecc * m.radii_mm[0];
      for (const Vec3& p : {Vec3{0, 0, 1}, Vec3{1, 0, 0}, Vec3{0.3, 0.5, -0.7}}) {
        Dipole dip{{0, 0, r0}, p};
        DipoleSeriesOptions opt;
        opt.tolerance = 1e-14;
        DipoleSeriesReport report;
        auto v = dipole_surface_potentials(m, dip, dirs, opt, &report);
        ASSERT_TRUE(v) << v.status().message();
        const std::vector<double> ref = analytic_direct_series(m, dip, dirs, report.terms + 20);
        double vmax = 0;
        for (double x : ref) vmax = std::max(vmax, std::abs(x));
        for (std::size_t i = 0; i < dirs.size(); ++i) {
          EXPECT_NEAR((*v)[i], ref[i], 1e-10 * vmax)
              << "ecc " << ecc << " direction " << i << " shells " << m.num_shells() << " terms "
              << report.terms;
        }
      }
    }
  }
}

TEST(DipoleSeries, ConvergenceControlAndTermCounts) {
  const ShellModel m = standard_four_shell();
  const std::vector<Vec3> dirs = sphere_directions(50);
  const std::vector<std::pair<double, std::pair<int, int>>> expected{
      {0.5, {30, 45}}, {0.9, {90, 130}}, {0.99, {140, 220}}};  // doc: 35 / 110 / 170-190
  for (const auto& [ecc, range] : expected) {
    for (const Vec3& p : {Vec3{0, 0, 1}, Vec3{0, 1, 0}}) {
      Dipole dip{{0, 0, ecc * 78}, p};
      DipoleSeriesReport coarse, fine;
      auto v = dipole_surface_potentials(m, dip, dirs, {}, &coarse);
      DipoleSeriesOptions tight;
      tight.tolerance = 1e-15;
      auto w = dipole_surface_potentials(m, dip, dirs, tight, &fine);
      ASSERT_TRUE(v && w);
      EXPECT_GE(coarse.terms, range.first) << ecc;
      EXPECT_LE(coarse.terms, range.second) << ecc;
      EXPECT_GT(fine.terms, coarse.terms);
      double vmax = 0, diff = 0;
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        vmax = std::max(vmax, std::abs((*w)[i]));
        diff = std::max(diff, std::abs((*v)[i] - (*w)[i]));
      }
      EXPECT_LT(diff, 1e-11 * vmax) << "ecc " << ecc;
    }
  }
  // Too few terms allowed: an error, not a silently truncated sum.
  DipoleSeriesOptions few;
  few.max_terms = 10;
  Dipole dip{{0, 0, 0.99 * 78}, {0, 0, 1}};
  EXPECT_EQ(dipole_surface_potentials(m, dip, dirs, few).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(DipoleSeries, LinearInTheMomentAndDirectionLengthFree) {
  const ShellModel m = with_anisotropic_shell(standard_four_shell(), 2, 10);
  std::vector<Vec3> dirs = sphere_directions(40);
  std::vector<Vec3> scaled = dirs;
  for (Vec3& e : scaled) e = {3 * e[0], 3 * e[1], 3 * e[2]};
  const Vec3 pos{10, -20, 30};
  auto v1 = dipole_surface_potentials(m, {pos, {1, 0, 0}}, dirs);
  auto v2 = dipole_surface_potentials(m, {pos, {0, 2, 0}}, dirs);
  auto v12 = dipole_surface_potentials(m, {pos, {1, 2, 0}}, scaled);
  ASSERT_TRUE(v1 && v2 && v12);
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    EXPECT_NEAR((*v12)[i], (*v1)[i] + (*v2)[i], 1e-10 * (std::abs((*v1)[i]) + std::abs((*v2)[i])));
  }
}

TEST(DipoleSeries, InvalidInput) {
  const ShellModel m = standard_four_shell();
  const std::vector<Vec3> dirs = sphere_directions(10);
  EXPECT_EQ(dipole_surface_potentials(m, {{0, 0, 78}, {0, 0, 1}}, dirs).status().code(),
            ErrorCode::kInvalidArgument);  // on the interface
  EXPECT_EQ(dipole_surface_potentials(m, {{50, 50, 50}, {0, 0, 1}}, dirs).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(dipole_surface_potentials(m, {{0, 0, 10}, {0, 0, 1}}, {{0, 0, 0}}).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(dipole_surface_potentials(m, {{0, 0, NAN}, {0, 0, 1}}, dirs).status().code(),
            ErrorCode::kInvalidArgument);
  ShellModel bad = m;
  bad.sigma_radial.pop_back();
  EXPECT_EQ(dipole_surface_potentials(bad, {{0, 0, 10}, {0, 0, 1}}, dirs).status().code(),
            ErrorCode::kInvalidArgument);
  DipoleSeriesOptions opt;
  opt.tolerance = 0;
  EXPECT_EQ(dipole_surface_potentials(m, {{0, 0, 10}, {0, 0, 1}}, dirs, opt).status().code(),
            ErrorCode::kInvalidArgument);
  // Centre of an innermost shell with sigma_t < sigma_r: singular, refused.
  const ShellModel weak_t = with_anisotropic_shell(m, 0, 0.5);
  EXPECT_EQ(dipole_surface_potentials(weak_t, {{0, 0, 0}, {0, 0, 1}}, dirs).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_TRUE(dipole_surface_potentials(weak_t, {{0, 0, 1}, {0, 0, 1}}, dirs));
  // No directions: an empty answer.
  auto none = dipole_surface_potentials(m, {{0, 0, 10}, {0, 0, 1}}, {});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
}

// ---------------------------------------------------------------------------------------
// Directions

TEST(SphereDirections, UnitDeterministicAndRoughlyUniform) {
  EXPECT_TRUE(sphere_directions(0).empty());
  EXPECT_TRUE(sphere_directions(-3).empty());
  ASSERT_EQ(sphere_directions(1).size(), 1u);
  for (int count : {2, 50, 200, 500}) {
    const std::vector<Vec3> d = sphere_directions(count);
    ASSERT_EQ(static_cast<int>(d.size()), count);
    EXPECT_EQ(d, sphere_directions(count));
    Vec3 mean{0, 0, 0};
    for (const Vec3& e : d) {
      EXPECT_NEAR(e[0] * e[0] + e[1] * e[1] + e[2] * e[2], 1.0, 1e-14);
      for (int i = 0; i < 3; ++i) mean[i] += e[i] / count;
    }
    if (count < 50) continue;
    // Expected spacing: the side of a square of area 4 pi / count.
    const double expected = std::sqrt(4 * kAnalyticPi / count);
    double min_dist = 1e9, max_nearest = 0;
    for (int i = 0; i < count; ++i) {
      double nearest = 1e9;
      for (int j = 0; j < count; ++j) {
        if (i == j) continue;
        const double dx = d[i][0] - d[j][0], dy = d[i][1] - d[j][1], dz = d[i][2] - d[j][2];
        nearest = std::min(nearest, std::sqrt(dx * dx + dy * dy + dz * dz));
      }
      min_dist = std::min(min_dist, nearest);
      max_nearest = std::max(max_nearest, nearest);
    }
    EXPECT_GT(min_dist, 0.6 * expected) << count;
    EXPECT_LT(max_nearest, 1.5 * expected) << count;
    for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(mean[i]), 0.05) << count;
  }
}

}  // namespace
}  // namespace voxmesh::fem
