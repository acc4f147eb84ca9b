// Point location and the partial-integration dipole source.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fem/solver_test_meshes.h"
#include "voxmesh/fem/element.h"
#include "voxmesh/fem/source.h"
#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::fem {
namespace {

// n^3 hexahedra of edge h from the origin (or their Kuhn tets), interior nodes moved by up
// to `jitter` h.
mesh::Mesh source_test_cube(int n, double h, double jitter, bool tets) {
  mesh::Mesh m = tets ? solver_test::tet_box(n, h) : solver_test::hex_box(n, h);
  if (jitter > 0) solver_test::distort_interior(m, h, jitter, 7);
  return m;
}

// The lowest cell whose inverse map contains x, by trying every cell.
std::int64_t source_test_brute_force(const mesh::Mesh& m, const double x[3]) {
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    double coords[kMaxCellNodes * 3];
    const Index* nodes = m.cell_nodes(c);
    for (int i = 0; i < m.cell_size(c); ++i)
      for (int a = 0; a < 3; ++a) coords[3 * i + a] = m.point(nodes[i])[a];
    double xi[3];
    if (inverse_map(m.cell_type(c), coords, x, xi)) return c;
  }
  return -1;
}

TEST(CellLocator, AgreesWithBruteForceOnDistortedHexesAndTets) {
  for (bool tets : {false, true}) {
    const mesh::Mesh m = source_test_cube(5, 2.0, 0.2, tets);
    auto locator = CellLocator::build(m);
    ASSERT_TRUE(locator);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.01, 9.99);
    for (int trial = 0; trial < 200; ++trial) {
      const double x[3] = {u(rng), u(rng), u(rng)};
      double xi[3];
      const std::int64_t c = locator->locate(x, xi);
      ASSERT_GE(c, 0) << "tets " << tets << " point " << x[0] << " " << x[1] << " " << x[2];
      EXPECT_EQ(c, source_test_brute_force(m, x));
      // xi maps back onto x.
      double n[kMaxCellNodes];
      double dn[kMaxCellNodes][3];
      shape_functions(m.cell_type(c), xi, n, dn);
      double y[3] = {0, 0, 0};
      const Index* nodes = m.cell_nodes(c);
      for (int i = 0; i < m.cell_size(c); ++i)
        for (int a = 0; a < 3; ++a) y[a] += n[i] * m.point(nodes[i])[a];
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(y[a], x[a], 1e-8);
    }
  }
}

TEST(CellLocator, PointsOutsideAreNotFound) {
  const mesh::Mesh m = source_test_cube(3, 1.0, 0.0, false);
  auto locator = CellLocator::build(m);
  ASSERT_TRUE(locator);
  double xi[3];
  const double outside[3] = {3.5, 1, 1}, below[3] = {1, -0.01, 1};
  EXPECT_EQ(locator->locate(outside, xi), -1);
  EXPECT_EQ(locator->locate(below, xi), -1);
  EXPECT_FALSE(CellLocator::build(mesh::Mesh{}));
}

// The partial-integration load is the dipole's moment applied to the basis: for a linear
// v = g . x, sum_i load_i v_i = p . g (SI), and the load sums to zero.
TEST(DipoleSource, PartialIntegrationReproducesTheMoment) {
  for (bool tets : {false, true}) {
    const mesh::Mesh m = source_test_cube(4, 2.5, 0.2, tets);
    auto locator = CellLocator::build(m);
    ASSERT_TRUE(locator);
    Dipole dipole;
    dipole.position_mm = {4.3, 5.1, 6.7};
    dipole.moment_am = {0.3, -1.2, 0.7};
    Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
    ASSERT_TRUE(add_dipole_partial_integration(m, *locator, dipole, {}, load));
    EXPECT_NEAR(load.sum(), 0, 1e-9 * load.cwiseAbs().sum());
    const double g[3] = {2.0, -0.5, 1.5};  // V/m; v in V at nodes in mm -> x in m
    double moment = 0;
    for (Index p = 0; p < m.num_points(); ++p) {
      const double* x = m.point(p);
      moment += load[p] * 1e-3 * (g[0] * x[0] + g[1] * x[1] + g[2] * x[2]);
    }
    const double expected = 0.3 * 2.0 + 1.2 * 0.5 + 0.7 * 1.5;
    EXPECT_NEAR(moment, expected, 1e-10 * std::abs(expected)) << "tets " << tets;
  }
}

TEST(DipoleSource, RefusesDipolesOutsideTheMeshAndWrongSizes) {
  const mesh::Mesh m = source_test_cube(2, 1.0, 0.0, false);
  auto locator = CellLocator::build(m);
  ASSERT_TRUE(locator);
  Dipole dipole;
  dipole.position_mm = {5, 5, 5};
  Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  EXPECT_EQ(add_dipole_partial_integration(m, *locator, dipole, {}, load).code(),
            ErrorCode::kInvalidArgument);
  dipole.position_mm = {1, 1, 1};
  Eigen::VectorXd wrong = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(add_dipole_partial_integration(m, *locator, dipole, {}, wrong).code(),
            ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::fem
