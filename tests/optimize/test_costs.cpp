// The optimiser's cost functions: derivatives against numeric differentiation
// (ceres::GradientChecker) at random configurations, the barrier, and the sample
// orientation against quality/metrics.h.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "../../lib/optimize/src/costs.h"
#include "../../lib/optimize/src/element_jacobians.h"
#include "voxmesh/optimize/surface_field.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::optimize {
namespace {

using mesh::CellType;

// Ideal-ish elements of edge about 1 in VTK order.
std::vector<std::array<double, 3>> reference_nodes(CellType t) {
  const double s3 = std::sqrt(3.0);
  switch (t) {
    case CellType::kTetrahedron:
      return {{0, 0, 0}, {1, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, std::sqrt(2.0 / 3.0)}};
    case CellType::kHexahedron:
      return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
              {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    case CellType::kWedge:  // (p1-p0) x (p2-p0) points away from the top triangle
      return {{0, 0, 0}, {0.5, s3 / 2, 0}, {1, 0, 0}, {0, 0, 1}, {0.5, s3 / 2, 1}, {1, 0, 1}};
    case CellType::kPyramid:
      return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1 / std::sqrt(2.0)}};
    default:
      return {};
  }
}

std::vector<std::array<double, 3>> perturbed(CellType t, std::mt19937& rng, double amount) {
  std::uniform_real_distribution<double> u(-amount, amount);
  auto x = reference_nodes(t);
  for (auto& p : x) {
    for (double& v : p) v += u(rng);
  }
  return x;
}

std::vector<const double*> pointers(const std::vector<std::array<double, 3>>& x) {
  std::vector<const double*> p;
  for (const auto& a : x) p.push_back(a.data());
  return p;
}

double min_sample_det(CellType t, const std::vector<std::array<double, 3>>& x) {
  const auto p = pointers(x);
  double m = 1e300;
  for (int i = 0; i < detail::num_corner_samples(t); ++i) {
    m = std::min(m, detail::det3(detail::corner_sample<double>(t, p.data(), i)));
  }
  for (int g = 0; g < detail::num_gauss_samples(t); ++g) {
    m = std::min(m, detail::det3(detail::hex_gauss_sample<double>(p.data(), g)));
  }
  return m;
}

// Ridders' differentiation starts with steps of 1 % of each parameter: small enough for
// the smooth costs; the hinge configurations keep a margin from their kinks.
// Every sample's det at least `margin` away from beta.
bool clear_of(CellType t, const std::vector<std::array<double, 3>>& x, double beta, double margin) {
  const auto p = pointers(x);
  for (int i = 0; i < detail::num_corner_samples(t); ++i) {
    if (std::abs(detail::det3(detail::corner_sample<double>(t, p.data(), i)) - beta) < margin) {
      return false;
    }
  }
  for (int g = 0; g < detail::num_gauss_samples(t); ++g) {
    if (std::abs(detail::det3(detail::hex_gauss_sample<double>(p.data(), g)) - beta) < margin) {
      return false;
    }
  }
  return true;
}

