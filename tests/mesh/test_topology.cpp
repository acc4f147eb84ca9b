#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <map>
#include <set>

#include "grid.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::mesh {
namespace {

using testing::cube_grid;

std::array<double, 3> centroid(const Mesh& m, const std::array<Index, 4>& f, int n) {
  std::array<double, 3> c{0, 0, 0};
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) c[d] += m.point(f[i])[d] / n;
  return c;
}

std::array<double, 3> newell_normal(const Mesh& m, const std::array<Index, 4>& f, int n) {
  std::array<double, 3> nrm{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const double *a = m.point(f[i]), *b = m.point(f[(i + 1) % n]);
    nrm[0] += (a[1] - b[1]) * (a[2] + b[2]);
    nrm[1] += (a[2] - b[2]) * (a[0] + b[0]);
    nrm[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  return nrm;
}

TEST(Topology, IncidenceListsEveryCellOfEveryNodeAscending) {
  const Mesh m = cube_grid(3, /*kuhn=*/true);
  const NodeCells inc = node_cells(m);
  ASSERT_EQ(inc.start.size(), static_cast<std::size_t>(m.num_points()) + 1);
  EXPECT_EQ(inc.start.back(), 4 * m.num_cells());
  std::multiset<std::pair<Index, Index>> expected, got;
  for (std::int64_t c = 0; c < m.num_cells(); ++c)
    for (int i = 0; i < 4; ++i) expected.insert({m.cell_nodes(c)[i], static_cast<Index>(c)});
  for (Index p = 0; p < m.num_points(); ++p) {
    EXPECT_TRUE(std::is_sorted(inc.begin(p), inc.end(p)));
    for (const Index* c = inc.begin(p); c != inc.end(p); ++c) got.insert({p, *c});
  }
  EXPECT_EQ(got, expected);
}

TEST(Topology, HexGridFacesCountsAndOrientation) {
  const int n = 4;
  const Mesh m = cube_grid(n);
  const NodeCells inc = node_cells(m);
  const FaceTable t = build_faces(m, inc, FaceSelection::kAll);
  EXPECT_EQ(t.num_faces, 3 * n * n * (n + 1));
  EXPECT_EQ(t.num_boundary, 6 * n * n);
  EXPECT_EQ(t.num_interface, n * n);  // the plane x = n/2 between labels 1 and 2
  EXPECT_EQ(t.misoriented, 0);
  EXPECT_EQ(t.overshared, 0);
  EXPECT_EQ(static_cast<std::int64_t>(t.faces.size()), t.num_faces);
  const double mid = n / 2.0;
  for (const Face& f : t.faces) {
    const auto nodes = face_nodes(m, f);
    ASSERT_EQ(face_size(m, f), 4);
    const auto c = centroid(m, nodes, 4);
    const auto nrm = newell_normal(m, nodes, 4);
    if (f.boundary()) {
      // Outward: the normal points away from the grid centre.
      double s = 0;
      for (int d = 0; d < 3; ++d) s += nrm[d] * (c[d] - mid);
      EXPECT_GT(s, 0);
    } else {
      EXPECT_NE(f.cell[0], f.cell[1]);
      // Outward from cell[0] means into cell[1]: the reverse winding flips the normal.
      const auto back = newell_normal(m, face_nodes(m, f, 1), 4);
      for (int d = 0; d < 3; ++d) EXPECT_DOUBLE_EQ(back[d], -nrm[d]);
    }
  }
}

TEST(Topology, SelectionsKeepTheirSubsetInOrder) {
  const Mesh m = cube_grid(4, /*kuhn=*/true);
  const NodeCells inc = node_cells(m);
  const FaceTable all = build_faces(m, inc, FaceSelection::kAll);
  const FaceTable boundary = build_faces(m, inc, FaceSelection::kBoundary);
  const FaceTable both = build_faces(m, inc, FaceSelection::kBoundaryAndInterface);
  std::vector<std::pair<Index, int>> want_b, want_bi, got_b, got_bi;
  for (const Face& f : all.faces) {
    const bool interface = !f.boundary() && m.labels[f.cell[0]] != m.labels[f.cell[1]];
    if (f.boundary()) want_b.push_back({f.cell[0], f.local[0]});
    if (f.boundary() || interface) want_bi.push_back({f.cell[0], f.local[0]});
  }
  for (const Face& f : boundary.faces) got_b.push_back({f.cell[0], f.local[0]});
  for (const Face& f : both.faces) got_bi.push_back({f.cell[0], f.local[0]});
  EXPECT_EQ(got_b, want_b);
  EXPECT_EQ(got_bi, want_bi);
  EXPECT_EQ(boundary.num_faces, all.num_faces);
  EXPECT_EQ(static_cast<std::int64_t>(want_b.size()), 2 * 6 * 16);  // 2 triangles per square
  EXPECT_EQ(all.num_interface, 2 * 16);
}

TEST(Topology, SameResultForAnyThreadCount) {
  const Mesh m = cube_grid(9, /*kuhn=*/true);
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const NodeCells inc = node_cells(m);
    const FaceTable t = build_faces(m, inc);
    std::vector<std::array<Index, 3>> out;
    for (const Face& f : t.faces) out.push_back({f.cell[0], f.cell[1], f.local[0]});
    return std::make_pair(inc.cells, out);
  };
  EXPECT_EQ(run(1), run(2));
  EXPECT_EQ(run(1), run(4));
}

TEST(Topology, DetectsOversharedMisorientedAndDegenerate) {
  Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1};
  m.set_uniform(CellType::kTetrahedron);
  const Index a[4] = {0, 1, 2, 3};
  const Index b[4] = {0, 2, 1, 4};  // shares face 0 1 2 with opposite orientation
  const Index c[4] = {0, 1, 2, 5};  // the same face a third time
  const Index d[4] = {0, 1, 1, 3};  // repeats a node
  m.add_cell(CellType::kTetrahedron, a, 1);
  m.add_cell(CellType::kTetrahedron, b, 1);
  {
    const FaceTable t = build_faces(m, node_cells(m));
    EXPECT_EQ(t.misoriented, 0);
    EXPECT_EQ(t.overshared, 0);
    EXPECT_EQ(t.num_faces, 7);
  }
  Mesh flipped = m;
  std::swap(flipped.connectivity[5], flipped.connectivity[6]);  // b becomes 0 1 2 4
  EXPECT_EQ(build_faces(flipped, node_cells(flipped)).misoriented, 1);
  m.add_cell(CellType::kTetrahedron, c, 1);
  m.add_cell(CellType::kTetrahedron, d, 1);
  const FaceTable t = build_faces(m, node_cells(m));
  EXPECT_EQ(t.overshared, 1);
  EXPECT_EQ(t.degenerate_cells, 1);
}

