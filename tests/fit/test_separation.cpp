#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>

#include "util/hex_blocks.h"
#include "voxmesh/fit/score.h"
#include "voxmesh/fit/separation.h"
#include "voxmesh/fit/structure_field.h"
#include "voxmesh/io/mesh_io.h"

namespace voxmesh::fit {
namespace {

using Eigen::Vector3d;

mesh::Mesh sep_block(const Vector3d& lo, const Vector3d& hi, std::array<int, 3> n, Label label,
                     const testutil::BlockMap& map) {
  return testutil::hex_block(lo, hi, n, label, map);
}

void sep_append(mesh::Mesh* a, const mesh::Mesh& b) { testutil::append_body(a, b); }

// A bone (label 1, 2 mm hexes) and a cartilage on it (label 2, 1.5 x 1.5 x 1 mm hexes)
// that share the wavy interface z = 3 + 0.6 cos(pi x / 3) cos(pi y / 4): both have their
// nodes on it, each on its own grid, so their faces are different chords of it (as two
// structures fitted to one label interface) and each has nodes inside the other.
mesh::Mesh sep_wavy_pair() {
  const auto wave = [](double x, double y) {
    return 0.6 * std::cos(M_PI * x / 3) * std::cos(M_PI * y / 4);
  };
  mesh::Mesh m = sep_block(
      Vector3d(0, 0, 0), Vector3d(12, 12, 3), {6, 6, 3}, 1,
      [&](const Vector3d& p) { return Vector3d(p[0], p[1], p[2] + wave(p[0], p[1]) * p[2] / 3); });
  sep_append(
      &m, sep_block(Vector3d(0, 0, 3), Vector3d(12, 12, 6), {8, 8, 3}, 2, [&](const Vector3d& p) {
        return Vector3d(p[0], p[1], p[2] + wave(p[0], p[1]) * (6 - p[2]) / 3);
      }));
  return m;
}

TEST(Separation, MovesNodesOutOfEachOtherKeepingTheCellsValid) {
  mesh::Mesh m = sep_wavy_pair();
  const Interpenetration a0 = measure_interpenetration(m, 1, 2);
  const Interpenetration b0 = measure_interpenetration(m, 2, 1);
  ASSERT_GT(a0.nodes, 0);
  ASSERT_GT(b0.nodes, 0);
  ASSERT_GT(std::max(a0.max_depth_mm, b0.max_depth_mm), 0.05);
  const QualitySummary q1 = summarize_quality(m, {1}), q2 = summarize_quality(m, {2});
  const std::vector<double> before = m.points;

  SeparationOptions o;
  o.clearance_mm = 0.005;
  auto r = separate_structures(&m, {1, 2}, o);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->inside_before, a0.nodes + b0.nodes);
  EXPECT_NEAR(r->max_depth_before_mm, std::max(a0.max_depth_mm, b0.max_depth_mm), 1e-12);
  EXPECT_EQ(r->inside_after, 0);
  EXPECT_EQ(r->max_depth_after_mm, 0);
  EXPECT_GE(r->rounds, 1);
  // Measured independently: no node of one inside the other.
  EXPECT_EQ(measure_interpenetration(m, 1, 2).nodes, 0);
  EXPECT_EQ(measure_interpenetration(m, 2, 1).nodes, 0);
  // Valid, and no cell below min(its value, 0.5).
  const QualitySummary p1 = summarize_quality(m, {1}), p2 = summarize_quality(m, {2});
  EXPECT_EQ(p1.inverted, 0);
  EXPECT_EQ(p2.inverted, 0);
  EXPECT_GE(p1.hex_min_sj, std::min(q1.hex_min_sj, 0.5) - 1e-12);
  EXPECT_GE(p2.hex_min_sj, std::min(q2.hex_min_sj, 0.5) - 1e-12);
  // Only nodes that were inside moved, and not farther than their depth plus the clearance
  // (a node moves once per round; a few rounds at most).
  ASSERT_EQ(r->structures.size(), 2u);
  EXPECT_EQ(r->structures[0].moved_nodes + r->structures[1].moved_nodes, [&] {
    std::int64_t n = 0;
    for (std::size_t i = 0; i < m.points.size(); i += 3)
      n += (m.points[i] != before[i] || m.points[i + 1] != before[i + 1] ||
            m.points[i + 2] != before[i + 2])
               ? 1
               : 0;
    return n;
  }());
  // The bone (first) is held, the cartilage gives way both where its nodes were in the
  // bone and where the bone's nodes were in it.
  EXPECT_EQ(r->structures[0].moved_nodes, 0);
  EXPECT_GT(r->structures[1].moved_nodes, 0);
  for (const SeparationStructure& s : r->structures) {
    EXPECT_EQ(s.blocked_nodes, 0);
    EXPECT_LE(s.max_move_mm, r->max_depth_before_mm + 2 * o.clearance_mm);
  }
  const nlohmann::json j = r->to_json();
  EXPECT_EQ(j["structures"].size(), 2u);
  EXPECT_EQ(j["inside_after"], 0);
}

// A node pushed 1.5 mm into the other structure is a fit error: left (and counted) below
// max_depth_mm, moved out above it.
TEST(Separation, LeavesOverlapsDeeperThanTheMaximum) {
  const auto id = [](const Vector3d& p) { return p; };
  const auto make = [&] {
    // One hex below (no node under the dent), 2 x 2 x 2 above.
    mesh::Mesh m = sep_block(Vector3d(0, 0, 0), Vector3d(4, 4, 4), {1, 1, 1}, 1, id);
    mesh::Mesh top = sep_block(Vector3d(0, 0, 4), Vector3d(4, 4, 8), {2, 2, 2}, 2, id);
    top.points[3 * 4 + 2] -= 1.5;  // node (1, 1, 0) of the top block: (2, 2, 2.5)
    sep_append(&m, top);
    return m;
  };
  mesh::Mesh m = make();
  auto r = separate_structures(&m, {1, 2});
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->inside_before, 1);
  EXPECT_NEAR(r->max_depth_before_mm, 1.5, 1e-12);
  EXPECT_EQ(r->inside_after, 1);
  EXPECT_EQ(r->structures[1].too_deep_nodes, 1);
  EXPECT_EQ(r->structures[1].blocked_nodes, 1);
  EXPECT_EQ(r->structures[1].moved_nodes, 0);

