#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "fem/solver_test_meshes.h"
#include "voxmesh/fem/assembly.h"
#include "voxmesh/fem/error_norms.h"
#include "voxmesh/fem/solve.h"

namespace voxmesh::fem {
namespace {

ConductivityModel solve_iso(double s) {
  ConductivityModel m;
  m.by_label[1] = {s, s};
  return m;
}

// Reference: the reduced system by a direct LDLT.
Eigen::VectorXd solve_direct_reference(const SparseMatrix& k, const Eigen::VectorXd& load,
                                       const DirichletCondition& d) {
  Eigen::VectorXd all = Eigen::VectorXd::Zero(k.rows());
  for (std::size_t i = 0; i < d.nodes.size(); ++i) all[d.nodes[i]] = d.values[i];
  return solver_test::direct_reference_solve(k, load, d.nodes, all);
}

class SolvePreconditioners : public ::testing::TestWithParam<Preconditioner> {};

TEST_P(SolvePreconditioners, MatchesADirectSolve) {
  mesh::Mesh m = solver_test::tet_box(4, 1.0);
  solver_test::distort_interior(m, 1.0, 0.15, 3);
  auto k = assemble_stiffness(m, solve_iso(0.33));
  ASSERT_TRUE(k);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd load(m.num_points());
  for (Eigen::Index i = 0; i < load.size(); ++i) load[i] = 1e-6 * u(rng);
  DirichletCondition d;
  d.nodes = solver_test::boundary_nodes(m);
  for (std::size_t i = 0; i < d.nodes.size(); ++i) d.values.push_back(u(rng));
  SolveOptions opt;
  opt.preconditioner = GetParam();
  opt.relative_tolerance = 1e-12;
  SolveReport report;
  auto x = solve_linear_system(*k, load, d, opt, &report);
  ASSERT_TRUE(x) << x.status().message();
  const Eigen::VectorXd ref = solve_direct_reference(*k, load, d);
  EXPECT_LT((*x - ref).norm() / ref.norm(), 1e-9);
  EXPECT_TRUE(report.converged);
  EXPECT_GT(report.iterations, 0);
  EXPECT_EQ(report.unknowns, m.num_points() - static_cast<std::int64_t>(d.nodes.size()));
  EXPECT_GT(report.nonzeros, 0);
  EXPECT_LE(report.relative_residual, 1e-12);
  EXPECT_FALSE(report.brief().empty());
  for (std::size_t i = 0; i < d.nodes.size(); ++i) EXPECT_EQ((*x)[d.nodes[i]], d.values[i]);
}

INSTANTIATE_TEST_SUITE_P(Solve, SolvePreconditioners,
                         ::testing::Values(Preconditioner::kIncompleteCholesky,
                                           Preconditioner::kJacobi,
                                           Preconditioner::kAggregationAmg),
                         [](const auto& info) {
                           return info.param == Preconditioner::kJacobi ? "Jacobi"
                                  : info.param == Preconditioner::kAggregationAmg
                                      ? "AggregationAmg"
                                      : "IncompleteCholesky";
                         });

TEST(Solve, MultigridOnSeveralLevelsMatchesIncompleteCholesky) {
  // 21^3 nodes, two labels with a 100:1 contrast, distorted: a hierarchy of 2+ levels.
  mesh::Mesh m = solver_test::hex_box(20, 1.0);
  solver_test::distort_interior(m, 1.0, 0.2, 21);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) m.labels[c] = (c / 20) % 20 < 7 ? 1 : 2;
  ConductivityModel sigma;
  sigma.by_label[1] = {1.0, 1.0};
  sigma.by_label[2] = {0.01, 0.01};
  auto k = assemble_stiffness(m, sigma);
  ASSERT_TRUE(k);
  DirichletCondition d;
  d.nodes = solver_test::boundary_nodes(m);
  for (Index n : d.nodes) d.values.push_back(std::sin(0.3 * m.point(n)[0]) + m.point(n)[2]);
  const Eigen::VectorXd load = Eigen::VectorXd::Constant(m.num_points(), 1e-7);
  SolveOptions opt;
  opt.relative_tolerance = 1e-11;
  opt.preconditioner = Preconditioner::kIncompleteCholesky;
  SolveReport ic, amg;
  auto x_ic = solve_linear_system(*k, load, d, opt, &ic);
  opt.preconditioner = Preconditioner::kAggregationAmg;
  auto x_amg = solve_linear_system(*k, load, d, opt, &amg);
  ASSERT_TRUE(x_ic);
  ASSERT_TRUE(x_amg) << x_amg.status().message();
  EXPECT_LT((*x_amg - *x_ic).norm() / x_ic->norm(), 1e-9);
  std::printf("IC: %s\nAMG: %s\n", ic.brief().c_str(), amg.brief().c_str());
  EXPECT_LT(amg.iterations, 40);

