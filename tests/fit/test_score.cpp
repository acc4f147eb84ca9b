#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>

#include "util/hex_blocks.h"
#include "voxmesh/fit/score.h"

namespace voxmesh::fit {
namespace {

using Eigen::Vector3d;
using ScoreMap = std::function<Vector3d(const Vector3d&)>;

// A block of hexes over [lo, hi] mapped by `map` (testutil::hex_block).
mesh::Mesh score_hex_block(const Vector3d& lo, const Vector3d& hi, std::array<int, 3> n,
                           Label label, const ScoreMap& map = {}) {
  return testutil::hex_block(lo, hi, n, label, map);
}

// The same block as 6 Kuhn tets per hex (cell_type.h's covering tets).
mesh::Mesh score_tet_block(const mesh::Mesh& hexes) {
  mesh::Mesh m;
  m.points = hexes.points;
  m.set_uniform(mesh::CellType::kTetrahedron);
  const mesh::CellTypeInfo& info = mesh::cell_info(mesh::CellType::kHexahedron);
  for (std::int64_t c = 0; c < hexes.num_cells(); ++c) {
    const Index* v = hexes.cell_nodes(c);
    for (int t = 0; t < info.num_tets; ++t) {
      const Index tv[4] = {v[info.tets[t][0]], v[info.tets[t][1]], v[info.tets[t][2]],
                           v[info.tets[t][3]]};
      m.add_cell(mesh::CellType::kTetrahedron, tv, hexes.labels[c]);
    }
  }
  return m;
}

void score_append(mesh::Mesh* a, const mesh::Mesh& b) { testutil::append_body(a, b); }

// A 20^3 image (spacing `spacing`, direction `direction`, origin `origin`) whose voxels
// with index in [5, 14] x [4, 13] x [6, 15] hold label 7.
image::LabelImage score_box_image(const Eigen::Matrix3d& direction = Eigen::Matrix3d::Identity(),
                                  const Vector3d& spacing = Vector3d(1, 1, 1),
                                  const Vector3d& origin = Vector3d(0, 0, 0)) {
  auto g = image::ImageGeometry::create({20, 20, 20}, spacing, origin, direction);
  EXPECT_TRUE(g.is_ok());
  image::LabelImage img(*g);
  for (int k = 6; k <= 15; ++k)
    for (int j = 4; j <= 13; ++j)
      for (int i = 5; i <= 14; ++i) img.at(i, j, k) = 7;
  return img;
}

// The hex mesh of that box: its voxel faces (continuous index [4.5, 14.5] x ...), shifted
// by `shift` voxels along the first index axis, mapped to the image's physical space.
// In a mirrored frame the third index axis is reversed about the box's middle (10.5), so
// the hexes stay positive.
mesh::Mesh score_box_mesh(const image::LabelImage& img, double shift = 0, Label label = 3) {
  const image::ImageGeometry g = img.geometry();
  const bool flip = g.is_mirrored();
  return score_hex_block(
      Vector3d(4.5 + shift, 3.5, 5.5), Vector3d(14.5 + shift, 13.5, 15.5), {5, 4, 6}, label,
      [g, flip](const Vector3d& x) {
        return g.index_to_physical(Vector3d(x[0], x[1], flip ? 21 - x[2] : x[2]));
      });
}

Eigen::Matrix3d score_rotation() {
  return Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
}

TEST(Score, AlignedHexMeshOfTheLabelHasDiceOneAndZeroDistance) {
  const image::LabelImage img = score_box_image();
  const mesh::Mesh m = score_box_mesh(img);
  auto r = score_against_label(m, 3, img, 7);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->label_voxels, 1000);
  EXPECT_EQ(r->mesh_voxels, 1000);
  EXPECT_EQ(r->overlap_voxels, 1000);
  EXPECT_DOUBLE_EQ(r->dice, 1.0);
  EXPECT_NEAR(r->mesh_volume_mm3, 1000.0, 1e-9);
  EXPECT_DOUBLE_EQ(r->label_volume_mm3, 1000.0);
  EXPECT_LT(r->distance.max, 1e-9);
  EXPECT_EQ(r->label_to_mesh.samples, 600);  // the 6 faces of a 10^3 voxel box
  EXPECT_GT(r->mesh_to_label.samples, 600);
  EXPECT_EQ(r->distance.samples, r->label_to_mesh.samples + r->mesh_to_label.samples);
}

TEST(Score, TetMeshOfTheLabelHasDiceOne) {
  const image::LabelImage img = score_box_image();
  auto r = score_against_label(score_tet_block(score_box_mesh(img)), 3, img, 7);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->mesh_voxels, 1000);
  EXPECT_DOUBLE_EQ(r->dice, 1.0);
  EXPECT_NEAR(r->mesh_volume_mm3, 1000.0, 1e-9);
  EXPECT_LT(r->distance.max, 1e-9);
}