  mesh::Mesh deep = make();
  SeparationOptions o;
  o.max_depth_mm = 2;
  r = separate_structures(&deep, {1, 2}, o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->inside_after, 0);
  EXPECT_EQ(r->structures[1].moved_nodes, 1);
  EXPECT_NEAR(deep.points[3 * (8 + 4) + 2], 4 + o.clearance_mm, 1e-9);
  EXPECT_EQ(measure_interpenetration(deep, 2, 1).nodes, 0);

  // Carried: the nodes one ring of cells around it follow half way (its 4 cells, the top
  // block's bottom layer: 17 other nodes), the cells stay valid.
  mesh::Mesh carried = make();
  o.carry_rings = 1;
  r = separate_structures(&carried, {1, 2}, o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->inside_after, 0);
  EXPECT_EQ(r->structures[0].moved_nodes, 0);
  EXPECT_EQ(r->structures[1].moved_nodes, 18);
  EXPECT_EQ(summarize_quality(carried, {2}).inverted, 0);
  EXPECT_NEAR(carried.points[3 * (8 + 4) + 2], 4 + o.clearance_mm, 1e-9);
}

TEST(Separation, RefusesBadInput) {
  const auto id = [](const Vector3d& p) { return p; };
  mesh::Mesh m = sep_block(Vector3d(0, 0, 0), Vector3d(2, 2, 2), {2, 2, 2}, 1, id);
  EXPECT_FALSE(separate_structures(nullptr, {1, 2}).is_ok());
  EXPECT_FALSE(separate_structures(&m, {1}).is_ok());
  EXPECT_FALSE(separate_structures(&m, {1, 1}).is_ok());
  SeparationOptions o;
  o.clearance_mm = -1;
  EXPECT_FALSE(separate_structures(&m, {1, 2}, o).is_ok());
  o = {};
  o.max_rounds = 0;
  EXPECT_FALSE(separate_structures(&m, {1, 2}, o).is_ok());
  o = {};
  o.max_depth_mm = o.tolerance_mm;
  EXPECT_FALSE(separate_structures(&m, {1, 2}, o).is_ok());
  // Two labels sharing nodes are one body, not two to separate.
  m.labels[0] = 2;
  auto shared = separate_structures(&m, {1, 2});
  ASSERT_FALSE(shared.is_ok());
  EXPECT_NE(shared.status().message().find("share a node"), std::string::npos);
  // A label without cells is left out.
  mesh::Mesh one = sep_block(Vector3d(0, 0, 0), Vector3d(2, 2, 2), {2, 2, 2}, 1, id);
  auto none = separate_structures(&one, {1, 5});
  ASSERT_TRUE(none.is_ok());
  EXPECT_EQ(none->inside_before, 0);
}

}  // namespace
}  // namespace voxmesh::fit