  // Distorted tetrahedra (positive off-diagonal couplings occur): the same agreement.
  mesh::Mesh t = solver_test::tet_box(16, 1.0);
  solver_test::distort_interior(t, 1.0, 0.2, 22);
  auto kt = assemble_stiffness(t, sigma);
  ASSERT_TRUE(kt);
  DirichletCondition dt;
  dt.nodes = solver_test::boundary_nodes(t);
  for (Index n : dt.nodes) dt.values.push_back(t.point(n)[0] - 0.5 * t.point(n)[1]);
  const Eigen::VectorXd lt = Eigen::VectorXd::Constant(t.num_points(), 1e-7);
  opt.preconditioner = Preconditioner::kIncompleteCholesky;
  auto yt_ic = solve_linear_system(*kt, lt, dt, opt);
  opt.preconditioner = Preconditioner::kAggregationAmg;
  auto yt_amg = solve_linear_system(*kt, lt, dt, opt, &amg);
  ASSERT_TRUE(yt_ic);
  ASSERT_TRUE(yt_amg) << yt_amg.status().message();
  EXPECT_LT((*yt_amg - *yt_ic).norm() / yt_ic->norm(), 1e-9);
  EXPECT_LT(amg.iterations, 40);
}

TEST(Solve, PureNeumannLinearField) {
  // All-flux boundary data of u = g . x: solved up to a constant, returned with mean zero.
  mesh::Mesh m = solver_test::hex_box(4, 1.0);
  solver_test::distort_interior(m, 1.0, 0.2, 9);
  const double s = 0.4, g[3] = {0.2, -0.5, 0.9};  // V/mm
  auto k = assemble_stiffness(m, solve_iso(s));
  ASSERT_TRUE(k);
  Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  const auto b = solver_test::bounds(m);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const double plane = b[3 * side + axis];
      const auto faces = solver_test::boundary_faces(
          m, [&](const double* x) { return std::abs(x[axis] - plane) < 1e-12; });
      const double flux = (side ? 1 : -1) * s * g[axis] * 1e3;  // A/m^2, outward
      ASSERT_TRUE(add_face_flux(
          m, faces, [&](const double*) { return flux; }, {}, load));
    }
  auto x = solve_linear_system(*k, load, {});
  ASSERT_TRUE(x) << x.status().message();
  Eigen::VectorXd exact(m.num_points());
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const double* q = m.point(p);
    exact[p] = g[0] * q[0] + g[1] * q[1] + g[2] * q[2];
  }
  exact.array() -= exact.mean();
  EXPECT_LT((*x - exact).cwiseAbs().maxCoeff(), 1e-8 * exact.cwiseAbs().maxCoeff());
  EXPECT_NEAR(x->mean(), 0, 1e-14);

  // An incompatible load (net current) is refused.
  load[0] += 1e-3 * load.cwiseAbs().maxCoeff();
  const auto bad = solve_linear_system(*k, load, {});
  EXPECT_EQ(bad.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("Neumann"), std::string::npos);
}

TEST(Solve, NotConvergedIsAQualityFailure) {
  const mesh::Mesh m = solver_test::hex_box(6, 1.0);
  auto k = assemble_stiffness(m, solve_iso(1));
  ASSERT_TRUE(k);
  DirichletCondition d;
  d.nodes = solver_test::boundary_nodes(m);
  for (Index n : d.nodes) d.values.push_back(m.point(n)[0] * m.point(n)[1]);
  SolveOptions opt;
  opt.preconditioner = Preconditioner::kJacobi;
  opt.max_iterations = 2;
  SolveReport report;
  const auto x =
      solve_linear_system(*k, Eigen::VectorXd::Ones(m.num_points()) * 1e-3, d, opt, &report);
  EXPECT_EQ(x.status().code(), ErrorCode::kQualityFailure);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 2);
  EXPECT_NE(x.status().message().find("did not converge"), std::string::npos);
}

TEST(Solve, BadInputIsRefused) {
  const mesh::Mesh m = solver_test::hex_box(2, 1.0);
  auto k = assemble_stiffness(m, solve_iso(1));
  ASSERT_TRUE(k);
  const Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  EXPECT_EQ(solve_linear_system(*k, Eigen::VectorXd::Zero(3), {}).status().code(),
            ErrorCode::kInvalidArgument);
  DirichletCondition d;
  d.nodes = {0, 1};
  d.values = {1};
  EXPECT_EQ(solve_linear_system(*k, load, d).status().code(), ErrorCode::kInvalidArgument);
  d.nodes = {0, 0};
  d.values = {1, 1};
  EXPECT_EQ(solve_linear_system(*k, load, d).status().code(), ErrorCode::kInvalidArgument);
  d.nodes = {0, 1000};
  EXPECT_EQ(solve_linear_system(*k, load, d).status().code(), ErrorCode::kInvalidArgument);
  SolveOptions opt;
  opt.relative_tolerance = 0;
  EXPECT_FALSE(opt.validate());
  // Every node fixed: nothing to solve.
  d.nodes.clear();
  d.values.clear();
  for (Index i = 0; i < m.num_points(); ++i) {
    d.nodes.push_back(i);
    d.values.push_back(2.0);
  }
  auto x = solve_linear_system(*k, load, d);
  ASSERT_TRUE(x);
  EXPECT_EQ(x->minCoeff(), 2.0);
}