// A shift s along x: voxel centres stay inside for s < 1/2, the box loses a column of
// 100 voxels and gains one for 1/2 < s < 1; both surfaces are at most s apart, and
// exactly s at the two end faces.
TEST(Score, ShiftedMeshGivesTheKnownDiceAndDistance) {
  const image::LabelImage img = score_box_image();
  auto small = score_against_label(score_box_mesh(img, 0.4), 3, img, 7);
  ASSERT_TRUE(small.is_ok());
  EXPECT_DOUBLE_EQ(small->dice, 1.0);
  EXPECT_NEAR(small->label_to_mesh.max, 0.4, 1e-9);
  EXPECT_NEAR(small->mesh_to_label.max, 0.4, 1e-9);
  EXPECT_NEAR(small->distance.max, 0.4, 1e-9);
  // Label faces: the two x faces (200 of 600 mm^2) at 0.4, the others on the mesh.
  EXPECT_NEAR(small->label_to_mesh.mean, 0.4 / 3, 1e-9);
  // Mesh faces (600 mm^2): the end face beyond the label (100 mm^2) at 0.4; the end face
  // inside the label at min(0.4, distance e to its edges), whose integral is
  // (L - 2a)^2 a + int_0^a e 4 (L - 2e) de with L = 10, a = 0.4; and 4 strips 10 x 0.4 of
  // the side faces beyond the label at 0.2 on average.
  const double a = 0.4, side = 10;
  const double inner_end =
      (side - 2 * a) * (side - 2 * a) * a + 4 * (side * a * a / 2 - 2 * a * a * a / 3);
  EXPECT_NEAR(small->mesh_to_label.mean, (100 * a + inner_end + 16 * 0.2) / 600, 5e-4);

  auto large = score_against_label(score_box_mesh(img, 0.6), 3, img, 7);
  ASSERT_TRUE(large.is_ok());
  EXPECT_EQ(large->mesh_voxels, 1000);
  EXPECT_EQ(large->overlap_voxels, 900);
  EXPECT_DOUBLE_EQ(large->dice, 0.9);
  EXPECT_NEAR(large->distance.max, 0.6, 1e-9);

  // Exactly half a voxel: the mesh's end face passes through a column of voxel centres,
  // which count as inside (score.h), so the mesh holds 11 columns.
  auto half = score_against_label(score_box_mesh(img, 0.5), 3, img, 7);
  ASSERT_TRUE(half.is_ok());
  EXPECT_EQ(half->mesh_voxels, 1100);
  EXPECT_EQ(half->overlap_voxels, 1000);
  EXPECT_DOUBLE_EQ(half->dice, 2000.0 / 2100.0);
}

// A mesh box grown by d on every side: every label boundary point is exactly d from the
// mesh, mesh points from d (faces) to sqrt(3) d (corners) from the label.
TEST(Score, InflatedMeshGivesTheOffsetDistance) {
  const image::LabelImage img = score_box_image();
  const double d = 0.3;
  const mesh::Mesh m = score_hex_block(Vector3d(4.5 - d, 3.5 - d, 5.5 - d),
                                       Vector3d(14.5 + d, 13.5 + d, 15.5 + d), {5, 4, 6}, 3);
  auto r = score_against_label(m, 3, img, 7);
  ASSERT_TRUE(r.is_ok());
  EXPECT_DOUBLE_EQ(r->dice, 1.0);
  EXPECT_NEAR(r->label_to_mesh.mean, d, 1e-9);
  EXPECT_NEAR(r->label_to_mesh.max, d, 1e-9);
  EXPECT_NEAR(r->mesh_to_label.max, std::sqrt(3.0) * d, 1e-9);  // the corners (vertices)
  EXPECT_GE(r->mesh_to_label.mean, d - 1e-9);
  EXPECT_LT(r->mesh_to_label.mean, 1.05 * d);
  EXPECT_NEAR(r->mesh_volume_mm3, std::pow(10 + 2 * d, 3), 1e-9);
}

