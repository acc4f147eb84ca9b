// The balanced octree of same-label bricks: cover, labels, alignment, the 2:1 rule across
// faces and edges, per-label limits, boundary layers, determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

#include "util/synthetic.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/octree.h"

namespace voxmesh {
namespace {

using voxel::BrickGrid;
using voxel::CellOctree;
using voxel::OctreeOptions;

// Blobs of a few labels on a background: spheres of random centre and radius.
image::LabelImage random_blobs(int n, unsigned seed, int labels = 3) {
  image::LabelImage im = testutil::blank(n, n, n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, n);
  for (int b = 0; b < 6; ++b) {
    const double cx = u(rng), cy = u(rng), cz = u(rng), r = 0.15 * n + 0.25 * u(rng);
    const Label l = static_cast<Label>(1 + b % labels);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double d2 = (i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz);
          if (d2 <= r * r) im.at(i, j, k) = l;
        }
  }
  return im;
}

BrickGrid grid_of(const image::LabelImage& im, int e_min = 1) {
  voxel::BrickOptions o;
  o.e_min = e_min;
  auto g = BrickGrid::create(im, o);
  EXPECT_TRUE(g) << g.status().message();
  return std::move(*g);
}

// Leaves cover exactly the tissue bricks, are aligned, uniform in label, and agree with
// level_at; face- and edge-adjacent bricks (the 18-neighbourhood) differ by <= 1 level.
void expect_valid_octree(const BrickGrid& g, const CellOctree& t, int max_level) {
  const auto& n = g.size();
  std::vector<int> covered(static_cast<std::size_t>(g.num_bricks()), 0);
  for (const auto& c : t.cells()) {
    ASSERT_GE(c.level, 0);
    ASSERT_LE(c.level, max_level);
    const std::int64_t s = c.size();
    ASSERT_EQ(c.i % s, 0);
    ASSERT_EQ(c.j % s, 0);
    ASSERT_EQ(c.k % s, 0);
    for (std::int64_t k = c.k; k < c.k + s; ++k)
      for (std::int64_t j = c.j; j < c.j + s; ++j)
        for (std::int64_t i = c.i; i < c.i + s; ++i) {
          ASSERT_LT(i, n[0]);
          ASSERT_LT(j, n[1]);
          ASSERT_LT(k, n[2]);
          EXPECT_EQ(g.label(i, j, k), c.label);
          EXPECT_EQ(t.level_at(i, j, k), c.level);
          ++covered[static_cast<std::size_t>(g.brick_index(i, j, k))];
        }
  }
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const int want = g.label(i, j, k) != kBackground;
        ASSERT_EQ(covered[static_cast<std::size_t>(g.brick_index(i, j, k))], want);
        const int l = t.level_at(i, j, k);
        if (l < 0) continue;
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              if (std::abs(di) + std::abs(dj) + std::abs(dk) == 3) continue;  // corner only
              const int m = t.level_at(i + di, j + dj, k + dk);
              if (m < 0) continue;
              ASSERT_LE(std::abs(l - m), 1) << "bricks (" << i << "," << j << "," << k << ") and +("
                                            << di << "," << dj << "," << dk << ")";
            }
      }
}

TEST(Octree, RandomBlobsAreCoveredAlignedAndBalanced) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const auto im = random_blobs(37, seed);
    const BrickGrid g = grid_of(im);
    for (int level : {1, 2, 3, 4}) {
      OctreeOptions o;
      o.max_level = level;
      auto t = CellOctree::build(g, o);
      ASSERT_TRUE(t) << t.status().message();
      expect_valid_octree(g, *t, level);
      EXPECT_EQ(t->report().bricks, std::count_if(g.labels().begin(), g.labels().end(),
                                                  [](Label l) { return l != kBackground; }));
    }
  }
}

TEST(Octree, AUniformCubeBecomesTheLargestCellsAllowed) {
  image::LabelImage im = testutil::blank(16, 16, 16);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) im.at(i, j, k) = 5;
  const BrickGrid g = grid_of(im);
  OctreeOptions o;
  o.max_level = 3;
  auto t = CellOctree::build(g, o);
  ASSERT_TRUE(t);
  ASSERT_EQ(t->cells().size(), 8u);
  for (const auto& c : t->cells()) EXPECT_EQ(c.level, 3);
  o.max_level = 4;
  t = CellOctree::build(g, o);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->cells().size(), 1u);
}