void expect_gradients_ok(const ceres::CostFunction& cost,
                         const std::vector<std::array<double, 3>>& x) {
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-3;
  ceres::GradientChecker checker(
      &cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
  ceres::GradientChecker::ProbeResults results;
  const auto p = pointers(x);
  EXPECT_TRUE(checker.Probe(p.data(), 1e-6, &results)) << results.error_log;
}

class ElementCosts : public ::testing::TestWithParam<CellType> {};

TEST_P(ElementCosts, UntangleGradientsMatchNumericDerivatives) {
  const CellType t = GetParam();
  std::mt19937 rng(7);
  int probes = 0;
  while (probes < 20) {
    // Large perturbations: valid and inverted configurations alike.
    const auto x = perturbed(t, rng, 0.45);
    // A threshold above most samples, so the hinge is active; no sample at its kink.
    if (!clear_of(t, x, 0.8, 0.05)) continue;
    std::unique_ptr<ceres::CostFunction> cost(detail::make_untangle_cost(t, 0.8));
    ASSERT_TRUE(cost);
    EXPECT_EQ(cost->num_residuals(), detail::untangle_residuals(t));
    expect_gradients_ok(*cost, x);
    ++probes;
  }
  EXPECT_EQ(probes, 20);
}

TEST_P(ElementCosts, ShapeGradientsMatchNumericDerivatives) {
  const CellType t = GetParam();
  std::mt19937 rng(8);
  int probes = 0;
  while (probes < 20) {
    const auto x = perturbed(t, rng, 0.15);
    if (min_sample_det(t, x) <= 0.05) continue;  // valid configurations only
    std::unique_ptr<ceres::CostFunction> cost(detail::make_shape_cost(t));
    ASSERT_TRUE(cost);
    EXPECT_EQ(cost->num_residuals(), detail::shape_residuals(t));
    expect_gradients_ok(*cost, x);
    ++probes;
  }
}

// The closed-form shape derivatives equal AutoDiff's (and both pass the checker above and
// here).
TEST_P(ElementCosts, ShapeClosedFormMatchesAutoDiff) {
  const CellType t = GetParam();
  std::mt19937 rng(9);
  std::unique_ptr<ceres::CostFunction> analytic(detail::make_shape_cost(t));
  std::unique_ptr<ceres::CostFunction> autodiff(detail::make_shape_cost_autodiff(t));
  ASSERT_EQ(analytic->num_residuals(), autodiff->num_residuals());
  const int nr = analytic->num_residuals();
  const int nn = mesh::num_cell_nodes(t);
  int probes = 0;
  while (probes < 20) {
    const auto x = perturbed(t, rng, 0.15);
    if (min_sample_det(t, x) <= 0.05) continue;
    const auto p = pointers(x);
    std::vector<double> r1(nr), r2(nr);
    std::vector<std::vector<double>> j1(nn, std::vector<double>(3 * nr)), j2 = j1;
    std::vector<double*> jp1, jp2;
    for (int k = 0; k < nn; ++k) {
      jp1.push_back(j1[k].data());
      jp2.push_back(j2[k].data());
    }
    ASSERT_TRUE(analytic->Evaluate(p.data(), r1.data(), jp1.data()));
    ASSERT_TRUE(autodiff->Evaluate(p.data(), r2.data(), jp2.data()));
    for (int i = 0; i < nr; ++i) EXPECT_NEAR(r1[i], r2[i], 1e-12);
    for (int k = 0; k < nn; ++k) {
      for (int i = 0; i < 3 * nr; ++i)
        EXPECT_NEAR(j1[k][i], j2[k][i], 1e-9 * (1 + std::abs(j2[k][i])));
    }
    expect_gradients_ok(*autodiff, x);
    ++probes;
  }
  // The autodiff reference is a barrier too.
  auto inv = reference_nodes(t);
  for (auto& q : inv) q[2] = -q[2];
  const auto p = pointers(inv);
  std::vector<double> r(nr);
  EXPECT_FALSE(autodiff->Evaluate(p.data(), r.data(), nullptr));
}

TEST_P(ElementCosts, ShapeIsZeroForTheIdealElementAndPositiveOtherwise) {
  const CellType t = GetParam();
  std::unique_ptr<ceres::CostFunction> cost(detail::make_shape_cost(t));
  auto x = reference_nodes(t);
  auto p = pointers(x);
  std::vector<double> r(cost->num_residuals());
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  for (double v : r) EXPECT_NEAR(v, 0, 1e-12);
  x[0][0] += 0.2;
  p = pointers(x);
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  double m = 0;
  for (double v : r) {
    EXPECT_GE(v, -1e-12);
    m = std::max(m, v);
  }
  EXPECT_GT(m, 1e-3);
}

TEST_P(ElementCosts, ShapeFailsOnAnInvertedElement) {
  const CellType t = GetParam();
  std::unique_ptr<ceres::CostFunction> cost(detail::make_shape_cost(t));
  auto x = reference_nodes(t);
  // Mirror the element: every det changes sign.
  for (auto& q : x) q[2] = -q[2];
  auto p = pointers(x);
  std::vector<double> r(cost->num_residuals());
  EXPECT_FALSE(cost->Evaluate(p.data(), r.data(), nullptr));
  // One node pushed through the opposite side.
  x = reference_nodes(t);
  if (t == CellType::kTetrahedron) {
    for (int d = 0; d < 3; ++d) x[0][d] = 2 * (x[1][d] + x[2][d] + x[3][d]) / 3 - x[0][d];
  } else {
    x[0] = {x[0][0], x[0][1], 1.5};
  }
  p = pointers(x);
  EXPECT_FALSE(cost->Evaluate(p.data(), r.data(), nullptr));
}

TEST_P(ElementCosts, UntangleIsZeroAboveTheThresholdAndPositiveWhenInverted) {
  const CellType t = GetParam();
  std::unique_ptr<ceres::CostFunction> cost(detail::make_untangle_cost(t, 0.05));
  auto x = reference_nodes(t);
  auto p = pointers(x);
  std::vector<double> r(cost->num_residuals());
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  for (double v : r) EXPECT_EQ(v, 0);
  for (auto& q : x) q[2] = -q[2];
  p = pointers(x);
  ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), nullptr));
  for (double v : r) EXPECT_GT(v, 1.0);  // (beta - det) / beta with det < 0
}

