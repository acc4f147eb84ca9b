#include <gtest/gtest.h>

#include <numeric>

#include "grid.h"
#include "voxmesh/mesh/operations.h"

namespace voxmesh::mesh {
namespace {

using testing::cube_grid;

// A grid with one attribute of each kind on nodes and cells, values that identify their
// entity: node p carries its coordinates (vector) and p (int); cell c carries c.
Mesh attributed_grid() {
  Mesh m = cube_grid(3, /*kuhn=*/true);
  std::vector<double> xyz(m.points);
  std::vector<std::int32_t> ids(static_cast<std::size_t>(m.num_points()));
  std::iota(ids.begin(), ids.end(), 0);
  m.point_data.set(Attribute::float64("xyz", 3, xyz));
  m.point_data.set(Attribute::int32("id", 1, ids));
  std::vector<double> cid(static_cast<std::size_t>(m.num_cells()));
  std::iota(cid.begin(), cid.end(), 0.0);
  m.cell_data.set(Attribute::float64("cell_id", 1, cid));
  return m;
}

TEST(Attributes, SetReplacesFindAndRemove) {
  AttributeSet s;
  s.set(Attribute::float64("a", 1, {1, 2}));
  s.set(Attribute::int32("b", 2, {1, 2, 3, 4}));
  s.set(Attribute::float64("a", 1, {5, 6}));
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.find("a")->real, (std::vector<double>{5, 6}));
  EXPECT_EQ(s.find("b")->count(), 2);
  EXPECT_EQ(s.find("c"), nullptr);
  EXPECT_TRUE(s.remove("a"));
  EXPECT_FALSE(s.remove("a"));
  EXPECT_EQ(s.size(), 1u);
}

TEST(Invariants, AcceptAConsistentMeshAndNameEachViolation) {
  Mesh m = attributed_grid();
  EXPECT_TRUE(m.check_invariants().is_ok());
  {
    Mesh bad = m;
    bad.point_data.find("xyz")->real.pop_back();
    const Status s = bad.check_invariants();
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(s.message().find("'xyz'"), std::string::npos) << s.message();
  }
  {
    Mesh bad = m;
    bad.cell_data.items().push_back(bad.cell_data.items()[0]);
    EXPECT_NE(bad.check_invariants().message().find("twice"), std::string::npos);
  }
  {
    Mesh bad = m;
    bad.connectivity[7] = static_cast<Index>(bad.num_points());
    EXPECT_NE(bad.check_invariants().message().find("node id"), std::string::npos);
  }
  {
    Mesh bad = m;
    bad.labels.pop_back();
    EXPECT_FALSE(bad.check_invariants().is_ok());
  }
  {
    Mesh bad = m;
    bad.cell_types.assign(static_cast<std::size_t>(bad.num_cells()), CellType::kTetrahedron);
    EXPECT_NE(bad.check_invariants().message().find("uniform"), std::string::npos);
  }
}

TEST(PermuteNodes, GeometryAndAttributesFollowTheNodes) {
  Mesh m = attributed_grid();
  const Mesh before = m;
  std::vector<Index> new_of_old(static_cast<std::size_t>(m.num_points()));
  for (std::size_t p = 0; p < new_of_old.size(); ++p)
    new_of_old[p] = static_cast<Index>(new_of_old.size() - 1 - p);
  ASSERT_TRUE(permute_nodes(m, new_of_old).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok());
  for (std::int64_t c = 0; c < m.num_cells(); ++c)
    for (int i = 0; i < 4; ++i)
      for (int d = 0; d < 3; ++d)
        EXPECT_EQ(m.point(m.cell_nodes(c)[i])[d], before.point(before.cell_nodes(c)[i])[d]);
  const Attribute& xyz = *m.point_data.find("xyz");
  const Attribute& id = *m.point_data.find("id");
  for (std::int64_t q = 0; q < m.num_points(); ++q) {
    for (int d = 0; d < 3; ++d) EXPECT_EQ(xyz.real[3 * q + d], m.point(q)[d]);
    EXPECT_EQ(new_of_old[id.integer[q]], q);
  }
  std::vector<Index> not_a_permutation(new_of_old.size(), 0);
  EXPECT_EQ(permute_nodes(m, not_a_permutation).code(), ErrorCode::kInvalidArgument);
}

TEST(PermuteCells, CellsLabelsAndAttributesMoveTogether) {
  Mesh m = attributed_grid();
  m.labels[0] = 7;
  const Mesh before = m;
  std::vector<std::int64_t> old_of_new(static_cast<std::size_t>(m.num_cells()));
  std::iota(old_of_new.rbegin(), old_of_new.rend(), 0);
  ASSERT_TRUE(permute_cells(m, old_of_new).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok());
  EXPECT_TRUE(m.uniform_type.has_value());
  for (std::int64_t i = 0; i < m.num_cells(); ++i) {
    const std::int64_t c = old_of_new[i];
    EXPECT_EQ(m.labels[i], before.labels[c]);
    EXPECT_EQ(m.cell_data.find("cell_id")->real[i], static_cast<double>(c));
    for (int k = 0; k < 4; ++k) EXPECT_EQ(m.cell_nodes(i)[k], before.cell_nodes(c)[k]);
  }
  EXPECT_EQ(m.labels.back(), 7);
}

TEST(PermuteCells, MixedStorageKeepsTypesAndOffsets) {
  Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 0.5, 0.5, 2};
  const Index hex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  const Index pyr[5] = {4, 5, 6, 7, 8};
  m.add_cell(CellType::kHexahedron, hex, 1);
  m.add_cell(CellType::kPyramid, pyr, 2);
  ASSERT_TRUE(permute_cells(m, {1, 0}).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok());
  EXPECT_EQ(m.cell_type(0), CellType::kPyramid);
  EXPECT_EQ(m.cell_nodes(1)[7], 7);
  EXPECT_EQ(m.labels, (std::vector<Label>{2, 1}));
}

TEST(Extract, ALabelWithCompactedNodesAndItsAttributes) {
  const Mesh m = attributed_grid();
  auto r = extract_labels(m, {2});
  ASSERT_TRUE(r.is_ok());
  const Mesh& sub = r->mesh;
  ASSERT_TRUE(sub.check_invariants().is_ok());
  EXPECT_EQ(sub.num_cells(), m.num_cells() / 3);  // x = 2..3 of 3 columns: 1 column of 3
  // Only used nodes, in increasing old id.
  EXPECT_TRUE(std::is_sorted(r->old_node.begin(), r->old_node.end()));
  EXPECT_EQ(sub.num_points(), 2 * 4 * 4);
  for (std::int64_t q = 0; q < sub.num_points(); ++q) {
    EXPECT_EQ(sub.point_data.find("id")->integer[q], r->old_node[q]);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(sub.point(q)[d], m.point(r->old_node[q])[d]);
  }
  for (std::int64_t c = 0; c < sub.num_cells(); ++c) {
    EXPECT_EQ(sub.labels[c], 2);
    EXPECT_EQ(sub.cell_data.find("cell_id")->real[c], static_cast<double>(r->old_cell[c]));
  }
  EXPECT_EQ(extract_cells(m, {1, 0}).status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::mesh