TEST(Octree, KeepFineLabelLimitsAndBoundaryLayers) {
  const auto im = random_blobs(40, 11);
  const BrickGrid g = grid_of(im);
  OctreeOptions o;
  o.max_level = 3;
  o.keep_fine = {2};
  o.label_max_level[3] = 1;
  auto t = CellOctree::build(g, o);
  ASSERT_TRUE(t);
  expect_valid_octree(g, *t, 3);
  bool coarse_label1 = false;
  for (const auto& c : t->cells()) {
    if (c.label == 2) {
      EXPECT_EQ(c.level, 0);
    }
    if (c.label == 3) {
      EXPECT_LE(c.level, 1);
    }
    coarse_label1 |= c.label == 1 && c.level >= 2;
  }
  EXPECT_TRUE(coarse_label1);

  // Every brick within N bricks (Chebyshev) of another label stays fine.
  for (int layers : {1, 2, 3}) {
    OctreeOptions b;
    b.max_level = 3;
    b.boundary_layers = layers;
    auto tb = CellOctree::build(g, b);
    ASSERT_TRUE(tb);
    expect_valid_octree(g, *tb, 3);
    const auto& n = g.size();
    for (std::int64_t k = 0; k < n[2]; ++k)
      for (std::int64_t j = 0; j < n[1]; ++j)
        for (std::int64_t i = 0; i < n[0]; ++i) {
          if (g.label(i, j, k) == kBackground) continue;
          bool near = false;
          for (int dk = -layers; dk <= layers && !near; ++dk)
            for (int dj = -layers; dj <= layers && !near; ++dj)
              for (int di = -layers; di <= layers && !near; ++di) {
                const std::int64_t a = i + di, bb = j + dj, c = k + dk;
                if (a < 0 || bb < 0 || c < 0 || a >= n[0] || bb >= n[1] || c >= n[2]) continue;
                near = g.label(a, bb, c) != g.label(i, j, k);
              }
          if (near) {
            ASSERT_EQ(tb->level_at(i, j, k), 0) << layers << " layers";
          }
        }
    EXPECT_GT(tb->report().fine_by_boundary_layers, 0);
  }
}

TEST(Octree, BricksClippedByTheImageBorderStayOnTheirOwn) {
  image::LabelImage im = testutil::blank(15, 15, 15);
  for (int k = 0; k < 15; ++k)
    for (int j = 0; j < 15; ++j)
      for (int i = 0; i < 15; ++i) im.at(i, j, k) = 1;
  const BrickGrid g = grid_of(im, 2);  // 8 bricks per axis, the last one voxel thick
  OctreeOptions o;
  o.max_level = 2;
  auto t = CellOctree::build(g, o);
  ASSERT_TRUE(t);
  expect_valid_octree(g, *t, 2);
  for (int a = 0; a < 8; ++a) {
    EXPECT_EQ(t->level_at(7, a, a), 0);
    EXPECT_EQ(t->level_at(a, 7, 0), 0);
  }
  EXPECT_EQ(t->level_at(0, 0, 0), 2);
}

TEST(Octree, SameCellsWhateverTheThreadCount) {
  const auto im = random_blobs(48, 5);
  const BrickGrid g = grid_of(im);
  OctreeOptions o;
  o.max_level = 3;
  o.boundary_layers = 2;
  std::vector<voxel::OctreeCell> first;
  for (int threads : {1, 2, 4}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    auto t = CellOctree::build(g, o);
    ASSERT_TRUE(t);
    if (first.empty()) {
      first = t->cells();
      continue;
    }
    ASSERT_EQ(t->cells().size(), first.size());
    for (std::size_t c = 0; c < first.size(); ++c) {
      EXPECT_EQ(t->cells()[c].i, first[c].i);
      EXPECT_EQ(t->cells()[c].j, first[c].j);
      EXPECT_EQ(t->cells()[c].k, first[c].k);
      EXPECT_EQ(t->cells()[c].level, first[c].level);
    }
  }
}

TEST(Octree, OptionErrorsAndEmptyImages) {
  const auto im = random_blobs(10, 1);
  const BrickGrid g = grid_of(im);
  OctreeOptions o;
  o.max_level = OctreeOptions::kMaxLevel + 1;
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.max_level = -1;
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.label_max_level[0] = 2;
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.label_max_level[4] = 11;
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.keep_fine = {0};
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.boundary_layers = -2;
  EXPECT_EQ(CellOctree::build(g, o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(OctreeOptions{}.graded());
  o = {};
  o.label_max_level[3] = 1;
  EXPECT_TRUE(o.graded());

  const BrickGrid empty = grid_of(testutil::blank(4, 4, 4));
  o = {};
  o.max_level = 2;
  EXPECT_EQ(CellOctree::build(empty, o).status().code(), ErrorCode::kEmptyLabels);
}

}  // namespace
}  // namespace voxmesh
