#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fem/solver_test_meshes.h"
#include "voxmesh/fem/error_norms.h"

namespace voxmesh::fem {
namespace {

ConductivityModel norms_iso(double s) {
  ConductivityModel m;
  m.by_label[1] = {s, s};
  m.by_label[2] = {s, s};
  return m;
}

TEST(EnergyNorm, ZeroForAnExactLinearField) {
  for (bool tets : {false, true}) {
    mesh::Mesh m = tets ? solver_test::tet_box(3, 2.0) : solver_test::hex_box(3, 2.0);
    solver_test::distort_interior(m, 2.0, 0.2, 4);
    const double g[3] = {0.1, 0.2, -0.3};  // V/mm
    Eigen::VectorXd u(m.num_points());
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      u[p] = 1 + g[0] * m.point(p)[0] + g[1] * m.point(p)[1] + g[2] * m.point(p)[2];
    }
    ConductivityModel sigma;
    sigma.by_label[1] = {0.3, 1.2};
    sigma.centre_mm = {3, 3, 3};
    auto e = energy_norm_error(m, sigma, u,
                               [&](const Vec3&) {
                                 return Vec3{g[0] * 1e3, g[1] * 1e3, g[2] * 1e3};
                               },
                               {});
    ASSERT_TRUE(e) << e.status().message();
    EXPECT_LT(e->error, 1e-12 * e->reference);
    EXPECT_GT(e->reference, 0);
    EXPECT_LT(e->relative(), 1e-12);
  }
}

TEST(EnergyNorm, KnownValues) {
  // Box 6 mm, h = 2 mm, sigma 0.5: u_h = 0 against u = g . x gives |g| sqrt(s V).
  const mesh::Mesh m = solver_test::hex_box(3, 2.0);
  const double s = 0.5, vol = 216e-9;  // m^3
  const Vec3 g{30, -40, 0};            // V/m, |g| = 50
  auto e = energy_norm_error(m, norms_iso(s), Eigen::VectorXd::Zero(m.num_points()),
                             [&](const Vec3&) { return g; }, {});
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->error, 50 * std::sqrt(s * vol), 1e-12);
  EXPECT_NEAR(e->reference, e->error, 1e-15);
  EXPECT_NEAR(e->relative(), 1, 1e-14);

  // u = x^2 (x in m) interpolated at the nodes: per element of width h the gradient error
  // is 2 (x - x_mid), whose square integrates to h^3 / 3 per unit area: in total
  // s A L h^2 / 3 (A the cross-section, L the length).
  Eigen::VectorXd u(m.num_points());
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const double x = m.point(p)[0] * 1e-3;
    u[p] = x * x;
  }
  e = energy_norm_error(m, norms_iso(s), u,
                        [](const Vec3& x) {
                          return Vec3{2 * x[0] * 1e-3, 0, 0};
                        },
                        {});
  ASSERT_TRUE(e);
  const double h = 2e-3, len = 6e-3, area = 36e-6;
  EXPECT_NEAR(e->error, std::sqrt(s * area * len * h * h / 3), 1e-12 * e->error);

  // A mask: half of the cells (x < 2 mm: one layer of 9) gives a third of the squared error.
  std::vector<char> mask(m.num_cells(), 0);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) mask[c] = (c % 3) == 0;
  auto part = energy_norm_error(
      m, norms_iso(s), u,
      [](const Vec3& x) {
        return Vec3{2 * x[0] * 1e-3, 0, 0};
      },
      mask);
  ASSERT_TRUE(part);
  EXPECT_NEAR(part->error * part->error, e->error * e->error / 3, 1e-12 * e->error * e->error);
}

TEST(EnergyNorm, BadInputIsRefused) {
  const mesh::Mesh m = solver_test::hex_box(2, 1.0);
  auto grad = [](const Vec3&) { return Vec3{0, 0, 0}; };
  EXPECT_EQ(energy_norm_error(m, norms_iso(1), Eigen::VectorXd::Zero(2), grad, {}).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(energy_norm_error(m, norms_iso(1), Eigen::VectorXd::Zero(m.num_points()), grad,
                              std::vector<char>(3, 1))
                .status()
                .code(),
            ErrorCode::kInvalidArgument);
  ConductivityModel empty;
  EXPECT_EQ(
      energy_norm_error(m, empty, Eigen::VectorXd::Zero(m.num_points()), grad, {}).status().code(),
      ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::fem