TEST(Topology, EdgesAndNodeGraphOfAHexGrid) {
  const int n = 3, l = n + 1;
  const Mesh m = cube_grid(n);
  const NodeCells inc = node_cells(m);
  const auto edges = unique_edges(m, inc);
  EXPECT_EQ(static_cast<int>(edges.size()), 3 * n * l * l);
  EXPECT_TRUE(std::is_sorted(edges.begin(), edges.end()));
  for (const auto& e : edges) EXPECT_LT(e[0], e[1]);
  const Graph g = node_graph(m, inc);
  EXPECT_EQ(g.num_vertices(), m.num_points());
  EXPECT_EQ(static_cast<std::size_t>(g.start.back()), 2 * edges.size());
  EXPECT_EQ(g.degree(0), 3);                      // a corner
  EXPECT_EQ(g.degree(1 + l * (1 + l * 1)), 6);    // an interior node
  for (Index v = 0; v < g.num_vertices(); ++v) {  // symmetric
    for (auto k = g.start[v]; k < g.start[v + 1]; ++k) {
      const Index w = g.adjacency[k];
      EXPECT_TRUE(std::binary_search(g.adjacency.begin() + g.start[w],
                                     g.adjacency.begin() + g.start[w + 1], v));
    }
  }
}

TEST(Topology, DualGraphJoinsCellsAcrossInteriorFaces) {
  const int n = 3;
  const Mesh m = cube_grid(n);
  const FaceTable t = build_faces(m, node_cells(m));
  const Graph g = dual_graph(m, t);
  EXPECT_EQ(g.num_vertices(), m.num_cells());
  EXPECT_EQ(g.start.back(), 2 * (t.num_faces - t.num_boundary));
  EXPECT_EQ(g.degree(0), 3);                // corner hex
  EXPECT_EQ(g.degree(1 + n * (1 + n)), 6);  // centre hex
}

TEST(Topology, MixedHexTetMeshesShareTriangleAndQuadFacesCorrectly) {
  // A hex and, glued to its top, a pyramid: the quad is shared, the rest is boundary.
  Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 0.5, 0.5, 2};
  const Index hex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  const Index pyr[5] = {4, 5, 6, 7, 8};
  m.add_cell(CellType::kHexahedron, hex, 1);
  m.add_cell(CellType::kPyramid, pyr, 2);
  const FaceTable t = build_faces(m, node_cells(m));
  EXPECT_EQ(t.num_faces, 6 + 5 - 1);
  EXPECT_EQ(t.num_boundary, 5 + 4);
  EXPECT_EQ(t.num_interface, 1);
  EXPECT_EQ(t.misoriented, 0);
}

}  // namespace
}  // namespace voxmesh::mesh