INSTANTIATE_TEST_SUITE_P(Types, ElementCosts,
                         ::testing::Values(CellType::kTetrahedron, CellType::kHexahedron,
                                           CellType::kWedge, CellType::kPyramid),
                         [](const ::testing::TestParamInfo<CellType>& info) {
                           return std::string(mesh::cell_type_name(info.param));
                         });

// The samples have the signs and numbers of quality::hex_metrics and tet_volume.
TEST(ElementJacobians, AgreeWithQualityMetrics) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const auto x = perturbed(CellType::kHexahedron, rng, 0.4);
    std::array<quality::Point, 8> q;
    for (int k = 0; k < 8; ++k) q[k] = {x[k][0], x[k][1], x[k][2]};
    const quality::HexMetrics m = quality::hex_metrics(q);
    const auto p = pointers(x);
    double corner = 1e300, gauss = 1e300;
    for (int k = 0; k < 8; ++k) {
      corner = std::min(
          corner, detail::det3(detail::corner_sample<double>(CellType::kHexahedron, p.data(), k)));
      gauss = std::min(gauss, detail::det3(detail::hex_gauss_sample<double>(p.data(), k)));
    }
    EXPECT_NEAR(corner, m.min_corner_jacobian, 1e-12);
    EXPECT_NEAR(gauss / 8, m.min_gauss_jacobian, 1e-12);  // ours: 2 x dx/dr per column
  }
  for (int i = 0; i < 200; ++i) {
    const auto x = perturbed(CellType::kTetrahedron, rng, 0.4);
    const auto p = pointers(x);
    const double det =
        detail::det3(detail::corner_sample<double>(CellType::kTetrahedron, p.data(), 0));
    const double v = quality::tet_volume({x[0][0], x[0][1], x[0][2]}, {x[1][0], x[1][1], x[1][2]},
                                         {x[2][0], x[2][1], x[2][2]}, {x[3][0], x[3][1], x[3][2]});
    EXPECT_NEAR(det, 6 * v, 1e-12);
  }
  // A unit cube: det 1 at every corner and Gauss point (the scaling the thresholds use).
  const auto cube = reference_nodes(CellType::kHexahedron);
  EXPECT_NEAR(min_sample_det(CellType::kHexahedron, cube), 1.0, 1e-12);
}

// Every corner frame of a positive cell of each type is right-handed.
TEST(ElementJacobians, ReferenceCellsArePositiveAtEverySample) {
  for (CellType t :
       {CellType::kTetrahedron, CellType::kHexahedron, CellType::kWedge, CellType::kPyramid}) {
    const auto x = reference_nodes(t);
    const auto p = pointers(x);
    for (int i = 0; i < mesh::cell_info(t).num_corner_frames; ++i) {
      EXPECT_GT(detail::det3(detail::corner_sample<double>(t, p.data(), i)), 0)
          << mesh::cell_type_name(t) << " corner " << i;
    }
  }
}

TEST(NodeCosts, SurfaceGradientsMatchNumericDerivatives) {
  const auto sphere = sphere_field({1, 2, 3}, 5);
  const auto plane = plane_field({0, 0, 1}, {1, -2, 0.5});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-8, 8);
  for (const SurfaceField* f : {sphere.get(), plane.get()}) {
    for (int i = 0; i < 20; ++i) {
      std::unique_ptr<ceres::CostFunction> cost(detail::make_surface_cost(f, 10.0, 2.0));
      const std::vector<std::array<double, 3>> x = {{u(rng), u(rng), u(rng)}};
      expect_gradients_ok(*cost, x);
      const auto p = pointers(x);
      double r = 0;
      ASSERT_TRUE(cost->Evaluate(p.data(), &r, nullptr));
      EXPECT_NEAR(r, 10.0 / 2.0 * f->value(x[0].data(), nullptr), 1e-12);
    }
  }
}

TEST(NodeCosts, AnchorGradientsMatchNumericDerivatives) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int i = 0; i < 20; ++i) {
    const double target[3] = {u(rng), u(rng), u(rng)};
    std::unique_ptr<ceres::CostFunction> cost(detail::make_anchor_cost(target, 2.0, 0.5));
    const std::vector<std::array<double, 3>> x = {{u(rng), u(rng), u(rng)}};
    expect_gradients_ok(*cost, x);
    const auto p = pointers(x);
    double r[3];
    ASSERT_TRUE(cost->Evaluate(p.data(), r, nullptr));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], 4.0 * (x[0][k] - target[k]), 1e-12);
  }
}

}  // namespace
}  // namespace voxmesh::optimize
