#include <gtest/gtest.h>

#include <random>

#include "grid.h"
#include "voxmesh/mesh/surface.h"

namespace voxmesh::mesh {
namespace {

using testing::cube_grid;

// Moves every node by up to `amount` in each axis (deterministically): the faces of the
// hexahedra become warped bilinear patches.
void jiggle(Mesh& m, double amount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-amount, amount);
  for (double& x : m.points) x += d(rng);
}

// Volume of the cells of `label` by the divergence theorem over a closed hex mesh's
// own cells: trilinear hexes via 2x2x2 Gauss, tets exactly.
double label_volume(const Mesh& m, Label label) {
  double v = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    if (m.labels[c] != label) continue;
    const Index* n = m.cell_nodes(c);
    const CellTypeInfo& info = cell_info(m.cell_type(c));
    if (info.num_nodes == 4) {
      const double* p[4] = {m.point(n[0]), m.point(n[1]), m.point(n[2]), m.point(n[3])};
      double a[3], b[3], cc[3];
      for (int d = 0; d < 3; ++d) {
        a[d] = p[1][d] - p[0][d];
        b[d] = p[2][d] - p[0][d];
        cc[d] = p[3][d] - p[0][d];
      }
      v += (a[0] * (b[1] * cc[2] - b[2] * cc[1]) - a[1] * (b[0] * cc[2] - b[2] * cc[0]) +
            a[2] * (b[0] * cc[1] - b[1] * cc[0])) /
           6.0;
      continue;
    }
    static constexpr double kSign[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                           {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
    const double g = 1.0 / std::sqrt(3.0);
    for (const auto& gp : kSign) {
      double J[3][3] = {};
      for (int i = 0; i < 8; ++i) {
        const double r = gp[0] * g, s = gp[1] * g, t = gp[2] * g;
        const double sr = kSign[i][0], ss = kSign[i][1], st = kSign[i][2];
        const double dn[3] = {sr * (1 + ss * s) * (1 + st * t) / 8,
                              ss * (1 + sr * r) * (1 + st * t) / 8,
                              st * (1 + sr * r) * (1 + ss * s) / 8};
        for (int a = 0; a < 3; ++a)
          for (int d = 0; d < 3; ++d) J[a][d] += dn[a] * m.point(n[i])[d];
      }
      v += J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
           J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
           J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
    }
  }
  return v;
}

TEST(Surface, OneClosedSurfacePerLabelEnclosingItsVolume) {
  for (bool kuhn : {false, true}) {
    Mesh m = cube_grid(4, kuhn);
    jiggle(m, 0.2);
    auto s = extract_surface(m);
    ASSERT_TRUE(s) << s.status().message();
    ASSERT_TRUE(s->check_invariants().is_ok());
    EXPECT_EQ(s->dimension(), 2);
    const int per_square = kuhn ? 2 : 1;
    // Label 1 is x in [0, 2]: 2x4 squares on four sides, 4x4 on two, the x = 2 interface.
    EXPECT_EQ(s->num_cells(), 2 * per_square * (4 * 8 + 2 * 16));
    const auto surfaces = measure_surfaces(*s, /*interfaces=*/false);
    ASSERT_EQ(surfaces.size(), 2u);
    for (const auto& ls : surfaces) {
      EXPECT_TRUE(ls.closed) << "label " << ls.label << " open edges " << ls.open_edges;
      EXPECT_NEAR(ls.enclosed_volume, label_volume(m, ls.label), 1e-11) << "label " << ls.label;
    }
    // Every surface node comes from the volume node at the same place.
    const Attribute& src = *s->point_data.find(kVolumeNodeAttribute);
    for (std::int64_t q = 0; q < s->num_points(); ++q)
      for (int d = 0; d < 3; ++d) EXPECT_EQ(s->point(q)[d], m.point(src.integer[q])[d]);
  }
}

TEST(Surface, InterfacesOnceTaggedWithBothLabels) {
  Mesh m = cube_grid(4);
  jiggle(m, 0.2);
  auto s = extract_surface(m, SurfaceOptions{{}, /*interfaces=*/true});
  ASSERT_TRUE(s);
  EXPECT_EQ(s->num_cells(), 6 * 16 + 16);  // boundary once, the interface plane once
  const Attribute& other = *s->cell_data.find(kOtherLabelAttribute);
  std::int64_t interface = 0;
  for (std::int64_t c = 0; c < s->num_cells(); ++c) {
    if (other.integer[c] != 0) {
      ++interface;
      EXPECT_EQ(s->labels[c], 1);
      EXPECT_EQ(other.integer[c], 2);
    }
  }
  EXPECT_EQ(interface, 16);
  for (const auto& ls : measure_surfaces(*s, /*interfaces=*/true)) {
    EXPECT_TRUE(ls.closed);
    EXPECT_NEAR(ls.enclosed_volume, label_volume(m, ls.label), 1e-11);
  }
}

TEST(Surface, LabelSelectionAndErrors) {
  const Mesh m = cube_grid(2);
  auto s = extract_surface(m, SurfaceOptions{{2}, false});
  ASSERT_TRUE(s);
  for (Label l : s->labels) EXPECT_EQ(l, 2);
  EXPECT_EQ(s->num_cells(), 4 * 2 + 2 * 4);
  EXPECT_EQ(extract_surface(m, SurfaceOptions{{9}, false}).status().code(),
            ErrorCode::kEmptyLabels);
  auto again = extract_surface(*s);  // a surface has no volume cells
  EXPECT_EQ(again.status().code(), ErrorCode::kInvalidArgument);
}

TEST(Surface, OpenSurfaceIsReported) {
  const Mesh m = cube_grid(2);
  auto s = extract_surface(m, SurfaceOptions{{1}, false});
  ASSERT_TRUE(s);
  Mesh open = *s;
  open.labels.pop_back();
  open.connectivity.resize(open.connectivity.size() - 4);
  open.cell_data.find(kOtherLabelAttribute)->integer.pop_back();
  const auto r = measure_surfaces(open, false);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_FALSE(r[0].closed);
  EXPECT_EQ(r[0].open_edges, 4);
}

}  // namespace
}  // namespace voxmesh::mesh
