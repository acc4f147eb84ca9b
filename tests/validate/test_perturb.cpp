// Tangled test meshes: only interior nodes move, within the bound, the same for a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/perturb.h"

namespace voxmesh {
namespace {

using mesh::CellType;
using mesh::Mesh;

// An n^3 block of cubes of edge h, x fastest; cells with i < split get label 1, the
// others label 2 (split > n: one label).
Mesh hex_block(int n, double h, int split) {
  Mesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.points.insert(m.points.end(), {i * h, j * h, k * h});
  auto node = [n](int i, int j, int k) { return Index(i + (n + 1) * (j + (n + 1) * k)); };
  m.set_uniform(CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Index v[8] = {node(i, j, k),
                            node(i + 1, j, k),
                            node(i + 1, j + 1, k),
                            node(i, j + 1, k),
                            node(i, j, k + 1),
                            node(i + 1, j, k + 1),
                            node(i + 1, j + 1, k + 1),
                            node(i, j + 1, k + 1)};
        m.add_cell(CellType::kHexahedron, v, i < split ? 1 : 2);
      }
  return m;
}

// Nodes on a boundary or interface face.
std::vector<char> on_surface(const Mesh& m) {
  const auto inc = mesh::node_cells(m);
  const auto faces = mesh::build_faces(m, inc, mesh::FaceSelection::kBoundaryAndInterface);
  std::vector<char> s(static_cast<std::size_t>(m.num_points()), 0);
  for (const auto& f : faces.faces)
    for (Index v : mesh::face_nodes(m, f))
      if (v >= 0) s[v] = 1;
  return s;
}

TEST(Perturb, BoundaryAndInterfaceNodesStayPut) {
  Mesh m = hex_block(6, 1.0, 3);
  const Mesh before = m;
  validate::PerturbOptions o;
  o.fraction = 0.7;
  auto r = validate::perturb_interior_nodes(m, o);
  ASSERT_TRUE(r) << r.status().message();
  const auto surface = on_surface(before);
  std::int64_t interior = 0;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (!surface[p]) {
      ++interior;
      continue;
    }
    for (int d = 0; d < 3; ++d) EXPECT_EQ(m.points[3 * p + d], before.points[3 * p + d]) << p;
  }
  // 5^3 inner lattice nodes, minus the 5^2 on the interface plane i = 3.
  EXPECT_EQ(interior, 125 - 25);
  EXPECT_EQ(r->movable, interior);
  EXPECT_EQ(r->moved, interior);
  EXPECT_EQ(m.connectivity, before.connectivity);
  EXPECT_EQ(m.labels, before.labels);
}

TEST(Perturb, DisplacementWithinFractionOfLocalEdge) {
  const double h = 2.5;
  Mesh m = hex_block(5, h, 99);
  const Mesh before = m;
  validate::PerturbOptions o;
  o.fraction = 0.4;
  o.seed = 7;
  auto r = validate::perturb_interior_nodes(m, o);
  ASSERT_TRUE(r);
  double largest = 0;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    double d2 = 0;
    for (int d = 0; d < 3; ++d) d2 += std::pow(m.points[3 * p + d] - before.points[3 * p + d], 2);
    largest = std::max(largest, std::sqrt(d2));
  }
  EXPECT_LE(largest, 0.4 * h + 1e-12);  // every edge of the block is h long
  EXPECT_GT(largest, 0.2 * h);          // and the ball is filled, not a thin shell
  EXPECT_NEAR(r->max_displacement_mm, largest, 1e-12);
  EXPECT_LE(r->max_relative, 0.4);
}

TEST(Perturb, SameSeedSameMeshOtherSeedOther) {
  Mesh a = hex_block(5, 1.0, 99), b = a, c = a;
  validate::PerturbOptions o;
  o.fraction = 0.5;
  o.seed = 42;
  ASSERT_TRUE(validate::perturb_interior_nodes(a, o));
  ASSERT_TRUE(validate::perturb_interior_nodes(b, o));
  o.seed = 43;
  ASSERT_TRUE(validate::perturb_interior_nodes(c, o));
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
}

TEST(Perturb, SevenTenthsTanglesAtLeastFivePercentOfAHexBlock) {
  Mesh m = hex_block(12, 1.0, 99);
  validate::PerturbOptions o;
  o.fraction = 0.7;
  auto r = validate::perturb_interior_nodes(m, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->inverted_before, 0);
  const auto invalid = quality::find_invalid_cells(m);
  EXPECT_EQ(r->inverted_after, static_cast<std::int64_t>(invalid.size()));
  EXPECT_GE(static_cast<double>(invalid.size()), 0.05 * m.num_cells());
}

TEST(Perturb, NodeFractionMovesAboutThatShare) {
  Mesh m = hex_block(12, 1.0, 99);
  const Mesh before = m;
  validate::PerturbOptions o;
  o.fraction = 0.7;
  o.node_fraction = 0.1;
  auto r = validate::perturb_interior_nodes(m, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->movable, 11 * 11 * 11);
  EXPECT_GT(r->moved, 0.05 * r->movable);
  EXPECT_LT(r->moved, 0.15 * r->movable);
  std::int64_t changed = 0;
  for (std::int64_t p = 0; p < m.num_points(); ++p)
    changed += m.points[3 * p] != before.points[3 * p];
  EXPECT_EQ(changed, r->moved);
}

TEST(Perturb, RefusesBadOptionsAndSurfaceMeshes) {
  Mesh m = hex_block(2, 1.0, 99);
  const Mesh before = m;
  validate::PerturbOptions o;
  o.fraction = -0.1;
  EXPECT_EQ(validate::perturb_interior_nodes(m, o).status().code(), ErrorCode::kInvalidArgument);
  o.fraction = 0.5;
  o.node_fraction = 0;
  EXPECT_EQ(validate::perturb_interior_nodes(m, o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(m.points, before.points);
  Mesh tri;
  tri.points = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Index v[3] = {0, 1, 2};
  tri.add_cell(CellType::kTriangle, v, 1);
  EXPECT_EQ(validate::perturb_interior_nodes(tri, {}).status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh
