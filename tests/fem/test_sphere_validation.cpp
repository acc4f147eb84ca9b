// Sphere validation on voxel meshes of small phantoms: exactness where the analytic
// solution is linear, errors that fall under refinement, the reusable solver.
#include <gtest/gtest.h>

#include <cmath>

#include "voxmesh/fem/solve.h"
#include "voxmesh/fem/sphere_validation.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::fem {
namespace {

// Two shells (radii 20, 30 mm) in a box with 6 mm of exterior, meshed by the voxel path.
mesh::Mesh sphere_validation_mesh(double voxel, bool exterior, voxel::ElementType element,
                                  double shift) {
  validate::SpherePhantomOptions p;
  p.radii = {20, 30};
  p.voxel_mm = voxel;
  p.extent_mm = 2 * std::ceil(36 / voxel) * voxel;
  auto image = validate::make_sphere_phantom(p);
  EXPECT_TRUE(image);
  if (exterior) {
    for (Label& l : image->labels())
      if (l == 0) l = 3;
  }
  pipeline::VoxelMeshOptions o;
  o.element = element;
  o.shift.surface_factor = o.shift.interface_factor = shift;
  auto r = pipeline::mesh_label_image(*image, o);
  EXPECT_TRUE(r) << r.status().message();
  return std::move(r->mesh);
}

SphereValidationOptions sphere_validation_options(double sigma_inner, double sigma_outer) {
  SphereValidationOptions o;
  o.model.radii_mm = {20, 30};
  o.model.sigma_radial = {sigma_inner, sigma_outer};
  o.model.sigma_tangential = o.model.sigma_radial;
  o.sigma_exterior = sigma_outer;
  o.eccentricities = {0.5};
  o.dipole_directions = 2;
  o.electrodes = 60;
  return o;
}

// One conductivity everywhere: the l = 1 solution is the linear -E0 z, which hexahedra
// (shifted: non-affine) and tets reproduce exactly, with the embedded and with the
// Dirichlet variant.
TEST(SphereValidation, UniformConductivityIsExact) {
  const SphereValidationOptions o = sphere_validation_options(0.33, 0.33);
  for (auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    for (bool exterior : {true, false}) {
      const mesh::Mesh m = sphere_validation_mesh(4, exterior, element, 0.3);
      auto r = solve_uniform_field_problem(m, o);
      ASSERT_TRUE(r) << r.status().message();
      EXPECT_EQ(r->variant, exterior ? "embedded" : "dirichlet");
      EXPECT_LT(r->rel_l2, 1e-8);
      EXPECT_LT(r->energy, 1e-6);
      EXPECT_GT(r->dirichlet_nodes, 0);
      EXPECT_EQ(r->potential.size(), m.num_points());
    }
  }
}

// With a conductivity jump the staircase costs accuracy, and halving the voxel reduces
// the nodal error.
TEST(SphereValidation, UniformFieldErrorFallsUnderRefinement) {
  const SphereValidationOptions o = sphere_validation_options(0.33, 0.01);
  double previous = 1e9;
  for (double voxel : {4.0, 2.0}) {
    auto r = solve_uniform_field_problem(
        sphere_validation_mesh(voxel, true, voxel::ElementType::kHex, 0.0), o);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_GT(r->rel_l2, 1e-4);
    EXPECT_LT(r->rel_l2, 0.5 * previous) << voxel << " mm";
    previous = r->rel_l2;
  }
}

// Dipoles in a homogeneous sphere: small, finite topography errors that fall under
// refinement; the exterior cells are dropped first.
TEST(SphereValidation, DipoleErrorsFallUnderRefinement) {
  const SphereValidationOptions o = sphere_validation_options(0.33, 0.33);
  double previous = 1e9;
  for (double voxel : {4.0, 2.0}) {
    auto r = solve_dipole_problems(
        sphere_validation_mesh(voxel, true, voxel::ElementType::kHex, 0.3), o);
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_EQ(r->groups.size(), 2u);  // one eccentricity, radial and tangential
    EXPECT_GE(r->electrodes, 50);
    EXPECT_LT(r->max_electrode_offset_mm, voxel);
    double worst = 0;
    for (const auto& g : r->groups) {
      ASSERT_EQ(g.rdm.size(), 2u);
      EXPECT_EQ(g.outside_source_shell, 0);
      EXPECT_LT(g.rdm_max, 0.2);
      EXPECT_LT(std::abs(g.lnmag_max), 0.3);
      worst = std::max(worst, g.rdm_max);
    }
    EXPECT_LT(worst, previous) << voxel << " mm";
    previous = worst;
  }
}

TEST(SphereValidation, RefusesBadOptionsAndMeshes) {
  SphereValidationOptions o = sphere_validation_options(0.33, 0.01);
  o.eccentricities = {1.0};
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o = sphere_validation_options(0.33, 0.01);
  o.exterior_label = 2;  // a shell's label
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o = sphere_validation_options(0.33, 0.01);
  mesh::Mesh m = sphere_validation_mesh(4, true, voxel::ElementType::kHex, 0.0);
  for (Label& l : m.labels) l = 3;  // exterior only
  EXPECT_EQ(solve_uniform_field_problem(m, o).status().code(), ErrorCode::kEmptyLabels);
  EXPECT_EQ(solve_dipole_problems(m, o).status().code(), ErrorCode::kEmptyLabels);
  for (Label& l : m.labels) l = 7;  // no conductivity
  EXPECT_EQ(solve_uniform_field_problem(m, o).status().code(), ErrorCode::kInvalidArgument);
}

// One prepared solver, several loads and Dirichlet values: the same answers as separate
// solves.
TEST(LinearSolver, ReusedForManyLoadsMatchesSeparateSolves) {
  const mesh::Mesh m = sphere_validation_mesh(4, false, voxel::ElementType::kTet5, 0.0);
  const SphereValidationOptions o = sphere_validation_options(0.33, 0.01);
  auto k = assemble_stiffness(m, sphere_conductivities(o));
  ASSERT_TRUE(k);
  const std::vector<Index> fixed = {0, 5, 17};
  SolveOptions so;
  so.relative_tolerance = 1e-12;
  auto solver = LinearSolver::prepare(*k, fixed, so);
  ASSERT_TRUE(solver);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
    load[40 + trial] = 1e-3;
    load[90] = -2e-3 * trial;
    const std::vector<double> values = {0.0, 0.1 * trial, -0.2};
    auto a = solver->solve(load, values);
    auto b = solve_linear_system(*k, load, {fixed, values}, so);
    ASSERT_TRUE(a && b);
    EXPECT_LT((*a - *b).norm(), 1e-9 * std::max(1.0, b->norm()));
    EXPECT_DOUBLE_EQ((*a)[5], 0.1 * trial);
  }
  EXPECT_EQ(solver->solve(Eigen::VectorXd::Zero(3), {0, 0, 0}).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(solver->solve(Eigen::VectorXd::Zero(m.num_points()), {0}).status().code(),
            ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::fem
