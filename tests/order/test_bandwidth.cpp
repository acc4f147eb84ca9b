// Bandwidth of the node numbering on small hand-made meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "voxmesh/order/bandwidth.h"

namespace voxmesh::order {
namespace {

using mesh::CellType;
using mesh::Mesh;

void add(Mesh& m, CellType t, std::vector<Index> nodes, Label label = 1) {
  ASSERT_EQ(static_cast<int>(nodes.size()), mesh::num_cell_nodes(t));
  m.add_cell(t, nodes.data(), label);
}

// max over cells of (max id - min id + 1), written out without TBB.
std::int64_t serial_bandwidth(const Mesh& m) {
  std::int64_t best = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    const auto [lo, hi] = std::minmax_element(v, v + m.cell_size(c));
    best = std::max<std::int64_t>(best, std::int64_t{*hi} - *lo + 1);
  }
  return best;
}

TEST(Bandwidth, EmptyMeshIsZero) {
  Mesh m;
  EXPECT_EQ(bandwidth(m), 0);
  m.set_uniform(CellType::kTetrahedron);
  EXPECT_EQ(bandwidth(m), 0);
}

TEST(Bandwidth, OneTet) {
  Mesh m;
  add(m, CellType::kTetrahedron, {0, 1, 2, 3});
  EXPECT_EQ(bandwidth(m), 4);
  Mesh shuffled;  // local order does not matter, only the id span
  add(shuffled, CellType::kTetrahedron, {9, 5, 7, 6});
  EXPECT_EQ(bandwidth(shuffled), 5);
}

TEST(Bandwidth, IsTheWorstCell) {
  // Two tets sharing face 1-2-3: 0 1 2 3 and 1 2 3 4 -> 4; a third far-away tet
  // 3 4 5 11 spans 9 ids.
  Mesh m;
  add(m, CellType::kTetrahedron, {0, 1, 2, 3});
  add(m, CellType::kTetrahedron, {1, 2, 3, 4});
  EXPECT_EQ(bandwidth(m), 4);
  add(m, CellType::kTetrahedron, {3, 4, 5, 11});
  EXPECT_EQ(bandwidth(m), 9);
}

TEST(Bandwidth, TwoHexesNumberedSliceBySlice) {
  // A 3 x 2 x 2 node lattice, x fastest (node = i + 3 j + 6 k), two hexes along x:
  // each hex spans from its corner (i, 0, 0) to (i + 1, 1, 1), 3 + 6 + 1 + 1 = 11 ids,
  // i.e. about one lattice slice, as the README says of vgrid's numbering.
  auto id = [](int i, int j, int k) { return static_cast<Index>(i + 3 * j + 6 * k); };
  Mesh m;
  for (int i = 0; i < 2; ++i) {
    add(m, CellType::kHexahedron,
        {id(i, 0, 0), id(i + 1, 0, 0), id(i + 1, 1, 0), id(i, 1, 0), id(i, 0, 1), id(i + 1, 0, 1),
         id(i + 1, 1, 1), id(i, 1, 1)});
  }
  EXPECT_EQ(bandwidth(m), 11);
  // Numbering z fastest instead (node = k + 2 j + 4 i) halves the span along x:
  // 4 + 2 + 1 + 1 = 8.
  auto zid = [](int i, int j, int k) { return static_cast<Index>(k + 2 * j + 4 * i); };
  Mesh z;
  for (int i = 0; i < 2; ++i) {
    add(z, CellType::kHexahedron,
        {zid(i, 0, 0), zid(i + 1, 0, 0), zid(i + 1, 1, 0), zid(i, 1, 0), zid(i, 0, 1),
         zid(i + 1, 0, 1), zid(i + 1, 1, 1), zid(i, 1, 1)});
  }
  EXPECT_EQ(bandwidth(z), 8);
}

TEST(Bandwidth, MixedCellTypes) {
  Mesh m;
  add(m, CellType::kHexahedron, {0, 1, 2, 3, 4, 5, 6, 7});
  add(m, CellType::kWedge, {4, 5, 6, 8, 9, 10});
  add(m, CellType::kPyramid, {8, 9, 10, 11, 20});
  add(m, CellType::kTetrahedron, {10, 11, 12, 13});
  ASSERT_FALSE(m.uniform_type.has_value());  // stored with types and offsets
  EXPECT_EQ(bandwidth(m), 13);               // the pyramid: 8..20
}

TEST(Bandwidth, ReversingTheNumberingKeepsIt) {
  Mesh m;
  add(m, CellType::kTetrahedron, {0, 2, 5, 6});
  add(m, CellType::kTetrahedron, {5, 6, 7, 12});
  add(m, CellType::kHexahedron, {1, 2, 3, 4, 8, 9, 10, 11});
  const std::int64_t b = bandwidth(m);
  EXPECT_EQ(b, 11);
  const Index max_id = *std::max_element(m.connectivity.begin(), m.connectivity.end());
  for (Index& v : m.connectivity) v = max_id - v;
  EXPECT_EQ(bandwidth(m), b);
}

TEST(Bandwidth, ExtremeIdsDoNotOverflow) {
  // The difference is taken in 64 bits: a span of the whole Index range is exact.
  Mesh m;
  add(m, CellType::kTetrahedron, {0, 1, 2, static_cast<Index>(kMaxIndex)});
  EXPECT_EQ(bandwidth(m), kMaxIndex + 1);
}

TEST(Bandwidth, ManyCellsMatchTheSerialDefinition) {
  // Enough cells for the parallel reduction to split the range; the worst cell sits
  // in the middle, away from any chunk boundary a serial scan would favour.
  Mesh m;
  m.set_uniform(CellType::kTetrahedron);
  const int n = 200000;
  for (int c = 0; c < n; ++c) {
    const Index b = c;
    const Index span = (c % 97 == 0) ? 40 : 3 + c % 5;
    add(m, CellType::kTetrahedron, {b + 1, b, b + span, b + 2});
  }
  const Index base = n / 2 + 13;
  add(m, CellType::kTetrahedron, {base, base + 1, base + 2, base + 5000});
  for (int c = 0; c < 1000; ++c) add(m, CellType::kTetrahedron, {c, c + 1, c + 2, c + 3});
  ASSERT_TRUE(m.uniform_type.has_value());
  EXPECT_EQ(serial_bandwidth(m), 5001);
  EXPECT_EQ(bandwidth(m), 5001);
}

}  // namespace
}  // namespace voxmesh::order
