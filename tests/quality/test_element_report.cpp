// The element report: shape metrics on known tets, groups per label and type, histograms
// and the worst-element list.
#include <gtest/gtest.h>

#include <cmath>

#include "voxmesh/quality/element_report.h"

namespace voxmesh {
namespace {

TEST(TetShape, RegularIsOneAndFlatIsPoor) {
  const double a[3] = {1, 1, 1}, b[3] = {1, -1, -1}, c[3] = {-1, 1, -1}, d[3] = {-1, -1, 1};
  const auto s = quality::tet_shape(a, b, c, d);
  EXPECT_NEAR(s.radius_ratio, 1.0, 1e-12);
  EXPECT_NEAR(s.aspect_ratio, 1.0, 1e-12);
  const double e[3] = {0, 0, 0}, f[3] = {1, 0, 0}, g[3] = {0, 1, 0}, h[3] = {0.3, 0.3, 0.01};
  const auto flat = quality::tet_shape(e, f, g, h);
  EXPECT_LT(flat.radius_ratio, 0.1);
  EXPECT_GT(flat.aspect_ratio, 10);
  const auto degenerate = quality::tet_shape(e, f, g, e);
  EXPECT_EQ(degenerate.radius_ratio, 0);
}

TEST(ElementReport, GroupsHistogramsAndWorst) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.3, 0.3, 0.01};
  const Index t0[4] = {0, 1, 2, 3}, t1[4] = {0, 1, 2, 4};
  m.add_cell(mesh::CellType::kTetrahedron, t0, 1);
  m.add_cell(mesh::CellType::kTetrahedron, t1, 2);
  const auto r = quality::analyse_elements(m, 5);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_EQ(r.groups[0].label, 1);
  EXPECT_NEAR(r.groups[0].min_dihedral_deg, std::acos(1 / std::sqrt(3.0)) * 180 / std::acos(-1.0),
              1e-9);  // the corner tet
  EXPECT_NEAR(r.groups[0].volume, 1.0 / 6, 1e-12);
  ASSERT_EQ(r.totals.size(), 1u);
  EXPECT_EQ(r.totals[0].count, 2);
  EXPECT_EQ(r.totals[0].min_dihedral_histogram[5], 1);  // 54.7 degrees
  ASSERT_EQ(r.worst_tets.size(), 2u);
  EXPECT_EQ(r.worst_tets[0].id, 1);  // the flat one first
  EXPECT_LT(r.worst_tets[0].value, 10);
  EXPECT_EQ(r.inverted(), 0);
  // An inverted tet is counted and listed first.
  const Index t2[4] = {0, 2, 1, 3};
  m.add_cell(mesh::CellType::kTetrahedron, t2, 1);
  const auto bad = quality::analyse_elements(m, 1);
  EXPECT_EQ(bad.inverted(), 1);
  ASSERT_EQ(bad.worst_tets.size(), 1u);
  EXPECT_EQ(bad.worst_tets[0].id, 2);
}

}  // namespace
}  // namespace voxmesh
