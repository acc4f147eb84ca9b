// Node roles from a mesh's labels and boundary (node_constraints.h) on voxel meshes of
// small blocks and of the nested sphere phantom, and the constraints built from them.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "util/synthetic.h"
#include "voxmesh/optimize/node_constraints.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::optimize {
namespace {

mesh::Mesh voxel_mesh(const image::LabelImage& image,
                      voxel::ElementType element = voxel::ElementType::kHex) {
  pipeline::VoxelMeshOptions options;
  options.element = element;
  auto result = pipeline::mesh_label_image(image, options);
  EXPECT_TRUE(result.is_ok()) << result.status().message();
  return std::move(result).value().mesh;
}

// A 4x4x4 block of voxels in a 6x6x6 image: x < 2 label 1, else label 2; with
// `three_labels`, the part x >= 2, y >= 2 is label 3 (a triple line along z).
image::LabelImage block(bool three_labels) {
  auto image = testutil::blank(6, 6, 6);
  for (int k = 1; k <= 4; ++k) {
    for (int j = 1; j <= 4; ++j) {
      for (int i = 1; i <= 4; ++i) {
        Label l = i <= 2 ? 1 : 2;
        if (three_labels && i >= 3 && j >= 3) l = 3;
        image.at(i, j, k) = l;
      }
    }
  }
  return image;
}

TEST(NodeRoles, TwoLabelBlock) {
  for (const auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    const mesh::Mesh m = voxel_mesh(block(false), element);
    ASSERT_EQ(m.num_points(), 125);
    auto c = classify_nodes(m);
    ASSERT_TRUE(c.is_ok()) << c.status().message();
    // 3x3x3 inner nodes, 9 of them on the interface plane; the plane's 16 boundary nodes
    // meet the outside and both labels (a curve); the other 82 boundary nodes one label.
    EXPECT_EQ(c->interior, 18);
    EXPECT_EQ(c->surface, 82 + 9);
    EXPECT_EQ(c->curve, 16);
    EXPECT_EQ(c->corner, 0);
    const std::vector<LabelPair> pairs = {{0, 1}, {0, 2}, {1, 2}};
    EXPECT_EQ(c->pairs, pairs);
    for (Index p = 0; p < m.num_points(); ++p) {
      const double x = m.points[3 * p];
      const bool on_plane = std::abs(x - 2.5) < 1e-9;  // voxel faces at i + 0.5
      if (c->role[p] == NodeRole::kOnCurve) {
        EXPECT_TRUE(on_plane);
        EXPECT_EQ(c->pair_of[p][0], 0);  // (0, 1) and (0, 2): the two of smallest labels
        EXPECT_EQ(c->pair_of[p][1], 1);
      }
      if (c->role[p] == NodeRole::kOnSurface && on_plane) {
        EXPECT_EQ(c->pair_of[p][0], 2);
      }
      if (c->role[p] == NodeRole::kFree) {
        EXPECT_EQ(c->pair_of[p][0], -1);
      }
    }
  }
}

TEST(NodeRoles, ThreeLabelBlockWithATripleLine) {
  const mesh::Mesh m = voxel_mesh(block(true));
  auto c = classify_nodes(m);
  ASSERT_TRUE(c.is_ok()) << c.status().message();
  // Counted by hand (lattice 5x5x5, triple line at lattice x = y = 2): 3 inner triple
  // nodes and 21 boundary ones are curves, the line's 2 ends meet 4 materials.
  EXPECT_EQ(c->interior, 15);
  EXPECT_EQ(c->surface, 84);
  EXPECT_EQ(c->curve, 24);
  EXPECT_EQ(c->corner, 2);
  int inner_triple = 0;
  for (Index p = 0; p < m.num_points(); ++p) {
    const double x = m.points[3 * p], y = m.points[3 * p + 1], z = m.points[3 * p + 2];
    if (std::abs(x - 2.5) < 1e-9 && std::abs(y - 2.5) < 1e-9 && z > 1 && z < 4) {
      EXPECT_EQ(c->role[p], NodeRole::kOnCurve);
      const LabelPair a = c->pairs[c->pair_of[p][0]], b = c->pairs[c->pair_of[p][1]];
      EXPECT_EQ(a, (LabelPair{1, 2}));
      EXPECT_EQ(b, (LabelPair{1, 3}));
      ++inner_triple;
    }
  }
  EXPECT_EQ(inner_triple, 3);
}

// A layer pinched to zero thickness: label 2 between labels 1 and 3 that touch nowhere
// but the node is on both 1|2 and 2|3 (voxels of 1 and 3 diagonally opposite). It is
// not a curve of the three (the two surfaces need not meet): the node is held on 1|2.
TEST(NodeRoles, PinchedLayerNodeIsOnItsFirstSurface) {
  auto image = testutil::blank(4, 4, 4);
  for (int k = 1; k <= 2; ++k) {
    for (int j = 1; j <= 2; ++j) {
      for (int i = 1; i <= 2; ++i) image.at(i, j, k) = 2;
    }
  }
  image.at(1, 1, 1) = 1;
  image.at(2, 2, 2) = 3;
  const mesh::Mesh m = voxel_mesh(image);
  auto c = classify_nodes(m);
  ASSERT_TRUE(c.is_ok());
  int centre = 0;
  for (Index p = 0; p < m.num_points(); ++p) {
    const Eigen::Vector3d x(m.points[3 * p], m.points[3 * p + 1], m.points[3 * p + 2]);
    if ((x - Eigen::Vector3d(1.5, 1.5, 1.5)).norm() < 1e-9) {
      ++centre;  // the centre node: pairs 1|2 and 2|3 only
      EXPECT_EQ(c->role[p], NodeRole::kOnSurface);
      EXPECT_EQ(c->pairs[c->pair_of[p][0]], (LabelPair{1, 2}));
    }
  }
  EXPECT_EQ(centre, 1);
  EXPECT_EQ(c->interior, 0);
  EXPECT_EQ(c->corner, 0);  // no node meets four materials (the centre's are 1, 2, 3)
}

TEST(NodeRoles, SpherePhantomAt8mm) {
  validate::SpherePhantomOptions po;
  po.voxel_mm = 8;
  auto phantom = validate::make_sphere_phantom(po);
  ASSERT_TRUE(phantom.is_ok());
  const mesh::Mesh m = voxel_mesh(phantom.value());
  auto c = classify_nodes(m);
  ASSERT_TRUE(c.is_ok());
  EXPECT_EQ(c->interior + c->surface + c->curve + c->corner, m.num_points());
  EXPECT_GT(c->interior, 0);
  EXPECT_GT(c->surface, 0);
  // Every surface node of a pair lies within a voxel of where the pair can meet: a|b
  // (a < b, a > 0) between the outer radius of a and the inner radius of b, 0|b at or
  // beyond the outer radius of b.
  const auto& r = po.radii;
  for (Index p = 0; p < m.num_points(); ++p) {
    if (c->role[p] != NodeRole::kOnSurface) continue;
    const LabelPair pr = c->pairs[c->pair_of[p][0]];
    const double lo = pr[0] == 0 ? r[pr[1] - 1] : r[pr[0] - 1];
    const double hi = pr[0] == 0 ? r.back() : r[pr[1] - 2];
    const double rho =
        Eigen::Vector3d(m.points[3 * p], m.points[3 * p + 1], m.points[3 * p + 2]).norm();
    const double off = rho < lo ? lo - rho : (rho > hi ? rho - hi : 0.0);
    EXPECT_LE(off, po.voxel_mm) << "node " << p << " pair " << pr[0] << "|" << pr[1];
  }
}

TEST(NodeRoles, NeedsAVolumeMesh) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Index tri[3] = {0, 1, 2};
  m.add_cell(mesh::CellType::kTriangle, tri, 1);
  EXPECT_EQ(classify_nodes(m).status().code(), ErrorCode::kInvalidArgument);
}