namespace voxmesh::fit {
namespace {

// Measurement on a fitted knee (VOXMESH_SEPARATION_MESH: a `voxmesh fit knee --no-separation`
// output with distinct labels, labels in fitting order): what the separation leaves at two
// floors, with and without carrying. Measured on the synthetic knee of seed 1 (1.5 mm
// hexes, 792 nodes inside another structure, deepest 0.310 mm): floor 0.5 / 0 rings 391
// left (femoral cartilage 82.6 % of hexes >= 0.5), 0.5 / 1 304 (83.2 %), 0.3 / 0 111
// (75.9 %), 0.3 / 1 35 (77.2 %); the deepest, at the cartilage's rim, stays at 0.310 mm
// in each. Carrying moves the outer nodes of a one-layer sheet too (its Dice drops).
TEST(Separation, DISABLED_MeasureOnAKnee) {
  const char* path = std::getenv("VOXMESH_SEPARATION_MESH");
  if (path == nullptr) GTEST_SKIP() << "VOXMESH_SEPARATION_MESH not set";
  auto read = io::read_mesh(path);
  ASSERT_TRUE(read.is_ok()) << read.status().message();
  std::vector<Label> labels;
  for (Label l : read->labels)
    if (std::find(labels.begin(), labels.end(), l) == labels.end()) labels.push_back(l);
  for (const auto& [floor, rings] : {std::pair{0.5, 0}, {0.5, 1}, {0.3, 0}, {0.3, 1}}) {
    mesh::Mesh m = *read;
    SeparationOptions o;
    o.carry_rings = rings;
    o.floor_scaled_jacobian = floor;
    std::printf("floor %.1f rings %d\n", floor, rings);
    auto r = separate_structures(&m, labels, o);
    ASSERT_TRUE(r.is_ok());
    std::printf("  %s\n", r->to_json().dump().c_str());
    for (Label a : labels)
      for (Label b : labels) {
        if (a == b) continue;
        const Interpenetration i = measure_interpenetration(m, a, b);
        if (i.nodes > 0)
          std::printf("  %d in %d: %lld nodes, mean %.3f max %.3f mm\n", int(a), int(b),
                      static_cast<long long>(i.nodes), i.mean_depth_mm, i.max_depth_mm);
      }
    for (Label l : labels) {
      const QualitySummary q = summarize_quality(m, {l});
      std::printf("  label %d: min sj %.3f, >= 0.5 %.4f, inverted %lld\n", int(l), q.hex_min_sj,
                  q.hex_fraction_sj_05, static_cast<long long>(q.inverted));
    }
  }
}

}  // namespace
}  // namespace voxmesh::fit

namespace voxmesh::fit {
namespace {

TEST(StructureField, SignedDistanceToAFittedBlock) {
  const auto id = [](const Vector3d& p) { return p; };
  mesh::Mesh m = sep_block(Vector3d(0, 0, 0), Vector3d(2, 2, 2), {2, 2, 2}, 4, id);
  sep_append(&m, sep_block(Vector3d(5, 0, 0), Vector3d(6, 1, 1), {1, 1, 1}, 7, id));
  auto f = structure_surface_field(m, 4);
  ASSERT_TRUE(f.is_ok()) << f.status().message();
  const auto at = [&](double x, double y, double z, Vector3d* g) {
    const double p[3] = {x, y, z};
    double gr[3];
    const double v = (*f)->value(p, gr);
    *g = Vector3d(gr[0], gr[1], gr[2]);
    return v;
  };
  Vector3d g;
  EXPECT_NEAR(at(1, 1, 1, &g), -1, 1e-12);  // the centre: inside, 1 mm deep
  EXPECT_NEAR(at(1, 1, 1.5, &g), -0.5, 1e-12);
  EXPECT_NEAR((g - Vector3d(0, 0, 1)).norm(), 0, 1e-12);  // outward
  EXPECT_NEAR(at(3, 1, 1, &g), 1, 1e-12);
  EXPECT_NEAR((g - Vector3d(1, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(at(3, 3, 1, &g), std::sqrt(2.0), 1e-12);  // nearest: the edge x = y = 2
  EXPECT_NEAR(at(2, 1, 1, &g), 0, 1e-12);               // on the surface: the face normal
  EXPECT_NEAR((g - Vector3d(1, 0, 0)).norm(), 0, 1e-12);
  // The other block (label 7) is not part of the field; the gradient matches differences.
  EXPECT_NEAR(at(5.5, 0.5, 0.5, &g), std::sqrt(3.5 * 3.5 + 0.0), 1e-12);
  const double h = 1e-6;
  for (const Vector3d& p : {Vector3d(0.3, 0.7, 1.2), Vector3d(2.6, -0.4, 1.1)}) {
    at(p[0], p[1], p[2], &g);
    for (int k = 0; k < 3; ++k) {
      Vector3d a = p, b = p, dummy;
      a[k] += h;
      b[k] -= h;
      EXPECT_NEAR((at(a[0], a[1], a[2], &dummy) - at(b[0], b[1], b[2], &dummy)) / (2 * h), g[k],
                  1e-6);
    }
  }
  EXPECT_EQ(structure_surface_field(m, 9).status().code(), ErrorCode::kEmptyLabels);
  EXPECT_FALSE(structure_surface_field(m, 4, 0.0).is_ok());
  // With a depth limit: flat below it, unchanged above.
  auto limited = structure_surface_field(m, 4, 0.6);
  ASSERT_TRUE(limited.is_ok());
  const double centre[3] = {1, 1, 1}, shallow[3] = {1, 1, 1.5}, out[3] = {3, 1, 1};
  double gr[3];
  EXPECT_NEAR((*limited)->value(centre, gr), -0.6, 1e-12);
  EXPECT_EQ(Vector3d(gr[0], gr[1], gr[2]).norm(), 0);
  EXPECT_NEAR((*limited)->value(shallow, gr), -0.5, 1e-12);
  EXPECT_NEAR(gr[2], 1, 1e-12);
  EXPECT_NEAR((*limited)->value(out, nullptr), 1, 1e-12);
  EXPECT_NE((*f)->description().find("4"), std::string::npos);
}

}  // namespace
}  // namespace voxmesh::fit
