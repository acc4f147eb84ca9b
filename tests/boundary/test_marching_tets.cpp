// Marching tetrahedra on single tets and small blocks: every label pattern (2, 3 and 4
// materials) and every pair of neighbouring configurations is conforming, positively
// oriented and volume-preserving; snapping keeps the stated angle bound on adversarial
// cut positions.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "voxmesh/boundary/marching_tets.h"
#include "voxmesh/quality/metrics.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh {
namespace {

using boundary::MarchingOptions;
using Pt = std::array<double, 3>;

// Cube corners in VTK hex order and the two lattice splits of the voxel path.
constexpr int kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                             {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
// Kuhn: six tets around the diagonal 0-6.
constexpr int kKuhn[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                             {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
// Five tets: four corners and the central one on corners 0 2 5 7.
constexpr int kFive[5][4] = {{0, 1, 2, 5}, {0, 2, 3, 7}, {0, 5, 7, 4}, {2, 7, 5, 6}, {0, 2, 5, 7}};

double volume6(const mesh::Mesh& m, const Index* c) {
  const double* p[4] = {m.point(c[0]), m.point(c[1]), m.point(c[2]), m.point(c[3])};
  double a[3], b[3], d[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = p[1][k] - p[0][k];
    b[k] = p[2][k] - p[0][k];
    d[k] = p[3][k] - p[0][k];
  }
  return a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
         a[2] * (b[0] * d[1] - b[1] * d[0]);
}

// Appends a positively oriented tet on the given points (new nodes each).
void add_tet(mesh::Mesh& m, const std::array<Pt, 4>& p) {
  const Index base = static_cast<Index>(m.num_points());
  for (const Pt& x : p) m.points.insert(m.points.end(), x.begin(), x.end());
  Index n[4] = {base, base + 1, base + 2, base + 3};
  m.add_cell(mesh::CellType::kTetrahedron, n, 1);
  if (volume6(m, m.cell_nodes(m.num_cells() - 1)) < 0) {
    std::swap(m.cell_nodes(m.num_cells() - 1)[1], m.cell_nodes(m.num_cells() - 1)[2]);
  }
}

// A block of nx x ny x nz unit cubes split by `split` (Kuhn or five with alternating
// parity, as the voxel path does), nodes shared.
mesh::Mesh cube_block(int nx, int ny, int nz, bool kuhn) {
  mesh::Mesh m;
  m.set_uniform(mesh::CellType::kTetrahedron);
  for (int z = 0; z <= nz; ++z) {
    for (int y = 0; y <= ny; ++y) {
      for (int x = 0; x <= nx; ++x) {
        m.points.insert(m.points.end(), {double(x), double(y), double(z)});
      }
    }
  }
  auto node = [&](int x, int y, int z) { return Index(x + (nx + 1) * (y + (ny + 1) * z)); };
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        const bool odd = (x + y + z) % 2 == 1;
        Index corner[8];
        for (int c = 0; c < 8; ++c) {
          // The mirrored five-split for odd cubes: mirror x within the cube.
          const int cx = !kuhn && odd ? 1 - kCube[c][0] : kCube[c][0];
          corner[c] = node(x + cx, y + kCube[c][1], z + kCube[c][2]);
        }
        const int count = kuhn ? 6 : 5;
        for (int t = 0; t < count; ++t) {
          Index n[4];
          for (int k = 0; k < 4; ++k) n[k] = corner[kuhn ? kKuhn[t][k] : kFive[t][k]];
          m.add_cell(mesh::CellType::kTetrahedron, n, 1);
          Index* c = m.cell_nodes(m.num_cells() - 1);
          if (volume6(m, c) < 0) std::swap(c[1], c[2]);
        }
      }
    }
  }
  return m;
}

struct Checked {
  double volume = 0;
  double background_volume = 0;  // of the input tets on the warped node positions
  double min_dihedral = 180;
  std::int64_t nonpositive = 0;
  boundary::MarchingReport report;
  validate::ConformityReport conformity;
};

Checked run(const mesh::Mesh& m, const std::vector<Label>& labels,
            const std::vector<double>& fractions, const MarchingOptions& o,
            const std::vector<std::array<Index, 2>>& edges) {
  auto r = boundary::march_tetrahedra(m, labels, edges, fractions, o);
  EXPECT_TRUE(r) << r.status().message();
  Checked c;
  if (!r) return c;
  c.report = r->report;
  const mesh::Mesh& out = r->mesh;
  for (std::int64_t k = 0; k < out.num_cells(); ++k) {
    const Index* n = out.cell_nodes(k);
    const double v = volume6(out, n) / 6;
    c.volume += v;
    if (!(v > 0)) ++c.nonpositive;
    auto pt = [&](int i) {
      const double* p = out.point(n[i]);
      return quality::Point{p[0], p[1], p[2]};
    };
    c.min_dihedral =
        std::min(c.min_dihedral, quality::tet_dihedral_range(pt(0), pt(1), pt(2), pt(3)).min_deg);
  }
  c.conformity = validate::check_conformity(out);
  mesh::Mesh warped = m;
  for (std::size_t p = 0; p < r->input_node.size(); ++p) {
    if (r->input_node[p] < 0) continue;
    for (int a = 0; a < 3; ++a) {
      warped.points[3 * static_cast<std::size_t>(r->input_node[p]) + a] = out.points[3 * p + a];
    }
  }
  for (std::int64_t k = 0; k < warped.num_cells(); ++k) {
    c.background_volume += volume6(warped, warped.cell_nodes(k)) / 6;
  }
  return c;
}

// Fractions from a mix that stresses snapping: the ends, both sides of the snap limits,
// the middle and uniform values.
double adversarial_fraction(std::mt19937& rng, double snap) {
  const double picks[] = {0,   1,        snap - 1e-6,     snap,           snap + 1e-6,
                          0.5, 1 - snap, 1 - snap + 1e-6, 1 - snap - 1e-6};
  std::uniform_int_distribution<int> which(0, 11);
  const int w = which(rng);
  if (w < 9) return std::clamp(picks[w], 0.0, 1.0);
  return std::uniform_real_distribution<double>(0, 1)(rng);
}

// Every label pattern on one tet's four nodes (labels 1-4: 1 to 4 materials).
class SingleTet : public testing::TestWithParam<int> {};

TEST_P(SingleTet, EveryPatternConformingPositiveAndVolumePreserving) {
  // Shapes: a Kuhn tet, a five-split corner tet and the central tet.
  const mesh::Mesh cube = GetParam() == 0 ? cube_block(1, 1, 1, true) : cube_block(1, 1, 1, false);
  const std::int64_t which = GetParam() == 2 ? 4 : 0;
  mesh::Mesh tet;
  tet.set_uniform(mesh::CellType::kTetrahedron);
  std::array<Pt, 4> p;
  for (int k = 0; k < 4; ++k) {
    const double* x = cube.point(cube.cell_nodes(which)[k]);
    p[k] = {x[0], x[1], x[2]};
  }
  add_tet(tet, p);
  std::mt19937 rng(7);
  MarchingOptions o;
  for (int pattern = 0; pattern < 256; ++pattern) {
    const std::vector<Label> labels = {Label(1 + pattern % 4), Label(1 + pattern / 4 % 4),
                                       Label(1 + pattern / 16 % 4), Label(1 + pattern / 64)};
    const auto edges = boundary::find_cut_edges(tet, labels);
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<double> f(edges.size());
      for (double& x : f) x = adversarial_fraction(rng, o.snap);
      const Checked c = run(tet, labels, f, o, edges);
      ASSERT_EQ(c.nonpositive, 0) << "pattern " << pattern;
      ASSERT_EQ(c.report.degenerate_tets, 0);
      ASSERT_NEAR(c.volume, c.background_volume, 1e-12) << "pattern " << pattern;
      ASSERT_TRUE(c.conformity.ok()) << "pattern " << pattern;
      ASSERT_EQ(c.conformity.boundary_faces_inside, 0);
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Shapes, SingleTet, testing::Values(0, 1, 2));

// One random trial on a block: 2-4 materials (by trial number) on every node, adversarial
// fractions.
Checked random_block_trial(const mesh::Mesh& block, int trial, std::mt19937& rng,
                           const MarchingOptions& o) {
  std::vector<Label> labels(static_cast<std::size_t>(block.num_points()));
  const int materials = 2 + trial % 3;
  for (Label& l : labels) l = Label(1 + rng() % materials);
  const auto edges = boundary::find_cut_edges(block, labels);
  std::vector<double> f(edges.size());
  for (double& x : f) x = adversarial_fraction(rng, o.snap);
  return run(block, labels, f, o, edges);
}

// Neighbouring configurations: blocks of cubes with random labels (1-4) and adversarial
// fractions; every shared face must be split the same way from both sides.
class Neighbours : public testing::TestWithParam<bool> {};

TEST_P(Neighbours, RandomBlocksConformAndPreserveVolume) {
  const bool kuhn = GetParam();
  const mesh::Mesh block = cube_block(2, 2, 2, kuhn);
  std::mt19937 rng(11);
  MarchingOptions o;
  for (int trial = 0; trial < 3000; ++trial) {
    const Checked c = random_block_trial(block, trial, rng, o);
    ASSERT_EQ(c.nonpositive, 0) << "trial " << trial;
    ASSERT_EQ(c.report.degenerate_tets, 0);
    ASSERT_NEAR(c.volume, c.background_volume, 1e-10) << "trial " << trial;
    ASSERT_TRUE(c.conformity.ok())
        << "trial " << trial << ": "
        << (c.conformity.problems().empty() ? "" : c.conformity.problems().front());
  }
}
INSTANTIATE_TEST_SUITE_P(Splits, Neighbours, testing::Values(true, false),
                         [](const auto& info) { return info.param ? "Kuhn" : "Five"; });

// The angle bound on adversarial input: random labels (2-4 materials) on every node of a
// block of cubes, fractions at and around the snap limits. This is far worse than what
// images give (the 2 mm phantom's worst is 7.5 degrees); it is what the rules guarantee
// as measured, not proved.
TEST(MarchingBound, AdversarialFractionsKeepTheStatedBound) {
  for (bool kuhn : {true, false}) {
    const mesh::Mesh block = cube_block(2, 2, 2, kuhn);
    std::mt19937 rng(3);
    MarchingOptions o;
    double worst = 180;
    for (int trial = 0; trial < 2000; ++trial) {
      worst = std::min(worst, random_block_trial(block, trial, rng, o).min_dihedral);
    }
    EXPECT_GE(worst, boundary::kMarchingAdversarialMinDihedralDeg) << (kuhn ? "Kuhn" : "five");
  }
}

}  // namespace
}  // namespace voxmesh