TEST(Score, DisjointStructuresHaveDiceZero) {
  const image::LabelImage img = score_box_image();
  const mesh::Mesh m = score_hex_block(Vector3d(0, 0, 0), Vector3d(3, 3, 3), {3, 3, 3}, 3);
  auto r = score_against_label(m, 3, img, 7);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->overlap_voxels, 0);
  EXPECT_EQ(r->mesh_voxels, 64);  // centres 0, 1, 2, 3 per axis (on the boundary: inside)
  EXPECT_DOUBLE_EQ(r->dice, 0.0);
  // The surfaces are at least |(3, 3, 3) - (4.5, 3.5, 5.5)| = sqrt(8.75) apart.
  EXPECT_GE(r->mesh_to_label.mean, std::sqrt(8.75) - 1e-9);
  EXPECT_GE(r->label_to_mesh.mean, std::sqrt(8.75) - 1e-9);
  EXPECT_GE(r->distance.p95, r->distance.mean);
}

// The same physical structure in an identity, an oblique and a mirrored frame (and an
// anisotropic spacing) gives the same numbers.
TEST(Score, ObliqueAndMirroredFramesGiveTheSameScores) {
  Eigen::Matrix3d mirrored = score_rotation();
  mirrored.col(1) *= -1;
  const Eigen::Matrix3d frames[] = {Eigen::Matrix3d::Identity(), score_rotation(), mirrored};
  std::vector<LabelAgreement> results;
  for (const auto& d : frames) {
    const image::LabelImage img = score_box_image(d, Vector3d(1.0, 0.8, 1.2), Vector3d(-3, 5, 2));
    auto r = score_against_label(score_box_mesh(img, 0.35), 3, img, 7);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    EXPECT_EQ(summarize_quality(score_box_mesh(img)).inverted, 0);
    results.push_back(*r);
  }
  for (std::size_t f = 1; f < results.size(); ++f) {
    EXPECT_EQ(results[f].mesh_voxels, results[0].mesh_voxels);
    EXPECT_EQ(results[f].overlap_voxels, results[0].overlap_voxels);
    EXPECT_DOUBLE_EQ(results[f].dice, results[0].dice);
    EXPECT_NEAR(results[f].mesh_volume_mm3, results[0].mesh_volume_mm3, 1e-9);
    EXPECT_NEAR(results[f].distance.mean, results[0].distance.mean, 1e-6);
    EXPECT_NEAR(results[f].distance.p95, results[0].distance.p95, 1e-6);
    EXPECT_NEAR(results[f].distance.max, results[0].distance.max, 1e-9);
  }
  EXPECT_NEAR(results[0].distance.max, 0.35, 1e-9);  // spacing 1 along the shifted axis
}

