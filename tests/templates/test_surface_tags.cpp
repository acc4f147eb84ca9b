// Surface tags (surface_tags.h): face sets, node sets and the bit mask built from a
// classification of the boundary faces, and the coverage check.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "voxmesh/mesh/operations.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/templates/hex_split.h"
#include "voxmesh/templates/surface_tags.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::templates {
namespace {

// n x n x n unit hexahedra, node ids increasing along x, y, z.
mesh::Mesh cube_grid(int n) {
  mesh::Mesh m;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.points.insert(m.points.end(), {1.0 * i, 1.0 * j, 1.0 * k});
  auto id = [n](int i, int j, int k) {
    return static_cast<Index>(i + (n + 1) * (j + (n + 1) * k));
  };
  m.set_uniform(mesh::CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Index v[8] = {
            id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        m.add_cell(mesh::CellType::kHexahedron, v, 3);
      }
  return m;
}

// Top faces (normal +z) are surface 0, the rest surface 1.
int top_or_rest(const BoundaryFace& f) { return f.normal[2] > 0.5 ? 0 : 1; }

TEST(SurfaceTags, NamesAreUpperCasePrefixed) {
  EXPECT_EQ(surface_set_name("medial_meniscus", "horn_start"), "MEDIAL_MENISCUS_HORN_START");
  EXPECT_EQ(meniscus_surfaces().size(), 6u);
  EXPECT_EQ(bone_surfaces()[0], "cartilage_interface");
  EXPECT_EQ(cartilage_surfaces()[0], "articular");
}

TEST(SurfaceTags, ClassifiedFacesCoverTheBoundaryOnce) {
  mesh::Mesh m = cube_grid(3);
  ASSERT_TRUE(tag_boundary_faces(&m, "distal_femur", bone_surfaces(), top_or_rest).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok()) << m.check_invariants().message();
  ASSERT_EQ(m.face_sets.size(), 2u);
  EXPECT_EQ(m.face_sets[0].name, "DISTAL_FEMUR_CARTILAGE_INTERFACE");
  EXPECT_EQ(m.face_sets[0].faces.size(), 9u);
  EXPECT_EQ(m.face_sets[1].faces.size(), 45u);
  EXPECT_EQ(m.node_sets[0].nodes.size(), 16u);
  const auto cov = surface_coverage(m);
  EXPECT_TRUE(cov.ok());
  EXPECT_EQ(cov.boundary_faces, 54);
  // Bits: top nodes 1 (| 2 on the rim of the top), interior nodes 0.
  const auto* tags = m.point_data.find(kSurfaceTagsAttribute);
  ASSERT_NE(tags, nullptr);
  for (std::int64_t n = 0; n < m.num_points(); ++n) {
    const double* p = m.point(n);
    const bool top = p[2] == 3;
    const bool on_side = p[0] == 0 || p[0] == 3 || p[1] == 0 || p[1] == 3 || p[2] == 0;
    EXPECT_EQ(tags->integer[n], (top ? 1 : 0) | (on_side ? 2 : 0)) << n;
  }
  // Carried through both splits: every boundary triangle in exactly one set.
  for (auto type : {voxel::ElementType::kTet5, voxel::ElementType::kTet6}) {
    auto tets = split_hexahedra(m, type);
    ASSERT_TRUE(tets.is_ok()) << tets.status().message();
    EXPECT_TRUE(surface_coverage(*tets).ok());
    EXPECT_EQ(surface_coverage(*tets).boundary_faces, 108);
    EXPECT_EQ(tets->face_sets[0].faces.size(), 18u);
  }
}

TEST(SurfaceTags, CoverageCountsMissingAndDoubleTags) {
  mesh::Mesh m = cube_grid(2);
  ASSERT_TRUE(tag_boundary_faces(&m, "t", bone_surfaces(), top_or_rest).is_ok());
  auto cov = surface_coverage(m);
  ASSERT_TRUE(cov.ok());
  // Drop one face, add one twice, add one interior face.
  mesh::CellFace moved = m.face_sets[1].faces.back();
  m.face_sets[1].faces.pop_back();
  m.face_sets[0].faces.push_back(m.face_sets[0].faces.front());
  m.face_sets[0].faces.push_back({0, 3});  // cell 0's +x face is shared with cell 1
  cov = surface_coverage(m);
  EXPECT_EQ(cov.untagged, 1) << moved.cell;
  EXPECT_EQ(cov.multiply_tagged, 1);
  EXPECT_EQ(cov.not_boundary, 1);
  EXPECT_FALSE(cov.ok());
}

TEST(SurfaceTags, WrongListCountIsRefused) {
  mesh::Mesh m = cube_grid(1);
  EXPECT_FALSE(set_surface_tags(&m, "t", bone_surfaces(), {{}}).is_ok());
}

TEST(HexSplit, Tet6ConformsWhenNodeIdsAreNotMonotone) {
  // Shuffled ids (new = 7 old mod 64): the smallest-id rule admits no Kuhn split in some
  // hexes, so the split ranks nodes by the grid's own edge orientation instead.
  mesh::Mesh m = cube_grid(3);
  std::vector<Index> new_of_old(64);
  for (Index i = 0; i < 64; ++i) new_of_old[i] = (7 * i) % 64;
  ASSERT_TRUE(mesh::permute_nodes(m, new_of_old).is_ok());
  ASSERT_TRUE(tag_boundary_faces(&m, "t", bone_surfaces(), top_or_rest).is_ok());
  auto tets = split_hexahedra(m, voxel::ElementType::kTet6);
  ASSERT_TRUE(tets.is_ok()) << tets.status().message();
  EXPECT_TRUE(validate::check_conformity(*tets).ok());
  const auto q = quality::measure_quality(*tets);
  EXPECT_EQ(q.total.inverted, 0);
  EXPECT_NEAR(q.total.volume, 27, 1e-9);
  EXPECT_NEAR(q.total.min_dihedral_deg, 45, 1e-6);  // Kuhn simplices of a cube
  EXPECT_TRUE(surface_coverage(*tets).ok());
}

TEST(HexSplit, NonBipartiteOrNonHexIsRefused) {
  mesh::Mesh m = cube_grid(1);
  const Index tet[4] = {0, 1, 2, 4};
  m.add_cell(mesh::CellType::kTetrahedron, tet, 1);
  EXPECT_FALSE(split_hexahedra(m, voxel::ElementType::kTet5).is_ok());
}

}  // namespace
}  // namespace voxmesh::templates