// Manufactured solution on the cube [0, 10 mm]^3: u = sin(a x + 0.3) cos(b y) exp(c z),
// -div(s grad u) = s (a^2 + b^2 - c^2) u (x in m), Dirichlet u on the boundary.
struct SolveManufactured {
  double s = 0.5;
  double a = 1.0 * M_PI / 0.01, b = 0.5 * M_PI / 0.01, c = 100.0;
  double u(const double* x_mm) const {
    const double x = x_mm[0] * 1e-3, y = x_mm[1] * 1e-3, z = x_mm[2] * 1e-3;
    return std::sin(a * x + 0.3) * std::cos(b * y) * std::exp(c * z);
  }
  Vec3 grad(const Vec3& x_mm) const {
    const double x = x_mm[0] * 1e-3, y = x_mm[1] * 1e-3, z = x_mm[2] * 1e-3;
    const double e = std::exp(c * z);
    return {a * std::cos(a * x + 0.3) * std::cos(b * y) * e,
            -b * std::sin(a * x + 0.3) * std::sin(b * y) * e,
            c * std::sin(a * x + 0.3) * std::cos(b * y) * e};
  }
  double f(const double* x_mm) const { return s * (a * a + b * b - c * c) * u(x_mm); }
};

struct SolveErrors {
  double l2 = 0, energy = 0;
};

SolveErrors solve_manufactured(const mesh::Mesh& m, const AssemblyOptions& ao) {
  const SolveManufactured p;
  ConductivityModel sigma = solve_iso(p.s);
  auto k = assemble_stiffness(m, sigma);
  EXPECT_TRUE(k);
  Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  EXPECT_TRUE(add_volume_source(
      m, [&](const double* x) { return p.f(x); }, ao, load));
  DirichletCondition d;
  d.nodes = solver_test::boundary_nodes(m);
  for (Index n : d.nodes) d.values.push_back(p.u(m.point(n)));
  SolveOptions opt;
  opt.relative_tolerance = 1e-12;
  auto x = solve_linear_system(*k, load, d, opt);
  EXPECT_TRUE(x) << x.status().message();
  Eigen::VectorXd exact(m.num_points());
  for (std::int64_t i = 0; i < m.num_points(); ++i) exact[i] = p.u(m.point(i));
  SolveErrors e;
  e.l2 = (*x - exact).norm() / exact.norm();
  auto en = energy_norm_error(
      m, sigma, *x, [&](const Vec3& q) { return p.grad(q); }, {}, ao);
  EXPECT_TRUE(en) << en.status().message();
  e.energy = en->relative();
  return e;
}

TEST(Solve, ErrorsFallUnderRefinementAtTheExpectedRates) {
  // Sizes kept small for the sanitizer run: hexahedra 4, 8, 16 cells per edge; Kuhn tets
  // (pre-asymptotic at 4) 5, 10, 20 with degree 1 (loads by the 4-point rule, the energy
  // norm by a degree-3 rule).
  for (bool tets : {false, true}) {
    std::vector<SolveErrors> errors;
    const int n0 = tets ? 5 : 4;
    AssemblyOptions ao;
    ao.degree = tets ? 1 : 2;
    for (int n : {n0, 2 * n0, 4 * n0}) {
      const double h = 10.0 / n;
      mesh::Mesh m = tets ? solver_test::tet_box(n, h) : solver_test::hex_box(n, h);
      errors.push_back(solve_manufactured(m, ao));
    }
    for (std::size_t i = 1; i < errors.size(); ++i) {
      const double l2_rate = std::log2(errors[i - 1].l2 / errors[i].l2);
      const double energy_rate = std::log2(errors[i - 1].energy / errors[i].energy);
      std::printf("%s %d cells per edge: nodal L2 %.3e (rate %.2f), energy %.3e (rate %.2f)\n",
                  tets ? "tet" : "hex", (tets ? 5 : 4) << i, errors[i].l2, l2_rate,
                  errors[i].energy, energy_rate);
      EXPECT_GT(l2_rate, 1.6) << (tets ? "tet" : "hex");
      EXPECT_LT(l2_rate, 2.5) << (tets ? "tet" : "hex");
      EXPECT_GT(energy_rate, 0.85) << (tets ? "tet" : "hex");
      EXPECT_LT(energy_rate, 1.3) << (tets ? "tet" : "hex");
    }
    // Over both halvings: second order (measured 1.92 hex, 1.81 tet).
    const double overall = 0.5 * std::log2(errors[0].l2 / errors[2].l2);
    EXPECT_GT(overall, 1.75) << (tets ? "tet" : "hex");
    EXPECT_LT(overall, 2.3) << (tets ? "tet" : "hex");
  }
}

}  // namespace
}  // namespace voxmesh::fem