TEST(Score, VoxeliseMeshLabelPaintsTheCells) {
  const image::LabelImage img = score_box_image(score_rotation());
  auto v = voxelise_mesh_label(score_box_mesh(img), 3, img.geometry(), 9);
  ASSERT_TRUE(v.is_ok());
  std::int64_t same = 0, painted = 0;
  for (std::size_t f = 0; f < img.labels().size(); ++f) {
    painted += v->labels()[f] == 9;
    same += (v->labels()[f] == 9) == (img.labels()[f] == 7);
  }
  EXPECT_EQ(painted, 1000);
  EXPECT_EQ(same, img.num_voxels());
  EXPECT_EQ(voxelise_mesh_label(score_box_mesh(img), 3, img.geometry(), 0).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(voxelise_mesh_label(score_box_mesh(img), 4, img.geometry()).status().code(),
            ErrorCode::kEmptyLabels);
}

TEST(Score, ErrorCodes) {
  const image::LabelImage img = score_box_image();
  const mesh::Mesh m = score_box_mesh(img);
  EXPECT_EQ(score_against_label(m, 4, img, 7).status().code(), ErrorCode::kEmptyLabels);
  EXPECT_EQ(score_against_label(m, 3, img, 8).status().code(), ErrorCode::kEmptyLabels);
  ScoreOptions bad;
  bad.surface_sample_spacing_mm = -1;
  EXPECT_EQ(score_against_label(m, 3, img, 7, bad).status().code(), ErrorCode::kInvalidArgument);
  bad.surface_sample_spacing_mm = std::nan("");
  EXPECT_EQ(bad.validate().code(), ErrorCode::kInvalidArgument);
  ScoreOptions tiny;
  tiny.surface_sample_spacing_mm = 1e-4;
  tiny.max_surface_samples = 100000;
  EXPECT_EQ(score_against_label(m, 3, img, 7, tiny).status().code(), ErrorCode::kTooLarge);
  mesh::Mesh far = m;
  far.points[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(score_against_label(far, 3, img, 7).status().code(), ErrorCode::kInvalidGeometry);
  EXPECT_EQ(voxelise_mesh_label(far, 3, img.geometry()).status().code(),
            ErrorCode::kInvalidGeometry);
  // A node far off the grid: nothing overflows; its huge faces would need too many samples.
  far.points[0] = 1e300;
  auto off = voxelise_mesh_label(far, 3, img.geometry());
  ASSERT_TRUE(off.is_ok());
  EXPECT_EQ(score_against_label(far, 3, img, 7).status().code(), ErrorCode::kTooLarge);
  mesh::Mesh broken = m;
  broken.connectivity[0] = 100000;
  EXPECT_EQ(score_against_label(broken, 3, img, 7).status().code(), ErrorCode::kInvalidArgument);
}

TEST(Score, SameNumbersOnOneThread) {
  const image::LabelImage img = score_box_image(score_rotation(), Vector3d(0.9, 1, 1.1));
  const mesh::Mesh m = score_box_mesh(img, 0.3);
  auto many = score_against_label(m, 3, img, 7);
  ASSERT_TRUE(many.is_ok());
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  auto single = score_against_label(m, 3, img, 7);
  ASSERT_TRUE(single.is_ok());
  EXPECT_EQ(single->to_json().dump(), many->to_json().dump());
}

// Box a = [0, 2]^3 (8 x 8 x 8 hexes, nodes every 0.25) and box b = [1.5, 3.5] x [0, 2]^2:
// nodes of a with x in {1.75, 2} and y, z strictly inside (0, 2) are inside b, at the
// distance to b's nearest face.
TEST(Score, InterpenetrationOfOverlappingBoxes) {
  mesh::Mesh m = score_hex_block(Vector3d(0, 0, 0), Vector3d(2, 2, 2), {8, 8, 8}, 1);
  score_append(&m, score_hex_block(Vector3d(1.5, 0, 0), Vector3d(3.5, 2, 2), {3, 5, 4}, 2));
  std::int64_t expected_nodes = 0;
  double expected_max = 0, expected_sum = 0;
  for (int i = 0; i <= 8; ++i)
    for (int j = 1; j < 8; ++j)
      for (int k = 1; k < 8; ++k) {
        const double x = 0.25 * i, y = 0.25 * j, z = 0.25 * k;
        if (x <= 1.5) continue;
        const double depth = std::min({x - 1.5, 3.5 - x, y, 2 - y, z, 2 - z});
        ++expected_nodes;
        expected_sum += depth;
        expected_max = std::max(expected_max, depth);
      }
  const Interpenetration r = measure_interpenetration(m, 1, 2);
  EXPECT_EQ(r.a, 1);
  EXPECT_EQ(r.b, 2);
  EXPECT_EQ(r.nodes, expected_nodes);
  EXPECT_EQ(r.nodes, 2 * 49);
  EXPECT_NEAR(r.max_depth_mm, 0.5, 1e-12);
  EXPECT_NEAR(r.max_depth_mm, expected_max, 1e-12);
  EXPECT_NEAR(r.mean_depth_mm, expected_sum / expected_nodes, 1e-12);
  // And the other way: b's nodes at x = 1.5 (the others, x >= 2.17, are outside a) with
  // y, z strictly inside, at depth min(0.5, y, 2 - y, z, 2 - z).
  const Interpenetration back = measure_interpenetration(m, 2, 1);
  EXPECT_EQ(back.nodes, 4 * 3);  // y in {0.4 .. 1.6} (4 interior), z in {0.5, 1, 1.5}
  EXPECT_NEAR(back.max_depth_mm, 0.5, 1e-12);
  EXPECT_TRUE(r.to_json().contains("max_depth_mm"));
}

TEST(Score, TouchingAndSharedBoxesDoNotInterpenetrate) {
  mesh::Mesh m = score_hex_block(Vector3d(0, 0, 0), Vector3d(2, 2, 2), {4, 4, 4}, 1);
  score_append(&m, score_hex_block(Vector3d(2, 0, 0), Vector3d(4, 2, 2), {3, 5, 4}, 2));
  EXPECT_EQ(measure_interpenetration(m, 1, 2).nodes, 0);
  EXPECT_EQ(measure_interpenetration(m, 2, 1).nodes, 0);
  // One block with two labels sharing the interface nodes.
  mesh::Mesh shared = score_hex_block(Vector3d(0, 0, 0), Vector3d(4, 2, 2), {4, 2, 2}, 1);
  for (std::int64_t c = 0; c < shared.num_cells(); ++c) shared.labels[c] = (c % 4) < 2 ? 1 : 2;
  EXPECT_EQ(measure_interpenetration(shared, 1, 2).nodes, 0);
  EXPECT_EQ(measure_interpenetration(shared, 1, 5).nodes, 0);  // no cells of 5
  mesh::Mesh nan = m;
  nan.points[0] = std::nan("");
  EXPECT_EQ(measure_interpenetration(nan, 1, 2).nodes, 0);
}

// A single hexahedron with its top face shifted by s along x: a parallelepiped whose
// Jacobian is constant, scaled Jacobian 1 / sqrt(1 + s^2) at every corner and Gauss point.
mesh::Mesh score_sheared_hexes(const std::vector<double>& shears, Label label = 1) {
  mesh::Mesh m;
  m.set_uniform(mesh::CellType::kHexahedron);
  for (std::size_t h = 0; h < shears.size(); ++h) {
    const double s = shears[h], x0 = 3.0 * h;
    const double p[8][3] = {{x0, 0, 0},     {x0 + 1, 0, 0},     {x0 + 1, 1, 0},     {x0, 1, 0},
                            {x0 + s, 0, 1}, {x0 + 1 + s, 0, 1}, {x0 + 1 + s, 1, 1}, {x0 + s, 1, 1}};
    Index v[8];
    for (int i = 0; i < 8; ++i) {
      v[i] = Index(m.num_points());
      m.points.insert(m.points.end(), {p[i][0], p[i][1], p[i][2]});
    }
    m.add_cell(mesh::CellType::kHexahedron, v, label);
  }
  return m;
}

TEST(Score, QualityOfShearedHexes) {
  const QualitySummary one = summarize_quality(score_sheared_hexes({1.0}));
  EXPECT_EQ(one.cells, 1);
  EXPECT_EQ(one.hexes, 1);
  EXPECT_EQ(one.inverted, 0);
  EXPECT_NEAR(one.hex_min_sj, 1 / std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(one.hex_fraction_sj_05, 1.0);
  EXPECT_DOUBLE_EQ(one.tet_min_sj, 1.0);
  EXPECT_DOUBLE_EQ(one.tet_min_dihedral_deg, 0.0);

  // 100 hexes with s = 0.02 k: sj >= 0.5 for s <= sqrt(3) (k <= 86); the 1 % percentile
  // is the worst (k = 99), the 5 % one the fifth worst (k = 95).
  std::vector<double> shears;
  for (int k = 0; k < 100; ++k) shears.push_back(0.02 * k);
  const QualitySummary q = summarize_quality(score_sheared_hexes(shears));
  const auto sj = [](double s) { return 1 / std::sqrt(1 + s * s); };
  EXPECT_EQ(q.hexes, 100);
  EXPECT_NEAR(q.hex_min_sj, sj(1.98), 1e-12);
  EXPECT_NEAR(q.hex_p1_sj, sj(1.98), 1e-12);
  EXPECT_NEAR(q.hex_p5_sj, sj(1.90), 1e-12);
  EXPECT_DOUBLE_EQ(q.hex_fraction_sj_05, 0.87);

  // A hex folded at one corner is inverted.
  mesh::Mesh folded = score_sheared_hexes({0.0});
  folded.points[3 * 6 + 0] = -2;  // node 6 pulled through the cell
  folded.points[3 * 6 + 1] = -2;
  folded.points[3 * 6 + 2] = -2;
  const QualitySummary f = summarize_quality(folded);
  EXPECT_EQ(f.inverted, 1);
  EXPECT_LE(f.hex_min_sj, 0);
}

mesh::Mesh score_tets(const std::vector<std::array<Vector3d, 4>>& tets,
                      const std::vector<Label>& labels) {
  mesh::Mesh m;
  m.set_uniform(mesh::CellType::kTetrahedron);
  for (std::size_t t = 0; t < tets.size(); ++t) {
    Index v[4];
    for (int i = 0; i < 4; ++i) {
      v[i] = Index(m.num_points());
      m.points.insert(m.points.end(), {tets[t][i][0], tets[t][i][1], tets[t][i][2]});
    }
    m.add_cell(mesh::CellType::kTetrahedron, v, labels[t]);
  }
  return m;
}

TEST(Score, QualityOfRegularCornerAndDegenerateTets) {
  const std::array<Vector3d, 4> regular = {Vector3d(1, 1, 1), Vector3d(1, -1, -1),
                                           Vector3d(-1, 1, -1), Vector3d(-1, -1, 1)};
  // Orientation: make it positive.
  const double v6 =
      (regular[1] - regular[0]).cross(regular[2] - regular[0]).dot(regular[3] - regular[0]);
  const std::array<Vector3d, 4> reg =
      v6 > 0 ? regular : std::array<Vector3d, 4>{regular[0], regular[2], regular[1], regular[3]};
  const std::array<Vector3d, 4> corner = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0),
                                          Vector3d(0, 0, 1)};
  const std::array<Vector3d, 4> flat = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0),
                                        Vector3d(1, 1, 0)};
  const std::array<Vector3d, 4> inverted = {corner[0], corner[2], corner[1], corner[3]};

  const QualitySummary r = summarize_quality(score_tets({reg}, {1}));
  EXPECT_EQ(r.tets, 1);
  EXPECT_EQ(r.inverted, 0);
  EXPECT_NEAR(r.tet_min_sj, 1.0, 1e-12);
  EXPECT_NEAR(r.tet_min_dihedral_deg, std::acos(1.0 / 3) * 180 / M_PI, 1e-9);  // 70.53
  EXPECT_DOUBLE_EQ(r.hex_min_sj, 1.0);

  // The corner tet: J = 1, largest corner product 1 x sqrt(2) x sqrt(2) = 2 (at corners 1
  // and 3): sj = sqrt(2) / 2;
  // dihedral angles 90 (at the 3 axes) and acos(1/sqrt(3)) = 54.74 degrees.
  const QualitySummary c = summarize_quality(score_tets({corner}, {1}));
  EXPECT_NEAR(c.tet_min_sj, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(c.tet_min_dihedral_deg, std::acos(1 / std::sqrt(3.0)) * 180 / M_PI, 1e-9);

  const QualitySummary d = summarize_quality(score_tets({flat, reg}, {1, 1}));
  EXPECT_EQ(d.inverted, 1);
  EXPECT_NEAR(d.tet_min_sj, 0.0, 1e-12);
  EXPECT_NEAR(d.tet_min_dihedral_deg, 0.0, 1e-6);

  // Label selection: the inverted corner tet is label 2.
  const mesh::Mesh mixed = score_tets({reg, inverted}, {1, 2});
  const QualitySummary all = summarize_quality(mixed);
  EXPECT_EQ(all.tets, 2);
  EXPECT_EQ(all.inverted, 1);
  EXPECT_NEAR(all.tet_min_sj, -std::sqrt(0.5), 1e-12);
  const QualitySummary only1 = summarize_quality(mixed, {1});
  EXPECT_EQ(only1.tets, 1);
  EXPECT_EQ(only1.inverted, 0);
  EXPECT_NEAR(only1.tet_min_sj, 1.0, 1e-12);
  EXPECT_TRUE(all.to_json().contains("tet_min_dihedral_deg"));
}

}  // namespace
}  // namespace voxmesh::fit
