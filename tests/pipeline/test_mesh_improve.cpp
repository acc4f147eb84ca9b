// The voxel path with the optimiser (VoxelMeshOptions::improve, `voxmesh mesh --improve`):
// valid and conforming meshes, node shifting beyond 0.3 made valid, and smooth surfaces
// closer to the true sphere radii than the staircase.
#include <gtest/gtest.h>

#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::pipeline {
namespace {

// Two nested spheres (radii 5 and 7 mm, 1 mm voxels, a 20 mm cube): a few thousand
// elements, small enough for ASan.
const std::vector<double> kRadii = {5.0, 7.0};

image::LabelImage small_phantom() {
  validate::SpherePhantomOptions o;
  o.radii = kRadii;
  o.voxel_mm = 1.0;
  o.extent_mm = 20;
  return validate::make_sphere_phantom(o).value();
}

VoxelMeshOptions improved(voxel::ElementType element, double shift, bool smooth) {
  VoxelMeshOptions o;
  o.element = element;
  o.shift.max_factor = boundary::NodeShiftOptions::kMaxImprovedFactor;
  o.shift.surface_factor = o.shift.interface_factor = shift;
  ImproveSettings s;
  s.smooth_surface = smooth;
  s.optimize.num_threads = 1;
  o.improve = s;
  return o;
}

void expect_valid_and_conforming(const mesh::Mesh& m, const std::string& what) {
  EXPECT_TRUE(quality::measure_quality(m).all_valid()) << what;
  const validate::ConformityReport c = validate::check_conformity(m);
  EXPECT_TRUE(c.ok()) << what << ": " << (c.problems().empty() ? "" : c.problems().front());
}

double interface_error(const mesh::Mesh& m) {
  return validate::sphere_interface_error(m, Eigen::Vector3d::Zero(), kRadii, 1.0).mean;
}

TEST(MeshImprove, ShiftAbove03NeedsImprove) {
  VoxelMeshOptions o;
  o.shift.surface_factor = 0.45;
  EXPECT_FALSE(o.validate());
  o.shift.max_factor = boundary::NodeShiftOptions::kMaxImprovedFactor;
  EXPECT_FALSE(o.validate()) << "a raised limit without the optimiser";
  o.improve = ImproveSettings{};
  EXPECT_TRUE(o.validate());
  o.shift.surface_factor = 0.5;
  EXPECT_FALSE(o.validate());
}

TEST(MeshImprove, StaircaseImprovedIsValidConformingAndUnchangedInShape) {
  const image::LabelImage image = small_phantom();
  for (auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    auto r = mesh_label_image(image, improved(element, 0, false));
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_TRUE(r->report.improve);
    EXPECT_EQ(r->report.improve->report.after.inverted_cells, 0);
    EXPECT_EQ(r->report.finish.outcome, Outcome::kDone);
    expect_valid_and_conforming(r->mesh, voxel::element_type_name(element));
  }
}

TEST(MeshImprove, Shift045WithImproveIsValid) {
  const image::LabelImage image = small_phantom();
  for (auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    auto r = mesh_label_image(image, improved(element, 0.45, false));
    ASSERT_TRUE(r) << r.status().message();
    ASSERT_TRUE(r->report.improve);
    EXPECT_NE(r->report.finish.outcome, Outcome::kFailed);
    expect_valid_and_conforming(r->mesh, voxel::element_type_name(element));
    // The shift happened: the nodes are no longer on the staircase.
    EXPECT_GT(r->report.shift.surface_nodes_shifted, 0);
  }
}

TEST(MeshImprove, SmoothSurfaceIsCloserToTheSpheres) {
  const image::LabelImage image = small_phantom();
  for (auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    const std::string what = voxel::element_type_name(element);
    auto fixed = mesh_label_image(image, improved(element, 0, false));
    auto smooth = mesh_label_image(image, improved(element, 0, true));
    ASSERT_TRUE(fixed) << fixed.status().message();
    ASSERT_TRUE(smooth) << smooth.status().message();
    ASSERT_TRUE(smooth->report.improve);
    EXPECT_GT(smooth->report.improve->held_nodes, 0) << what;
    expect_valid_and_conforming(smooth->mesh, what);
    const double e_fixed = interface_error(fixed->mesh);
    const double e_smooth = interface_error(smooth->mesh);
    EXPECT_LT(e_smooth, e_fixed) << what;
  }
}

}  // namespace
}  // namespace voxmesh::pipeline
