#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "voxmesh/quality/metrics.h"
#include "voxmesh/quality/report.h"

namespace voxmesh::quality {
namespace {

std::array<Point, 8> unit_cube() {
  return {Point{0, 0, 0}, Point{1, 0, 0}, Point{1, 1, 0}, Point{0, 1, 0},
          Point{0, 0, 1}, Point{1, 0, 1}, Point{1, 1, 1}, Point{0, 1, 1}};
}

TEST(Metrics, RegularTet) {
  const Point a{1, 1, 1}, b{1, -1, -1}, c{-1, 1, -1}, d{-1, -1, 1};
  // (b-a) x (c-a) . (d-a) sign decides the orientation; make it positive.
  const double v = tet_volume(a, b, c, d);
  const auto r = tet_dihedral_range(a, b, c, d);
  EXPECT_NEAR(std::abs(v), 8.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.min_deg, std::acos(1.0 / 3.0) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(r.max_deg, r.min_deg, 1e-9);
  EXPECT_NEAR(tet_volume(a, c, b, d), -v, 1e-12);
}

// The fast path (keys, one arccos at the end) agrees with the reference per tet: random
// tets of both orientations, slivers, needles and a degenerate one.
TEST(Metrics, TetKeysAgreeWithTheReferenceAngles) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::array<Point, 4>> tets;
  for (int i = 0; i < 2000; ++i) {
    std::array<Point, 4> t;
    for (auto& p : t) p = {u(rng), u(rng), u(rng)};
    tets.push_back(t);
  }
  tets.push_back(
      {Point{0, 0, 0}, Point{1, 0, 0}, Point{0, 1, 0}, Point{0.5, 0.5, 1e-6}});            // sliver
  tets.push_back({Point{0, 0, 0}, Point{1e-6, 0, 0}, Point{0, 1e-6, 0}, Point{0, 0, 1}});  // needle
  for (const auto& t : tets) {
    const AngleRange ref = tet_dihedral_range(t[0], t[1], t[2], t[3]);
    const TetKeys k = tet_keys(t[0].data(), t[1].data(), t[2].data(), t[3].data());
    EXPECT_NEAR(dihedral_deg_from_key(k.max_key), ref.min_deg, 1e-6);
    EXPECT_NEAR(dihedral_deg_from_key(k.min_key), ref.max_deg, 1e-6);
    EXPECT_DOUBLE_EQ(k.volume6 / 6.0, tet_volume(t[0], t[1], t[2], t[3]));
  }
  // Degenerate (a repeated point): zero volume, angle 0 as in the reference.
  const Point o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0};
  const TetKeys d = tet_keys(o.data(), x.data(), y.data(), o.data());
  EXPECT_EQ(d.volume6, 0.0);
  EXPECT_EQ(dihedral_deg_from_key(d.max_key), tet_dihedral_range(o, x, y, o).min_deg);
}

TEST(Metrics, UnitCube) {
  const auto m = hex_metrics(unit_cube());
  EXPECT_NEAR(m.volume, 1, 1e-12);
  EXPECT_NEAR(m.scaled_jacobian_corner, 1, 1e-12);
  EXPECT_NEAR(m.scaled_jacobian_gauss, 1, 1e-12);
  EXPECT_NEAR(m.min_gauss_jacobian, 1.0 / 8, 1e-12);  // det of d x / d (r,s,t) on [-1,1]^3
}

TEST(Metrics, DistortedHex) {
  auto p = unit_cube();
  p[6] = {0.5, 0.5, 0.5};  // fold the far corner onto the centre
  const auto m = hex_metrics(p);
  EXPECT_LT(m.scaled_jacobian_corner, 0.01);
  // Volume of the trilinear hex equals its 5-tet volume? Not in general; compare with
  // the exact volume by fine midpoint integration of the Jacobian.
  double fine = 0;
  const int n = 40;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        const double r = -1 + (2 * a + 1.0) / n, s = -1 + (2 * b + 1.0) / n,
                     t = -1 + (2 * c + 1.0) / n;
        static constexpr double kSign[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                               {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
        double J[3][3] = {};
        for (int i = 0; i < 8; ++i) {
          const double d[3] = {kSign[i][0] * (1 + kSign[i][1] * s) * (1 + kSign[i][2] * t) / 8,
                               kSign[i][1] * (1 + kSign[i][0] * r) * (1 + kSign[i][2] * t) / 8,
                               kSign[i][2] * (1 + kSign[i][0] * r) * (1 + kSign[i][1] * s) / 8};
          for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y) J[x][y] += d[y] * p[i][x];
        }
        const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                           J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                           J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
        fine += det * std::pow(2.0 / n, 3);
      }
  EXPECT_NEAR(m.volume, fine, 1e-9);
}

TEST(Report, PerLabelAndInverted) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  const Index good[4] = {0, 1, 2, 3};
  const Index bad[4] = {0, 2, 1, 3};
  m.add_cell(mesh::CellType::kTetrahedron, good, 2);
  m.add_cell(mesh::CellType::kTetrahedron, bad, 5);
  const auto r = measure_quality(m);
  ASSERT_EQ(r.per_label.size(), 2u);
  EXPECT_EQ(r.per_label[0].label, 2);
  EXPECT_NEAR(r.per_label[0].volume, 1.0 / 6, 1e-12);
  EXPECT_EQ(r.per_label[0].inverted, 0);
  EXPECT_EQ(r.per_label[1].inverted, 1);
  EXPECT_FALSE(r.all_valid());
  EXPECT_EQ(find_invalid_cells(m), std::vector<std::int64_t>{1});
  EXPECT_NEAR(r.per_label[0].min_dihedral_deg, 54.7356, 1e-3);
  // Histogram of each tet's smallest dihedral angle: the corner tet in [50, 60), the
  // inverted one in the first bin, per label and in total.
  EXPECT_EQ(r.per_label[0].min_dihedral_histogram[5], 1);
  EXPECT_EQ(r.per_label[1].min_dihedral_histogram[0], 1);
  std::int64_t sum = 0;
  for (std::int64_t n : r.total.min_dihedral_histogram) sum += n;
  EXPECT_EQ(sum, 2);
}

}  // namespace
}  // namespace voxmesh::quality

namespace voxmesh::quality {
namespace {

// A VTK-valid wedge (vtkCellValidator's winding) and pyramid are positive.
TEST(Report, WedgeAndPyramidInVtkOrder) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0,   1,   1, 1, 0, 1,  // wedge
              0, 0, 2, 1, 0, 2, 1, 1, 2, 0, 1, 2, 0.5, 0.5, 3};          // pyramid
  const Index wedge[6] = {0, 1, 2, 3, 4, 5};
  const Index pyramid[5] = {6, 7, 8, 9, 10};
  m.add_cell(mesh::CellType::kWedge, wedge, 1);
  m.add_cell(mesh::CellType::kPyramid, pyramid, 2);
  const auto r = measure_quality(m);
  EXPECT_TRUE(r.all_valid());
  EXPECT_NEAR(r.per_label[0].volume, 0.5, 1e-12);
  EXPECT_NEAR(r.per_label[1].volume, 1.0 / 3, 1e-12);
}

}  // namespace
}  // namespace voxmesh::quality
