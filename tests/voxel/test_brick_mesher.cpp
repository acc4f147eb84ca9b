// Every element type x every synthetic image: the invariants of a brick mesh.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "util/synthetic.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"

namespace voxmesh {
namespace {

using pipeline::VoxelMeshOptions;
using voxel::ElementType;

struct Case {
  std::string image_name;
  ElementType element;
  int e_min;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return info.param.image_name + "_" + voxel::element_type_name(info.param.element) + "_e" +
         std::to_string(info.param.e_min);
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const auto& im : testutil::corpus())
    for (ElementType t : {ElementType::kHex, ElementType::kTet5, ElementType::kTet6})
      for (int e : {1, 2}) cases.push_back({im.name, t, e});
  return cases;
}

image::LabelImage corpus_image(const std::string& name) {
  for (auto& im : testutil::corpus())
    if (im.name == name) return im.image;
  ADD_FAILURE() << "no corpus image " << name;
  return {};
}

class BrickMesherInvariants : public testing::TestWithParam<Case> {};

TEST_P(BrickMesherInvariants, ConformingPositiveAndFaithful) {
  const Case& c = GetParam();
  const image::LabelImage image = corpus_image(c.image_name);
  VoxelMeshOptions options;
  options.element = c.element;
  options.bricks.e_min = c.e_min;
  auto result = pipeline::mesh_label_image(image, options);
  if (!result) {
    // At e_min 2 a tiny structure may lose every brick to background: that is the one
    // acceptable failure, and it must say so.
    ASSERT_EQ(result.status().code(), ErrorCode::kEmptyLabels) << result.status().message();
    ASSERT_GT(c.e_min, 1);
    return;
  }
  const mesh::Mesh& mesh = result->mesh;
  ASSERT_GT(mesh.num_cells(), 0);

  const auto conformity = validate::check_conformity(mesh);
  for (const auto& p : conformity.problems()) ADD_FAILURE() << p;
  EXPECT_TRUE(conformity.ok());

  const auto& q = result->report.finish.quality;
  EXPECT_TRUE(q.all_valid());
  EXPECT_GT(q.total.min_volume, 0);
  if (c.element == ElementType::kHex) {
    EXPECT_GT(q.total.min_scaled_jacobian_corner, 0.999);  // boxes, even oblique
  }

  // Every label in the mesh comes from the image and none is background.
  const auto counts = image::label_counts(image);
  for (Label l : mesh.labels) {
    EXPECT_NE(l, kBackground);
    EXPECT_TRUE(counts.count(l));
  }
  // Coordinates lie in the image's physical box (voxel-corner extent).
  const auto& g = image.geometry();
  for (std::int64_t p = 0; p < mesh.num_points(); ++p) {
    const Eigen::Vector3d idx =
        g.physical_to_index(Eigen::Map<const Eigen::Vector3d>(mesh.point(p)));
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(idx[d], -0.5 - 1e-9);
      EXPECT_LE(idx[d], g.size()[d] - 0.5 + 1e-9);
    }
  }
  // Slice-by-slice numbering bounds the bandwidth by one lattice slice plus a row.
  const std::int64_t lx = (g.size()[0] + c.e_min - 1) / c.e_min + 1;
  const std::int64_t ly = (g.size()[1] + c.e_min - 1) / c.e_min + 1;
  EXPECT_LE(result->report.finish.bandwidth, lx * ly + lx + 2);

  if (c.e_min == 1) {
    // Exact per-label volumes and centroids back in their own voxels.
    for (const auto& [label, v] : validate::compare_label_volumes(mesh, image)) {
      EXPECT_NEAR(v.mesh, v.image, 1e-9 * std::max(1.0, v.image)) << "label " << label;
    }
    const auto agreement = validate::check_centroid_labels(mesh, image);
    EXPECT_TRUE(agreement.ok()) << agreement.wrong_label << " wrong, " << agreement.outside_image
                                << " outside";
  } else {
    // Bricks clipped at the border: total volume is the sum of meshed brick volumes,
    // never more than the image's box.
    EXPECT_LE(q.total.volume, g.num_voxels() * g.voxel_volume() * (1 + 1e-12));
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BrickMesherInvariants, testing::ValuesIn(all_cases()), case_name);

TEST(BrickMesher, CubeSplitAngles) {
  auto im = testutil::blank(2, 2, 2);
  for (auto& l : im.labels()) l = 1;
  VoxelMeshOptions o;
  o.element = ElementType::kTet5;
  auto five = pipeline::mesh_label_image(im, o);
  ASSERT_TRUE(five);
  EXPECT_EQ(five->mesh.num_cells(), 40);
  EXPECT_NEAR(five->report.finish.quality.total.min_dihedral_deg, 54.7356, 1e-3);
  EXPECT_NEAR(five->report.finish.quality.total.max_dihedral_deg, 90.0, 1e-9);
  o.element = ElementType::kTet6;
  auto six = pipeline::mesh_label_image(im, o);
  ASSERT_TRUE(six);
  EXPECT_EQ(six->mesh.num_cells(), 48);
  EXPECT_NEAR(six->report.finish.quality.total.min_dihedral_deg, 45.0, 1e-9);
  EXPECT_NEAR(six->report.finish.quality.total.max_dihedral_deg, 90.0, 1e-9);
  EXPECT_EQ(six->mesh.num_points(), 27);
}

TEST(BrickMesher, NonManifoldContactsShareNodes) {
  // Two voxels sharing only an edge: 16 corners, 2 of them shared -> 14 nodes.
  auto im = testutil::blank(4, 4, 3);
  im.at(1, 1, 1) = 1;
  im.at(2, 2, 1) = 1;
  auto r = pipeline::mesh_label_image(im, {});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->mesh.num_points(), 14);
  // Corner only: 1 shared node -> 15.
  auto im2 = testutil::blank(4, 4, 4);
  im2.at(1, 1, 1) = 1;
  im2.at(2, 2, 2) = 1;
  auto r2 = pipeline::mesh_label_image(im2, {});
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->mesh.num_points(), 15);
  EXPECT_TRUE(validate::check_conformity(r2->mesh).ok());
}