TEST(NodeRoles, UnusedNodeIsFixed) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 5, 5, 5};
  const Index tet[4] = {0, 1, 2, 3};
  m.add_cell(mesh::CellType::kTetrahedron, tet, 1);
  auto c = classify_nodes(m);
  ASSERT_TRUE(c.is_ok());
  EXPECT_EQ(c->role[4], NodeRole::kFixed);
  // A lone tet: every node on the 0|1 boundary.
  for (int p = 0; p < 4; ++p) EXPECT_EQ(c->role[p], NodeRole::kOnSurface);
  EXPECT_EQ(c->surface, 4);
  EXPECT_EQ(c->corner, 1);
}

NodeConstraints good_constraints() {
  NodeConstraints c;
  c.role = {NodeRole::kFree, NodeRole::kFixed, NodeRole::kOnSurface, NodeRole::kOnCurve};
  c.surface = {{{-1, -1}}, {{-1, -1}}, {{0, -1}}, {{0, 1}}};
  c.surfaces = {sphere_field(Eigen::Vector3d::Zero(), 1),
                plane_field(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ())};
  c.anchors = {Anchor{0, {1, 2, 3}, 2.0}};
  return c;
}

TEST(NodeConstraintsValidate, OneErrorPerProblem) {
  EXPECT_TRUE(good_constraints().validate(4).is_ok());
  const auto expect_bad = [](const NodeConstraints& c, const char* what) {
    const Status s = c.validate(4);
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << what;
    EXPECT_FALSE(s.message().empty());
  };
  expect_bad(NodeConstraints{}, "sizes");
  {
    auto c = good_constraints();
    c.surface.pop_back();
    expect_bad(c, "surface size");
  }
  {
    auto c = good_constraints();
    c.surface[2][0] = 2;
    expect_bad(c, "surface index out of range");
  }
  {
    auto c = good_constraints();
    c.surface[2][0] = -1;
    expect_bad(c, "surface missing");
  }
  {
    auto c = good_constraints();
    c.surface[3][1] = -1;
    expect_bad(c, "curve's second surface missing");
  }
  {
    auto c = good_constraints();
    c.surface[3] = {1, 1};
    expect_bad(c, "curve on one surface twice");
  }
  {
    auto c = good_constraints();
    c.surfaces[1] = nullptr;
    expect_bad(c, "null surface");
  }
  {
    auto c = good_constraints();
    c.anchors.push_back(Anchor{4, {0, 0, 0}, 1});
    expect_bad(c, "anchor node out of range");
  }
  {
    auto c = good_constraints();
    c.anchors.push_back(Anchor{0, {0, 0, 0}, 1});
    expect_bad(c, "anchor repeated");
  }
  {
    auto c = good_constraints();
    c.anchors[0].weight = 0;
    expect_bad(c, "zero weight");
  }
  {
    auto c = good_constraints();
    c.anchors[0].weight = std::nan("");
    expect_bad(c, "NaN weight");
  }
  EXPECT_EQ(good_constraints().validate(5).code(), ErrorCode::kInvalidArgument);
}

