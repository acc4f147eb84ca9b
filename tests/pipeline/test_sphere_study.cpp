// The sphere study: every method meshed twice (embedded, spheres only) and judged.
#include <gtest/gtest.h>

#include "voxmesh/pipeline/sphere_study.h"

namespace voxmesh::pipeline {
namespace {

TEST(SphereStudy, EveryMethodAtACoarseVoxel) {
  SphereStudyOptions o;
  o.voxel_mm = 12;
  o.validation.eccentricities = {0.5};
  o.validation.dipole_directions = 1;
  o.validation.electrodes = 30;
  o.keep_meshes = true;
  auto study = run_sphere_study(o);
  ASSERT_TRUE(study) << study.status().message();
  ASSERT_EQ(study->methods.size(), sphere_study_default_methods().size());
  EXPECT_EQ(study->model.num_shells(), 4);
  EXPECT_GT(study->box_mm, 2 * 92.0);
  for (const auto& m : study->methods) {
    ASSERT_TRUE(m.uniform_field && m.dipoles && m.embedded_mesh) << m.method;
    EXPECT_EQ(m.uniform_field->variant, "embedded");
    EXPECT_GT(m.uniform_field->nodes, m.nodes) << "the exterior adds nodes";
    EXPECT_EQ(m.embedded_mesh->num_points(), m.uniform_field->nodes);
    EXPECT_EQ(m.dipoles->groups.size(), 2u);
    EXPECT_GT(m.uniform_field->rel_l2, 0);
  }
  // Same lattice, same node counts: hex and its shifted variant.
  EXPECT_EQ(study->methods[0].nodes, study->methods[1].nodes);
}

// Graded methods: fewer elements than the isotropic tet6 mesh of the same phantom, the
// same node lattice for tets and hybrid, and a solution close to the analytic one.
TEST(SphereStudy, GradedMethods) {
  SphereStudyOptions o;
  o.voxel_mm = 4;
  o.dipoles = false;
  o.methods = {"tet6", "tet6-graded", "hybrid-graded-shift"};
  auto study = run_sphere_study(o);
  ASSERT_TRUE(study) << study.status().message();
  ASSERT_EQ(study->methods.size(), 3u);
  EXPECT_LT(study->methods[1].elements, study->methods[0].elements);
  EXPECT_LT(study->methods[2].elements, study->methods[1].elements);
  EXPECT_EQ(study->methods[1].nodes, study->methods[2].nodes);
  for (const auto& m : study->methods) {
    ASSERT_TRUE(m.uniform_field) << m.method;
    EXPECT_LT(m.uniform_field->rel_l2, 0.35) << m.method;  // 4 mm voxels: 0.22-0.29
  }
  o.methods = {"tet5-graded"};
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
}

// Marching meshes (smoothed or not): the FE solution of the l = 1 problem is far closer
// to the analytic one than the staircase tet6 mesh's at the same voxel.
TEST(SphereStudy, MarchingMethods) {
  SphereStudyOptions o;
  o.voxel_mm = 4;
  o.dipoles = false;
  o.methods = {"tet6", "marching", "marching-smooth"};
  auto study = run_sphere_study(o);
  ASSERT_TRUE(study) << study.status().message();
  ASSERT_EQ(study->methods.size(), 3u);
  for (const auto& m : study->methods) ASSERT_TRUE(m.uniform_field) << m.method;
  // Measured: tet6 0.289, marching 0.077, marching-smooth (sigma 0, 20 iterations) 0.065.
  EXPECT_LT(study->methods[1].uniform_field->rel_l2, 0.5 * study->methods[0].uniform_field->rel_l2);
  EXPECT_LT(study->methods[2].uniform_field->rel_l2, 0.5 * study->methods[0].uniform_field->rel_l2);
}

TEST(SphereStudy, OptionsAreChecked) {
  SphereStudyOptions o;
  o.methods = {"hex", "octree"};
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o = SphereStudyOptions{};
  o.shells = 2;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o = SphereStudyOptions{};
  o.anisotropic_skull = 10;
  const fem::ShellModel m = o.model();
  EXPECT_NEAR(m.sigma_tangential[2] / m.sigma_radial[2], 10, 1e-12);
  EXPECT_EQ(m.sigma_radial[3], m.sigma_tangential[3]);
  o.shells = 3;
  EXPECT_EQ(o.model().radii_mm.size(), 3u);
  EXPECT_NEAR(o.model().sigma_tangential[1] / o.model().sigma_radial[1], 10, 1e-12);
}

}  // namespace
}  // namespace voxmesh::pipeline
