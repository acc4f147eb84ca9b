// The per-cell quality floor of the shape stage (costs.h: make_shape_cost's floor) and the
// outcome when held nodes cannot reach their surfaces: a staircase ball whose corner
// hexahedra cannot all reach the sphere with SJ >= 0.3 keeps the fit of the others instead
// of the round being restored wholesale, and the outcome says the target was missed.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "../../lib/optimize/src/costs.h"
#include "optimize/optimize_test_support.h"
#include "util/synthetic.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/optimize/optimize.h"
#include "voxmesh/optimize/surface_field.h"
#include "voxmesh/pipeline/voxel_mesher.h"

namespace voxmesh::optimize {
namespace {

using test_support::boundary_nodes;

using mesh::CellType;

// Evaluates the cost at nodes x (no Jacobians).
bool evaluates(const ceres::CostFunction& cost, const std::vector<std::array<double, 3>>& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  std::vector<double> r(cost.num_residuals());
  return cost.Evaluate(p.data(), r.data(), nullptr);
}

// Unit cube with its top face sheared by s along x: scaled Jacobian 1 / sqrt(1 + s^2) at
// every corner and Gauss point (the map is affine).
std::vector<std::array<double, 3>> sheared_hex(double s) {
  return {{0, 0, 0}, {1, 0, 0},     {1, 1, 0},     {0, 1, 0},
          {s, 0, 1}, {1 + s, 0, 1}, {1 + s, 1, 1}, {s, 1, 1}};
}

TEST(ShapeFloor, HexCostFailsBelowItsScaledJacobianFloor) {
  const auto x = sheared_hex(1.0);  // SJ 0.7071
  for (bool closed_form : {true, false}) {
    auto make = [&](double floor) {
      return std::unique_ptr<ceres::CostFunction>(
          closed_form ? detail::make_shape_cost(CellType::kHexahedron, floor)
                      : detail::make_shape_cost_autodiff(CellType::kHexahedron, floor));
    };
    EXPECT_TRUE(evaluates(*make(-std::numeric_limits<double>::infinity()), x));
    EXPECT_TRUE(evaluates(*make(0.70), x));
    EXPECT_FALSE(evaluates(*make(0.72), x));
  }
}

TEST(ShapeFloor, TetCostFailsBelowItsDihedralFloor) {
  const double s3 = std::sqrt(3.0);
  const std::vector<std::array<double, 3>> x = {
      {0, 0, 0}, {1, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, std::sqrt(2.0 / 3.0)}};  // 70.53 deg
  std::unique_ptr<ceres::CostFunction> below(detail::make_shape_cost(CellType::kTetrahedron, 70));
  std::unique_ptr<ceres::CostFunction> above(detail::make_shape_cost(CellType::kTetrahedron, 71));
  EXPECT_TRUE(evaluates(*below, x));
  EXPECT_FALSE(evaluates(*above, x));
}

// A floor below the quality leaves the derivatives as they were.
TEST(ShapeFloor, GradientsWithAFloorMatchNumericDerivatives) {
  const auto x = sheared_hex(0.4);
  std::unique_ptr<ceres::CostFunction> cost(detail::make_shape_cost(CellType::kHexahedron, 0.3));
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-3;
  ceres::GradientChecker checker(
      cost.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
  ceres::GradientChecker::ProbeResults res;
  EXPECT_TRUE(checker.Probe(p.data(), 1e-6, &res)) << res.error_log;
}

std::string notes(const OptimizeReport& r) {
  std::string s = std::string(optimize_outcome_name(r.outcome)) + "\n";
  for (const StageReport& st : r.stages) {
    s += "  " + st.name + ": " + std::to_string(st.iterations) + " it, " + st.termination + "\n";
  }
  for (const std::string& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

bool restored(const OptimizeReport& r) {
  for (const std::string& n : r.notes) {
    if (n.find("restored") != std::string::npos) return true;
  }
  return false;
}

// The staircase hex ball of radius `radius` voxels with its boundary nodes on the sphere.
struct Ball {
  mesh::Mesh mesh;
  NodeConstraints cons;
};
Ball staircase_ball(int n, double radius) {
  image::LabelImage img = testutil::blank(n, n, n);
  const double c0 = (n - 1) / 2.0;
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt((i - c0) * (i - c0) + (j - c0) * (j - c0) + (k - c0) * (k - c0));
        img.at(i, j, k) = r < radius ? 1 : 0;
      }
    }
  }
  pipeline::VoxelMeshOptions vo;
  vo.element = voxel::ElementType::kHex;
  auto mr = pipeline::mesh_label_image(img, vo);
  EXPECT_TRUE(mr) << mr.status().message();
  Ball b{std::move(mr->mesh), {}};
  const std::vector<char> on = boundary_nodes(b.mesh);
  b.cons.role.assign(b.mesh.num_points(), NodeRole::kFree);
  b.cons.surface.assign(b.mesh.num_points(), {-1, -1});
  b.cons.surfaces.push_back(sphere_field(Eigen::Vector3d(c0, c0, c0), radius));
  for (std::int64_t p = 0; p < b.mesh.num_points(); ++p) {
    if (on[p]) {
      b.cons.role[p] = NodeRole::kOnSurface;
      b.cons.surface[p] = {0, -1};
    }
  }
  return b;
}

// Default options (region bad, target SJ 0.3), 20 iterations: some corner hexes of the
// staircase cannot reach the sphere with SJ >= 0.3. Without the floor in the shape stage
// round 1 ended with a hex at SJ 0.298 and was restored wholesale (mean distance 0.379
// before and after, outcome "done"); with it every round is kept and the mean ends at
// 0.042 (measured with the floor switched off and on).
TEST(ShapeFloor, StaircaseBallKeepsTheFitWhereCornersCannotReachTheSphere) {
  Ball b = staircase_ball(15, 6.0);
  OptimizeOptions o;
  o.num_threads = 2;
  o.max_iterations = 20;
  auto r = optimize_mesh(b.mesh, b.cons, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_FALSE(restored(*r)) << notes(*r);
  EXPECT_EQ(r->after.inverted_cells, 0);
  EXPECT_GE(r->after.min_scaled_jacobian, 0.3 - 1e-9) << notes(*r);
  EXPECT_GT(r->before.surface_distance_mean, 0.2);
  EXPECT_LT(r->after.surface_distance_mean, 0.5 * r->before.surface_distance_mean) << notes(*r);
  // Some held nodes stay off the sphere: the target is missed, never "done".
  EXPECT_GT(r->after.surface_distance_max, o.surface_tolerance);
  EXPECT_EQ(r->outcome, OptimizeOutcome::kTargetMissed) << notes(*r);
}

// One held node whose surface lies where its cells would drop below the target: it moves
// part of the way, and the outcome is kTargetMissed (not kDone), though every cell meets
// its target.
TEST(ShapeFloor, HeldNodeThatCannotReachItsSurfaceMissesTheTarget) {
  image::LabelImage img = testutil::blank(2, 2, 2);
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) img.at(i, j, k) = 1;
    }
  }
  pipeline::VoxelMeshOptions vo;
  vo.element = voxel::ElementType::kHex;
  auto mr = pipeline::mesh_label_image(img, vo);
  ASSERT_TRUE(mr) << mr.status().message();
  mesh::Mesh& m = mr->mesh;
  // The centre node (the only one shared by all 8 hexes).
  const mesh::NodeCells inc = mesh::node_cells(m);
  Index centre = -1;
  for (Index p = 0; p < static_cast<Index>(m.num_points()); ++p) {
    if (inc.degree(p) == 8) centre = p;
  }
  ASSERT_GE(centre, 0);
  NodeConstraints c;
  c.role.assign(m.num_points(), NodeRole::kFixed);
  c.surface.assign(m.num_points(), {-1, -1});
  c.role[centre] = NodeRole::kOnSurface;
  c.surface[centre] = {0, -1};
  const double* x0 = m.point(centre);
  const double x_start = x0[0];
  // The plane x = centre + 1.5 (edge 1), beyond the fixed neighbour at + 1: reaching it
  // would invert four hexes, and long before that they drop below SJ 0.3.
  c.surfaces.push_back(
      plane_field(Eigen::Vector3d(x0[0] + 1.5, x0[1], x0[2]), Eigen::Vector3d(1, 0, 0)));
  OptimizeOptions o;
  o.num_threads = 2;
  auto r = optimize_mesh(m, c, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->after.inverted_cells, 0);
  EXPECT_GE(r->after.min_scaled_jacobian, 0.3 - 1e-9) << notes(*r);
  EXPECT_GT(m.point(centre)[0], x_start + 0.2) << notes(*r);  // moved towards it
  EXPECT_GT(r->after.surface_distance_max, 0.4);              // but not onto it
  EXPECT_EQ(r->outcome, OptimizeOutcome::kTargetMissed) << notes(*r);
}

}  // namespace
}  // namespace voxmesh::optimize
