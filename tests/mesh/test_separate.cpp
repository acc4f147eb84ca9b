// Separating labels for contact: every label a body of its own, volumes unchanged, the
// interface as face sets on both sides; and the sets travelling through mesh operations.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "grid.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/mesh/separate.h"
#include "voxmesh/mesh/surface.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::mesh {
namespace {

using testing::cube_grid;

// cube_grid's labels 1 | 2 split at x = n/2, with label 3 on the upper half (z > n/2) of
// label 2's side: a curve where 1, 2 and 3 meet.
Mesh three_labels(int n, bool kuhn) {
  Mesh m = cube_grid(n, kuhn);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    double z = 0;
    const Index* v = m.cell_nodes(c);
    for (int i = 0; i < m.cell_size(c); ++i) z += m.point(v[i])[2] / m.cell_size(c);
    if (m.labels[c] == 2 && z > n / 2.0) m.labels[c] = 3;
  }
  return m;
}

double cell_volume(const Mesh& m, std::int64_t c) {
  const CellTypeInfo& info = cell_info(m.cell_type(c));
  const Index* v = m.cell_nodes(c);
  double vol = 0;
  for (int t = 0; t < info.num_tets; ++t) {
    const double* p[4];
    for (int q = 0; q < 4; ++q) p[q] = m.point(v[info.tets[t][q]]);
    double a[3], b[3], d[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = p[1][k] - p[0][k];
      b[k] = p[2][k] - p[0][k];
      d[k] = p[3][k] - p[0][k];
    }
    vol += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
            a[2] * (b[0] * d[1] - b[1] * d[0])) /
           6;
  }
  return vol;
}

std::map<Label, double> volumes(const Mesh& m) {
  std::map<Label, double> v;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) v[m.labels[c]] += cell_volume(m, c);
  return v;
}

// Labels of the cells using each node.
std::vector<std::set<Label>> node_labels(const Mesh& m) {
  std::vector<std::set<Label>> out(static_cast<std::size_t>(m.num_points()));
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    for (int i = 0; i < m.cell_size(c); ++i) out[m.cell_nodes(c)[i]].insert(m.labels[c]);
  }
  return out;
}

class SeparateAll : public ::testing::TestWithParam<bool> {};

TEST_P(SeparateAll, EveryLabelIsAClosedConformingBodyWithItsVolume) {
  Mesh m = three_labels(4, GetParam());
  const auto before = volumes(m);
  const std::int64_t cells = m.num_cells();
  SeparateOptions opt;
  opt.all = true;
  auto rep = separate_labels(m, opt);
  ASSERT_TRUE(rep.is_ok()) << rep.status().message();
  ASSERT_TRUE(m.check_invariants().is_ok()) << m.check_invariants().message();
  EXPECT_EQ(m.num_cells(), cells);
  EXPECT_GT(rep->nodes_added, 0);
  EXPECT_EQ(rep->nodes_kept_joined, 0);
  for (const auto& labels : node_labels(m)) EXPECT_LE(labels.size(), 1u);
  // Copies sit right after their originals: the slice order (z, y, x) is kept.
  for (Index p = 1; p < m.num_points(); ++p) {
    const double* a = m.point(p - 1);
    const double* b = m.point(p);
    EXPECT_LE(std::make_tuple(a[2], a[1], a[0]), std::make_tuple(b[2], b[1], b[0])) << p;
  }
  const auto after = volumes(m);
  for (const auto& [label, v] : before) EXPECT_DOUBLE_EQ(after.at(label), v) << label;

  // No face joins two labels any more; nothing is overshared or misoriented.
  const NodeCells inc = node_cells(m);
  const FaceTable all = build_faces(m, inc, FaceSelection::kAll);
  EXPECT_EQ(all.num_interface, 0);
  EXPECT_EQ(all.overshared, 0);
  EXPECT_EQ(all.misoriented, 0);
  // Each label's own surface is closed and encloses its volume.
  auto surface = extract_surface(m);
  ASSERT_TRUE(surface.is_ok());
  for (const LabelSurface& s : measure_surfaces(*surface, false)) {
    EXPECT_TRUE(s.closed) << "label " << s.label;
    EXPECT_NEAR(s.enclosed_volume, before.at(s.label), 1e-9);
  }
  // Both sides of each interface are face sets with the same faces by position.
  const FaceSet* s12 = nullptr;
  const FaceSet* s21 = nullptr;
  for (const FaceSet& fs : m.face_sets) {
    if (fs.name == "S_LABEL_1_LABEL_2") s12 = &fs;
    if (fs.name == "S_LABEL_2_LABEL_1") s21 = &fs;
  }
  ASSERT_NE(s12, nullptr);
  ASSERT_NE(s21, nullptr);
  ASSERT_EQ(s12->faces.size(), s21->faces.size());
  const std::size_t per_square = GetParam() ? 2 : 1;  // Kuhn tets split each square in two
  EXPECT_EQ(s12->faces.size(), 8 * per_square);       // 4 x 2 squares below label 3
  auto positions = [&](const FaceSet& fs, Label own) {
    std::multiset<std::array<double, 3>> centroids;
    for (const CellFace& f : fs.faces) {
      EXPECT_EQ(m.labels[f.cell], own);
      const LocalFace& lf = cell_info(m.cell_type(f.cell)).faces[f.local];
      std::array<double, 3> c{0, 0, 0};
      for (int i = 0; i < lf.size; ++i) {
        const double* p = m.point(m.cell_nodes(f.cell)[lf.nodes[i]]);
        for (int k = 0; k < 3; ++k) c[k] += p[k] / lf.size;
      }
      EXPECT_DOUBLE_EQ(c[0], 2.0);  // the plane x = n/2
      centroids.insert(c);
    }
    return centroids;
  };
  EXPECT_EQ(positions(*s12, 1), positions(*s21, 2));
  // The node sets of the two sides hold different copies of the same positions.
  add_face_set_node_sets(m);
  std::map<std::string, const NodeSet*> ns;
  for (const NodeSet& s : m.node_sets) ns[s.name] = &s;
  ASSERT_TRUE(ns.count("N_LABEL_1_LABEL_2") && ns.count("N_LABEL_2_LABEL_1"));
  const auto& n12 = ns["N_LABEL_1_LABEL_2"]->nodes;
  const auto& n21 = ns["N_LABEL_2_LABEL_1"]->nodes;
  EXPECT_EQ(n12.size(), 15u);  // 5 x 3 lattice nodes of the x = 2, z <= 2 square
  EXPECT_EQ(n21.size(), 15u);
  std::vector<Index> common;
  std::set_intersection(n12.begin(), n12.end(), n21.begin(), n21.end(), std::back_inserter(common));
  EXPECT_TRUE(common.empty());
}