TEST(BrickMesher, SliceOrderNumbering) {
  auto im = testutil::blank(3, 2, 2);
  for (auto& l : im.labels()) l = 2;
  auto r = pipeline::mesh_label_image(im, {});
  ASSERT_TRUE(r);
  // Node ids increase with z, then y, then x.
  const auto& p = r->mesh.points;
  for (std::int64_t i = 1; i < r->mesh.num_points(); ++i) {
    const double* a = p.data() + 3 * (i - 1);
    const double* b = p.data() + 3 * i;
    const bool increasing =
        a[2] < b[2] || (a[2] == b[2] && (a[1] < b[1] || (a[1] == b[1] && a[0] < b[0])));
    EXPECT_TRUE(increasing) << "node " << i;
  }
}

TEST(BrickGrid, MajorityAndTies) {
  auto im = testutil::blank(4, 2, 2);
  // Brick 0 (x 0..1): 5 voxels of label 3, 3 of label 1 -> 3.
  // Brick 1 (x 2..3): 4 background, 4 label 7 -> tie, tissue wins -> 7.
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j) {
      im.at(0, j, k) = 3;
      im.at(1, j, k) = (j == 0 && k == 0) ? 3 : 1;
      im.at(2, j, k) = 7;
    }
  auto g = voxel::BrickGrid::create(im, {2});
  ASSERT_TRUE(g);
  EXPECT_EQ(g->label(0, 0, 0), 3);
  EXPECT_EQ(g->label(1, 0, 0), 7);
  // Tie between two tissues: smallest label wins.
  auto im2 = testutil::blank(2, 2, 2);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) im2.at(i, j, k) = k == 0 ? 9 : 4;
  auto g2 = voxel::BrickGrid::create(im2, {2});
  ASSERT_TRUE(g2);
  EXPECT_EQ(g2->label(0, 0, 0), 4);
}

TEST(BrickGrid, PartialBricksAreClipped) {
  auto im = testutil::blank(5, 3, 3);
  for (auto& l : im.labels()) l = 1;
  VoxelMeshOptions o;
  o.bricks.e_min = 2;
  auto r = pipeline::mesh_label_image(im, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->report.bricks, 3 * 2 * 2);
  EXPECT_NEAR(r->report.finish.quality.total.volume, 45.0, 1e-9);  // the whole image, no more
}

TEST(BrickMesher, Errors) {
  auto empty = testutil::blank(3, 3, 3);
  auto r = pipeline::mesh_label_image(empty, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kEmptyLabels);
  auto im = testutil::blank(3, 3, 3);
  im.at(1, 1, 1) = 1;
  VoxelMeshOptions o;
  o.bricks.e_min = 0;
  auto bad = pipeline::mesh_label_image(im, o);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.status().code(), ErrorCode::kInvalidArgument);
  // The message names the parameter, not the CLI flag.
  EXPECT_EQ(bad.status().message(), "brick edge e_min must be an integer >= 1 (got 0)");
  EXPECT_FALSE(voxel::parse_element_type("tet4"));
}

TEST(BrickMesher, SameResultWithOneThread) {
  const auto corpus = testutil::corpus();
  const auto& im = corpus[2].image;  // nested spheres
  for (ElementType t : {ElementType::kHex, ElementType::kTet5, ElementType::kTet6}) {
    VoxelMeshOptions o;
    o.element = t;
    o.shift.surface_factor = o.shift.interface_factor = 0.25;
    auto many = pipeline::mesh_label_image(im, o);
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    auto single = pipeline::mesh_label_image(im, o);
    ASSERT_TRUE(many && single);
    EXPECT_EQ(many->mesh.points, single->mesh.points);
    EXPECT_EQ(many->mesh.connectivity, single->mesh.connectivity);
    EXPECT_EQ(many->mesh.labels, single->mesh.labels);
    EXPECT_EQ(many->report.finish.quality.total.volume, single->report.finish.quality.total.volume);
  }
}

TEST(BrickMesher, NodesSitAtVoxelCornersInLps) {
  // The library's meshes are always LPS; other frames are a property of writing.
  auto im = testutil::blank(2, 2, 2, Eigen::Vector3d(1, 1, 1), Eigen::Matrix3d::Identity(),
                            Eigen::Vector3d(10, 20, 30));
  im.at(0, 0, 0) = 1;
  auto lps = pipeline::mesh_label_image(im, VoxelMeshOptions{});
  ASSERT_TRUE(lps);
  // Voxel 0's corner node at continuous index -1/2 = origin - spacing/2.
  EXPECT_DOUBLE_EQ(lps->mesh.points[0], 9.5);
  EXPECT_DOUBLE_EQ(lps->mesh.points[1], 19.5);
  EXPECT_DOUBLE_EQ(lps->mesh.points[2], 29.5);
  EXPECT_TRUE(lps->report.finish.quality.all_valid());
  EXPECT_TRUE(validate::check_centroid_labels(lps->mesh, im).ok());
  EXPECT_TRUE(lps->mesh.point_data.empty());
}

}  // namespace
}  // namespace voxmesh
