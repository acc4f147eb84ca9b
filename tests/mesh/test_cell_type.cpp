// The per-type table every generic algorithm asks: covering tets, outward faces, edges,
// corner frames and file-format facts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::mesh {
namespace {

using P = std::array<double, 3>;

// Reference cells in VTK order and their volumes (areas for surface cells).
struct Reference {
  CellType type;
  std::vector<P> points;
  double volume;
};

std::vector<Reference> references() {
  return {
      {CellType::kTriangle, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 0.5},
      {CellType::kQuad, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, 1.0},
      {CellType::kTetrahedron, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 1.0 / 6},
      {CellType::kHexahedron,
       {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
       1.0},
      // VTK's winding: (p1 - p0) x (p2 - p0) points away from the top triangle.
      {CellType::kWedge, {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}}, 0.5},
      {CellType::kPyramid, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}}, 1.0 / 3},
  };
}

P sub(const P& a, const P& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P cross(const P& a, const P& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const P& a, const P& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

TEST(CellTables, EveryTypeHasAnEntryFoundByItsId) {
  ASSERT_EQ(kNumCellTypes, static_cast<int>(references().size()));
  for (int i = 0; i < kNumCellTypes; ++i) {
    const CellTypeInfo& info = kCellTypes[i];
    EXPECT_EQ(cell_type_slot(info.type), i);
    EXPECT_EQ(&cell_info(info.type), &info);
    EXPECT_EQ(info.vtk_id, static_cast<int>(info.type));
    EXPECT_TRUE(is_known_cell_type(info.vtk_id));
    EXPECT_LE(info.num_nodes, kMaxCellNodes);
  }
  EXPECT_FALSE(is_known_cell_type(0));
  EXPECT_FALSE(is_known_cell_type(11));
  EXPECT_FALSE(is_known_cell_type(-3));
  EXPECT_FALSE(is_known_cell_type(99));
  static_assert(num_cell_nodes(CellType::kHexahedron) == 8);
  static_assert(cell_dimension(CellType::kQuad) == 2);
}

TEST(CellTables, CoveringSimplicesArePositiveAndFillTheCell) {
  for (const auto& r : references()) {
    const CellTypeInfo& info = cell_info(r.type);
    double total = 0;
    for (int t = 0; t < info.num_tets; ++t) {
      const int* k = info.tets[t];
      if (info.dimension == 3) {
        const double v =
            dot(sub(r.points[k[1]], r.points[k[0]]),
                cross(sub(r.points[k[2]], r.points[k[0]]), sub(r.points[k[3]], r.points[k[0]])));
        EXPECT_GT(v, 0) << info.name << " tet " << t;
        total += v / 6;
      } else {
        // Triangles of a surface cell wind like the cell (+z for the references).
        const P n = cross(sub(r.points[k[1]], r.points[k[0]]), sub(r.points[k[2]], r.points[k[0]]));
        EXPECT_GT(n[2], 0) << info.name << " triangle " << t;
        total += n[2] / 2;
      }
    }
    EXPECT_NEAR(total, r.volume, 1e-12) << info.name;
  }
}

TEST(CellTables, FacesPointOutwardAndCoverEveryEdgeTwice) {
  for (const auto& r : references()) {
    const CellTypeInfo& info = cell_info(r.type);
    if (info.dimension != 3) {
      EXPECT_EQ(info.num_faces, 0) << info.name;
      continue;
    }
    P centre{0, 0, 0};
    for (const auto& p : r.points)
      for (int d = 0; d < 3; ++d) centre[d] += p[d] / r.points.size();
    std::set<std::pair<int, int>> directed;
    for (int f = 0; f < info.num_faces; ++f) {
      const LocalFace& lf = info.faces[f];
      const int* n = lf.nodes;
      const P normal =
          cross(sub(r.points[n[1]], r.points[n[0]]), sub(r.points[n[2]], r.points[n[0]]));
      EXPECT_GT(dot(normal, sub(r.points[n[0]], centre)), 0) << info.name << " face " << f;
      for (int i = 0; i < lf.size; ++i) {
        EXPECT_TRUE(directed.insert({n[i], n[(i + 1) % lf.size]}).second) << info.name;
      }
      for (int i = lf.size; i < 4; ++i) EXPECT_EQ(n[i], -1);
    }
    // A closed, consistently oriented boundary: every edge once in each direction, and
    // those are exactly the table's edges.
    std::set<std::pair<int, int>> edges;
    for (int e = 0; e < info.num_edges; ++e) {
      edges.insert(std::minmax(info.edges[e][0], info.edges[e][1]));
    }
    EXPECT_EQ(static_cast<int>(edges.size()), info.num_edges) << info.name;
    for (const auto& [a, b] : directed) {
      EXPECT_TRUE(directed.count({b, a})) << info.name << " edge " << a << "-" << b;
      EXPECT_TRUE(edges.count(std::minmax(a, b))) << info.name << " edge " << a << "-" << b;
    }
    EXPECT_EQ(directed.size(), 2 * edges.size()) << info.name;
  }
}

TEST(CellTables, CornerFramesAreRightHandedEdges) {
  for (const auto& r : references()) {
    const CellTypeInfo& info = cell_info(r.type);
    std::set<std::pair<int, int>> edges;
    for (int e = 0; e < info.num_edges; ++e) {
      edges.insert(std::minmax(info.edges[e][0], info.edges[e][1]));
    }
    for (int k = 0; k < info.num_corner_frames; ++k) {
      const int* f = info.corner_frames[k];
      const P o = r.points[f[0]];
      EXPECT_GT(dot(sub(r.points[f[1]], o), cross(sub(r.points[f[2]], o), sub(r.points[f[3]], o))),
                0)
          << info.name << " corner " << f[0];
      for (int i = 1; i < 4; ++i) EXPECT_TRUE(edges.count(std::minmax(f[0], f[i]))) << info.name;
    }
  }
}

TEST(CellTables, FeOrderIsAPermutation) {
  for (const auto& info : kCellTypes) {
    std::set<int> seen(info.fe_order, info.fe_order + info.num_nodes);
    EXPECT_EQ(static_cast<int>(seen.size()), info.num_nodes) << info.name;
    EXPECT_EQ(*seen.begin(), 0);
    EXPECT_EQ(*seen.rbegin(), info.num_nodes - 1);
  }
}

}  // namespace
}  // namespace voxmesh::mesh