INSTANTIATE_TEST_SUITE_P(HexAndTet, SeparateAll, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Kuhn" : "Hex"; });

TEST(Separate, APairLeavesTheOtherInterfacesGluedAndTheTripleCurveJoined) {
  Mesh m = three_labels(4, false);
  const std::int64_t points = m.num_points();
  SeparateOptions opt;
  opt.pairs = {{2, 1}};
  auto rep = separate_labels(m, opt);
  ASSERT_TRUE(rep.is_ok());
  // The x = 2 plane below z = 2 (5 x 2 nodes off the z = 2 curve) is split; the curve
  // z = 2, where label 3 (glued to both) meets 1 and 2, stays joined (5 nodes).
  EXPECT_EQ(rep->nodes_added, 10);
  EXPECT_EQ(rep->nodes_kept_joined, 5);
  EXPECT_EQ(m.num_points(), points + 10);
  for (const auto& labels : node_labels(m)) {
    if (labels.count(1) && labels.count(2)) {
      EXPECT_TRUE(labels.count(3));
    }
  }
  for (const FaceSet& fs : m.face_sets) {
    EXPECT_TRUE(fs.name == "S_LABEL_1_LABEL_2" || fs.name == "S_LABEL_2_LABEL_1") << fs.name;
  }
}

TEST(Separate, NamesAndNodeSetsFollowTheCopies) {
  Mesh m = cube_grid(2, false);
  m.label_names = {{1, "bone"}, {2, "cartilage"}};
  NodeSet ymin{"YMIN", {}};
  for (Index p = 0; p < m.num_points(); ++p) {
    if (m.point(p)[1] == 0) ymin.nodes.push_back(p);
  }
  m.node_sets.push_back(ymin);
  SeparateOptions opt;
  opt.pairs = {{1, 2}};
  ASSERT_TRUE(separate_labels(m, opt).is_ok());
  std::size_t expected = 0;
  for (Index p = 0; p < m.num_points(); ++p) expected += m.point(p)[1] == 0;
  EXPECT_EQ(m.node_sets[0].nodes.size(), expected);
  EXPECT_EQ(expected, 9u + 3u);  // the 3 x 3 face plus copies of its x = 1 column
  ASSERT_EQ(m.face_sets.size(), 2u);
  EXPECT_EQ(m.face_sets[0].name, "S_bone_cartilage");
  EXPECT_EQ(m.face_sets[1].name, "S_cartilage_bone");
  EXPECT_TRUE(m.check_invariants().is_ok());
}

TEST(Separate, RefusesPairsOfOneLabelOrBackground) {
  SeparateOptions opt;
  opt.pairs = {{3, 3}};
  EXPECT_FALSE(opt.validate().is_ok());
  opt.pairs = {{0, 3}};
  EXPECT_FALSE(opt.validate().is_ok());
  opt.pairs = {{1, 3}};
  opt.all = true;
  EXPECT_FALSE(opt.validate().is_ok());
}

TEST(OuterFaceSets, EveryBoundaryFaceOnceOnItsLabel) {
  Mesh m = cube_grid(4, false);
  add_outer_face_sets(m);
  ASSERT_EQ(m.face_sets.size(), 2u);
  EXPECT_EQ(m.face_sets[0].name, "S_LABEL_1_OUTER");
  // 6 x 16 boundary squares, split evenly between the two halves.
  EXPECT_EQ(m.face_sets[0].faces.size() + m.face_sets[1].faces.size(), 96u);
  EXPECT_EQ(m.face_sets[0].faces.size(), 48u);
  add_face_set_node_sets(m);
  ASSERT_EQ(m.node_sets.size(), 2u);
  EXPECT_EQ(m.node_sets[0].name, "N_LABEL_1_OUTER");
}

TEST(Sets, PermuteAndExtractCarryThem) {
  Mesh m = cube_grid(2, false);
  m.label_names = {{2, "skull"}};
  add_outer_face_sets(m);
  add_face_set_node_sets(m);
  ASSERT_TRUE(m.check_invariants().is_ok());
  const std::vector<Index> before = m.node_sets[1].nodes;  // N_skull_OUTER
  std::vector<Index> reverse(static_cast<std::size_t>(m.num_points()));
  for (Index p = 0; p < m.num_points(); ++p)
    reverse[p] = static_cast<Index>(m.num_points() - 1 - p);
  ASSERT_TRUE(permute_nodes(m, reverse).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok());
  std::vector<Index> expected;
  for (Index p : before) expected.push_back(reverse[p]);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(m.node_sets[1].nodes, expected);

  std::vector<std::int64_t> cells(static_cast<std::size_t>(m.num_cells()));
  for (std::int64_t c = 0; c < m.num_cells(); ++c) cells[c] = m.num_cells() - 1 - c;
  const FaceSet outer_before = m.face_sets[0];
  ASSERT_TRUE(permute_cells(m, cells).is_ok());
  ASSERT_TRUE(m.check_invariants().is_ok());
  ASSERT_EQ(m.face_sets[0].faces.size(), outer_before.faces.size());
  for (const CellFace& f : m.face_sets[0].faces) EXPECT_EQ(m.labels[f.cell], 1);

  auto skull = extract_labels(m, {2});
  ASSERT_TRUE(skull.is_ok());
  const Mesh& s = skull->mesh;
  ASSERT_TRUE(s.check_invariants().is_ok());
  EXPECT_EQ(s.label_names.at(2), "skull");
  EXPECT_TRUE(s.face_sets[0].faces.empty());  // label 1's faces went with its cells
  // The 1 x 2 x 2 block's 16 squares but the 4 it shares with label 1; its 18 nodes but
  // the centre (1, 1, 1) of that shared face.
  EXPECT_EQ(s.face_sets[1].faces.size(), 12u);
  EXPECT_EQ(s.node_sets[1].nodes.size(), 17u);
  EXPECT_EQ(s.node_sets[0].nodes.size(), 8u);  // label 1's outer nodes at x = 1
}

TEST(Sets, InvariantsNameBadSetsAndNames) {
  Mesh m = cube_grid(1, false);
  m.node_sets.push_back({"A", {3, 1}});
  EXPECT_FALSE(m.check_invariants().is_ok());
  m.node_sets = {{"A", {1, 99}}};
  EXPECT_FALSE(m.check_invariants().is_ok());
  m.node_sets.clear();
  m.face_sets.push_back({"F", {{0, 6}}});
  EXPECT_FALSE(m.check_invariants().is_ok());
  m.face_sets = {{"F", {{0, 5}}}, {"F", {}}};
  EXPECT_FALSE(m.check_invariants().is_ok());
  m.face_sets.clear();
  m.label_names = {{1, "has \"quote\""}};
  EXPECT_FALSE(m.check_invariants().is_ok());
  m.label_names = {{1, "white matter"}};
  EXPECT_TRUE(m.check_invariants().is_ok());
}

}  // namespace
}  // namespace voxmesh::mesh
