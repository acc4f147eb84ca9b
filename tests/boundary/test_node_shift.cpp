// Node shifting: validity bound, where nodes move, and that it brings interfaces
// closer to the true surfaces.
#include <gtest/gtest.h>

#include <cmath>

#include "util/synthetic.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh {
namespace {

using pipeline::VoxelMeshOptions;
using voxel::ElementType;

VoxelMeshOptions shifted(ElementType t, double s) {
  VoxelMeshOptions o;
  o.element = t;
  o.shift.surface_factor = o.shift.interface_factor = s;
  return o;
}

class ShiftCorpus : public testing::TestWithParam<std::tuple<int, ElementType>> {};

TEST_P(ShiftCorpus, ValidAndConformingAtTheLimit) {
  const auto corpus = testutil::corpus();
  const auto& named = corpus[static_cast<std::size_t>(std::get<0>(GetParam()))];
  auto r = pipeline::mesh_label_image(named.image, shifted(std::get<1>(GetParam()), 0.3));
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->report.finish.quality.all_valid());
  EXPECT_TRUE(validate::check_conformity(r->mesh).ok());
  if (std::get<1>(GetParam()) == ElementType::kHex) {
    // Theory: worst scaled Jacobian 1 - 3 S = 0.1 (boxes of any aspect keep the bound
    // only up to their anisotropy, so check the isotropic images strictly).
    const auto& sp = named.image.geometry().spacing();
    if (sp.maxCoeff() == sp.minCoeff()) {
      EXPECT_GE(r->report.finish.quality.total.min_scaled_jacobian_corner, 0.1 - 1e-9)
          << named.name;
    }
    EXPECT_GT(r->report.finish.quality.total.min_scaled_jacobian_gauss, 0) << named.name;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, ShiftCorpus,
    testing::Combine(testing::Range(0, static_cast<int>(testutil::corpus().size())),
                     testing::Values(ElementType::kHex, ElementType::kTet5, ElementType::kTet6)));

TEST(NodeShift, SingleVoxelCornersMoveInwards) {
  auto im = testutil::blank(3, 3, 3);
  im.at(1, 1, 1) = 1;
  auto r = pipeline::mesh_label_image(im, shifted(ElementType::kHex, 0.3));
  ASSERT_TRUE(r);
  // Every corner has 1 tissue brick of 8: it moves 30% towards the voxel centre
  // (1, 1, 1), from a distance of sqrt(3)/2.
  for (std::int64_t p = 0; p < r->mesh.num_points(); ++p) {
    const Eigen::Vector3d x(r->mesh.point(p));
    EXPECT_NEAR((x - Eigen::Vector3d(1, 1, 1)).norm(), 0.7 * std::sqrt(3.0) / 2, 1e-12);
  }
  EXPECT_EQ(r->report.shift.surface_nodes_shifted, 8);
  EXPECT_NEAR(r->report.finish.quality.total.volume, 0.7 * 0.7 * 0.7, 1e-12);
}

TEST(NodeShift, SurfaceAndInterfaceSwitches) {
  const auto corpus = testutil::corpus();
  const auto& spheres = corpus[2].image;  // nested spheres: surface and interfaces
  VoxelMeshOptions o;
  o.shift.surface_factor = 0.3;
  auto surface_only = pipeline::mesh_label_image(spheres, o);
  ASSERT_TRUE(surface_only);
  EXPECT_GT(surface_only->report.shift.surface_nodes_shifted, 0);
  EXPECT_EQ(surface_only->report.shift.interface_nodes_shifted, 0);
  o.shift.surface_factor = 0;
  o.shift.interface_factor = 0.3;
  auto interfaces_only = pipeline::mesh_label_image(spheres, o);
  ASSERT_TRUE(interfaces_only);
  EXPECT_EQ(interfaces_only->report.shift.surface_nodes_shifted, 0);
  EXPECT_GT(interfaces_only->report.shift.interface_nodes_shifted, 0);
}

TEST(NodeShift, ImageBorderStaysPlanar) {
  // A slab filling the image border planes x = 0 and x = max: border nodes slide within
  // their plane.
  auto im = testutil::blank(4, 5, 5);
  for (int k = 1; k < 4; ++k)
    for (int j = 1; j < 4; ++j)
      for (int i = 0; i < 4; ++i) im.at(i, j, k) = 1;
  auto r = pipeline::mesh_label_image(im, shifted(ElementType::kHex, 0.3));
  ASSERT_TRUE(r);
  int on_border = 0;
  for (std::int64_t p = 0; p < r->mesh.num_points(); ++p) {
    const double x = r->mesh.point(p)[0];
    // Unshifted x positions are -0.5 + integer; border ones must stay exactly.
    if (std::abs(x + 0.5) < 0.2 || std::abs(x - 3.5) < 0.2) {
      EXPECT_TRUE(x == -0.5 || x == 3.5) << x;
      ++on_border;
    }
  }
  EXPECT_GT(on_border, 0);
}

TEST(NodeShift, Options) {
  VoxelMeshOptions o;
  o.shift.surface_factor = 0.31;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o.shift.surface_factor = -0.1;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o.shift.surface_factor = 0.3;
  EXPECT_TRUE(o.validate().is_ok());
}

TEST(NodeShift, BringsSphereInterfacesCloser) {
  validate::SpherePhantomOptions p;
  p.voxel_mm = 4;
  p.radii = {40, 60, 72, 88};  // thick shells at this coarse voxel size
  auto im = validate::make_sphere_phantom(p);
  ASSERT_TRUE(im);
  auto plain = pipeline::mesh_label_image(*im, shifted(ElementType::kHex, 0));
  auto smooth = pipeline::mesh_label_image(*im, shifted(ElementType::kHex, 0.3));
  ASSERT_TRUE(plain && smooth);
  const auto e0 =
      validate::sphere_interface_error(plain->mesh, Eigen::Vector3d::Zero(), p.radii, p.voxel_mm);
  const auto e1 =
      validate::sphere_interface_error(smooth->mesh, Eigen::Vector3d::Zero(), p.radii, p.voxel_mm);
  EXPECT_EQ(e0.nodes, e1.nodes);
  EXPECT_LT(e1.mean, e0.mean);
  EXPECT_TRUE(smooth->report.finish.quality.all_valid());
  EXPECT_GE(smooth->report.finish.quality.total.min_scaled_jacobian_corner, 0.1 - 1e-9);
}

}  // namespace
}  // namespace voxmesh