TEST(NodeConstraintsBuild, FixBoundaryAndSurfaces) {
  const mesh::Mesh m = voxel_mesh(block(true));
  auto c = classify_nodes(m);
  ASSERT_TRUE(c.is_ok());
  const NodeConstraints fixed = fix_boundary_constraints(c.value());
  ASSERT_TRUE(fixed.validate(m.num_points()).is_ok());
  std::int64_t free = 0;
  for (Index p = 0; p < m.num_points(); ++p) {
    EXPECT_EQ(fixed.role[p] == NodeRole::kFree, c->role[p] == NodeRole::kFree);
    free += fixed.role[p] == NodeRole::kFree;
  }
  EXPECT_EQ(free, c->interior);

  // One field per pair, the pair 1|3 left without one: its nodes are fixed, and so are
  // the curve nodes that need it.
  std::vector<std::shared_ptr<const SurfaceField>> fields;
  int pair_13 = -1;
  for (std::size_t i = 0; i < c->pairs.size(); ++i) {
    const bool is_13 = c->pairs[i] == LabelPair{1, 3};
    if (is_13) pair_13 = static_cast<int>(i);
    fields.push_back(is_13 ? nullptr
                           : plane_field(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()));
  }
  ASSERT_GE(pair_13, 0);
  auto held = surface_constraints(c.value(), fields);
  ASSERT_TRUE(held.is_ok()) << held.status().message();
  ASSERT_TRUE(held->validate(m.num_points()).is_ok());
  EXPECT_EQ(held->surfaces.size(), c->pairs.size() - 1);
  for (Index p = 0; p < m.num_points(); ++p) {
    const auto& pp = c->pair_of[p];
    const bool uses_13 = pp[0] == pair_13 || pp[1] == pair_13;
    switch (c->role[p]) {
      case NodeRole::kFree:
        EXPECT_EQ(held->role[p], NodeRole::kFree);
        break;
      case NodeRole::kFixed:
        EXPECT_EQ(held->role[p], NodeRole::kFixed);
        break;
      case NodeRole::kOnSurface:
        EXPECT_EQ(held->role[p], uses_13 ? NodeRole::kFixed : NodeRole::kOnSurface);
        break;
      case NodeRole::kOnCurve:
        EXPECT_EQ(held->role[p], uses_13 ? NodeRole::kFixed : NodeRole::kOnCurve);
        break;
    }
  }
  fields.pop_back();
  EXPECT_EQ(surface_constraints(c.value(), fields).status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::optimize

namespace voxmesh::optimize {
namespace {

// The role counts on the phantom's voxel meshes (node_constraints.h, the pinched-layer
// rule): test_optimize --gtest_also_run_disabled_tests --gtest_filter='*MeasureRoles*'
TEST(NodeRoles, DISABLED_MeasureRolesOnThePhantoms) {
  for (const double voxel : {1.0, 2.0, 4.0}) {
    validate::SpherePhantomOptions po;
    po.voxel_mm = voxel;
    auto phantom = validate::make_sphere_phantom(po);
    ASSERT_TRUE(phantom.is_ok());
    for (const auto element : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
      if (voxel < 2 && element != voxel::ElementType::kHex) continue;
      const mesh::Mesh m = voxel_mesh(phantom.value(), element);
      const auto start = std::chrono::steady_clock::now();
      const std::clock_t cpu_start = std::clock();
      auto c = classify_nodes(m);
      const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ASSERT_TRUE(c.is_ok());
      std::printf("voxel %.0f: %lld cells classified in %.2f s (%.2f s of CPU)\n", voxel,
                  static_cast<long long>(m.num_cells()), seconds, cpu);
      std::printf(
          "voxel %.0f %s: %lld nodes, interior %lld surface %lld curve %lld corner %lld,"
          " pairs",
          voxel, element == voxel::ElementType::kHex ? "hex" : "tet5",
          static_cast<long long>(m.num_points()), static_cast<long long>(c->interior),
          static_cast<long long>(c->surface), static_cast<long long>(c->curve),
          static_cast<long long>(c->corner));
      for (const auto& p : c->pairs) std::printf(" %d|%d", p[0], p[1]);
      std::printf("\n");
    }
  }
}

}  // namespace
}  // namespace voxmesh::optimize