namespace voxmesh::mesh {
namespace {

// The Abaqus manual's face definitions (1-based, in Abaqus node order) against the
// table's local faces mapped through fe_order: each local face names the Abaqus face with
// the same nodes, every Abaqus face once.
TEST(CellTables, AbaqusFaceIdsMatchTheManualsFaceNodes) {
  struct Manual {
    CellType type;
    std::vector<std::set<int>> faces;  // S1, S2, ...
  };
  const std::vector<Manual> manual = {
      {CellType::kTetrahedron, {{1, 2, 3}, {1, 4, 2}, {2, 4, 3}, {3, 4, 1}}},
      {CellType::kHexahedron,
       {{1, 2, 3, 4}, {5, 8, 7, 6}, {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 8, 4}, {4, 8, 5, 1}}},
      {CellType::kWedge, {{1, 2, 3}, {4, 6, 5}, {1, 4, 5, 2}, {2, 5, 6, 3}, {3, 6, 4, 1}}},
      {CellType::kPyramid, {{1, 2, 3, 4}, {1, 5, 2}, {2, 5, 3}, {3, 5, 4}, {4, 5, 1}}},
  };
  for (const Manual& m : manual) {
    const CellTypeInfo& info = cell_info(m.type);
    ASSERT_EQ(info.num_faces, static_cast<int>(m.faces.size())) << info.name;
    // Abaqus node (1-based) of each VTK local node.
    int abaqus_node[kMaxCellNodes] = {};
    for (int j = 0; j < info.num_nodes; ++j) abaqus_node[info.fe_order[j]] = j + 1;
    std::set<int> used;
    for (int f = 0; f < info.num_faces; ++f) {
      std::set<int> nodes;
      for (int i = 0; i < info.faces[f].size; ++i)
        nodes.insert(abaqus_node[info.faces[f].nodes[i]]);
      const int id = info.abaqus_faces[f];
      ASSERT_GE(id, 1) << info.name << " face " << f;
      ASSERT_LE(id, info.num_faces);
      EXPECT_EQ(nodes, m.faces[static_cast<std::size_t>(id - 1)]) << info.name << " face " << f;
      used.insert(id);
    }
    EXPECT_EQ(static_cast<int>(used.size()), info.num_faces) << info.name;
  }
  EXPECT_EQ(cell_info(CellType::kTriangle).abaqus_faces[0], 0);
}

}  // namespace
}  // namespace voxmesh::mesh
