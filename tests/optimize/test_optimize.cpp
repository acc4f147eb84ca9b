// optimize_mesh on small meshes: inverted tets and hexes untangled, what cannot be
// untangled reported with the input kept, held nodes ending on a sphere, never more
// inverted elements than the input, and region kBad freeing only nodes near bad elements.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "optimize/optimize_test_support.h"
#include "util/synthetic.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/optimize/optimize.h"
#include "voxmesh/optimize/surface_field.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::optimize {
namespace {

using test_support::boundary_nodes;

using mesh::CellType;

mesh::Mesh block_mesh(int n, voxel::ElementType element) {
  image::LabelImage img = testutil::blank(n, n, n);
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) img.at(i, j, k) = 1;
    }
  }
  pipeline::VoxelMeshOptions o;
  o.element = element;
  auto r = pipeline::mesh_label_image(img, o);
  EXPECT_TRUE(r) << r.status().message();
  return std::move(r->mesh);
}

NodeConstraints fixed_boundary(const mesh::Mesh& m) {
  const std::vector<char> b = boundary_nodes(m);
  NodeConstraints c;
  c.role.resize(m.num_points());
  c.surface.assign(m.num_points(), {-1, -1});
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    c.role[p] = b[p] ? NodeRole::kFixed : NodeRole::kFree;
  }
  return c;
}

NodeConstraints all_roles(std::int64_t n, NodeRole role) {
  NodeConstraints c;
  c.role.assign(n, role);
  c.surface.assign(n, {-1, -1});
  return c;
}

// Interior (free) nodes displaced uniformly in a ball of `amount` x the edge (1 mm here).
void perturb(mesh::Mesh& m, const NodeConstraints& c, double amount, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (c.role[p] != NodeRole::kFree) continue;
    Eigen::Vector3d d;
    do {
      d = Eigen::Vector3d(u(rng), u(rng), u(rng));
    } while (d.squaredNorm() > 1);
    for (int k = 0; k < 3; ++k) m.points[3 * p + k] += amount * d[k];
  }
}

// Inverted cells counted independently, through quality/metrics.h.
std::int64_t count_inverted(const mesh::Mesh& m) {
  std::int64_t n = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    auto pt = [&](int k) {
      const double* x = m.point(v[k]);
      return quality::Point{x[0], x[1], x[2]};
    };
    if (m.cell_type(c) == CellType::kTetrahedron) {
      n += quality::tet_volume(pt(0), pt(1), pt(2), pt(3)) <= 0;
    } else if (m.cell_type(c) == CellType::kHexahedron) {
      std::array<quality::Point, 8> q;
      for (int k = 0; k < 8; ++k) q[k] = pt(k);
      const quality::HexMetrics h = quality::hex_metrics(q);
      n += h.min_corner_jacobian <= 0 || h.min_gauss_jacobian <= 0;
    }
  }
  return n;
}

// The report in a few lines, for failure messages.
std::string describe(const OptimizeReport& r) {
  std::string s = std::string(optimize_outcome_name(r.outcome)) + ", rounds " +
                  std::to_string(r.rounds) + ", free " + std::to_string(r.free_nodes) + ", cells " +
                  std::to_string(r.problem_cells) + ", inverted " +
                  std::to_string(r.before.inverted_cells) + " -> " +
                  std::to_string(r.after.inverted_cells) + ", min SJ " +
                  std::to_string(r.after.min_scaled_jacobian) + ", min dihedral " +
                  std::to_string(r.after.min_dihedral_deg) + "\n";
  for (const StageReport& st : r.stages) {
    s += "  " + st.name + ": " + std::to_string(st.iterations) + " it, " +
         std::to_string(st.seconds) + " s, cost " + std::to_string(st.initial_cost) + " -> " +
         std::to_string(st.final_cost) + ", " + st.termination + "\n";
  }
  for (const std::string& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

OptimizeOptions small_options() {
  OptimizeOptions o;
  o.num_threads = 2;
  return o;
}

TEST(Optimize, SingleInvertedTetWithOneFreeNodeIsUntangled) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, -0.5};  // node 3 below the base: inverted
  m.set_uniform(CellType::kTetrahedron);
  const Index nodes[4] = {0, 1, 2, 3};
  m.add_cell(CellType::kTetrahedron, nodes, 1);
  NodeConstraints c = all_roles(4, NodeRole::kFixed);
  c.role[3] = NodeRole::kFree;
  ASSERT_EQ(count_inverted(m), 1);
  auto r = optimize_mesh(m, c, small_options());
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->before.inverted_cells, 1);
  EXPECT_EQ(r->after.inverted_cells, 0);
  EXPECT_EQ(count_inverted(m), 0);
  EXPECT_EQ(r->outcome, OptimizeOutcome::kDone) << describe(*r);
  EXPECT_GE(r->after.min_dihedral_deg, 15.0);
  EXPECT_EQ(m.points[0], 0);  // fixed nodes stay
}

TEST(Optimize, SingleInvertedHexWithOneFreeNodeIsUntangled) {
  mesh::Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  m.points[3 * 6 + 2] = -0.6;  // node 6 pushed through the bottom face
  m.set_uniform(CellType::kHexahedron);
  const Index nodes[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  m.add_cell(CellType::kHexahedron, nodes, 1);
  NodeConstraints c = all_roles(8, NodeRole::kFixed);
  c.role[6] = NodeRole::kFree;
  ASSERT_EQ(count_inverted(m), 1);
  auto r = optimize_mesh(m, c, small_options());
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->after.inverted_cells, 0);
  EXPECT_EQ(r->after.inverted_gauss_points, 0);
  EXPECT_EQ(count_inverted(m), 0);
  EXPECT_GE(r->after.min_scaled_jacobian, 0.3);
  EXPECT_EQ(r->outcome, OptimizeOutcome::kDone);
}

TEST(Optimize, TangledPatchesAroundOneFreeNodeAreUntangled) {
  for (voxel::ElementType e : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    mesh::Mesh m = block_mesh(2, e);
    NodeConstraints c = fixed_boundary(m);
    std::int64_t free = 0;
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      if (c.role[p] == NodeRole::kFree) {
        ++free;
        m.points[3 * p] += 1.2;  // the centre node beyond the block's boundary
        m.points[3 * p + 1] += 0.3;
      }
    }
    ASSERT_EQ(free, 1);
    ASSERT_GT(count_inverted(m), 0);
    auto r = optimize_mesh(m, c, small_options());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->after.inverted_cells, 0);
    EXPECT_EQ(count_inverted(m), 0);
    EXPECT_EQ(r->outcome, OptimizeOutcome::kDone);
  }
}

TEST(Optimize, WhatCannotBeUntangledIsReportedAndKeptAsItWas) {
  // A single inverted tet with all nodes fixed.
  {
    mesh::Mesh m;
    m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, -0.5};
    m.set_uniform(CellType::kTetrahedron);
    const Index nodes[4] = {0, 1, 2, 3};
    m.add_cell(CellType::kTetrahedron, nodes, 1);
    const std::vector<double> input = m.points;
    auto r = optimize_mesh(m, all_roles(4, NodeRole::kFixed), small_options());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->outcome, OptimizeOutcome::kUnchanged);
    EXPECT_EQ(m.points, input);
    EXPECT_FALSE(r->notes.empty());
  }
  // A hex whose inverted corner involves only fixed nodes; its one free node cannot help.
  {
    mesh::Mesh m;
    m.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
    m.points[2] = 1.5;  // node 0 above the top face
    m.set_uniform(CellType::kHexahedron);
    const Index nodes[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    m.add_cell(CellType::kHexahedron, nodes, 1);
    NodeConstraints c = all_roles(8, NodeRole::kFixed);
    c.role[6] = NodeRole::kFree;
    const std::vector<double> input = m.points;
    auto r = optimize_mesh(m, c, small_options());
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_NE(r->outcome, OptimizeOutcome::kDone);
    EXPECT_EQ(r->after.inverted_cells, 1);
    EXPECT_EQ(m.points, input);
  }
}

// The Ceres stages alone (no Laplacian start) untangle a tangled block too.
TEST(Optimize, CeresStagesAloneUntangleATangledBlock) {
  for (voxel::ElementType e : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    mesh::Mesh m = block_mesh(4, e);
    const NodeConstraints c = fixed_boundary(m);
    perturb(m, c, 0.7, 11);
    ASSERT_GT(count_inverted(m), 0);
    OptimizeOptions o = small_options();
    o.laplacian_start = false;
    auto r = optimize_mesh(m, c, o);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(count_inverted(m), 0) << describe(*r);
    EXPECT_GT(r->stages.at(0).iterations, 0) << describe(*r);
  }
}

TEST(Optimize, NeverMoreInvertedElementsThanTheInput) {
  for (voxel::ElementType e : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      mesh::Mesh m = block_mesh(4, e);
      const NodeConstraints c = fixed_boundary(m);
      perturb(m, c, 0.7, seed);
      const std::int64_t before = count_inverted(m);
      OptimizeOptions o = small_options();
      o.max_iterations = 100;
      auto r = optimize_mesh(m, c, o);
      ASSERT_TRUE(r) << r.status().message();
      EXPECT_EQ(r->before.inverted_cells, before);
      EXPECT_LE(count_inverted(m), before);
      EXPECT_EQ(r->after.inverted_cells, count_inverted(m));
      // Small fixed-boundary blocks untangle completely.
      EXPECT_EQ(count_inverted(m), 0) << "seed " << seed;
    }
  }
}

TEST(Optimize, SurfaceNodesEndOnTheirSphere) {
  for (voxel::ElementType e : {voxel::ElementType::kHex, voxel::ElementType::kTet5}) {
    // A staircase ball of radius 4 voxels, centre at the image centre.
    const int n = 10;
    image::LabelImage img = testutil::blank(n, n, n);
    const double c0 = (n - 1) / 2.0, radius = 4.0;
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const double r =
              std::sqrt((i - c0) * (i - c0) + (j - c0) * (j - c0) + (k - c0) * (k - c0));
          img.at(i, j, k) = r < radius ? 1 : 0;
        }
      }
    }
    pipeline::VoxelMeshOptions vo;
    vo.element = e;
    auto mr = pipeline::mesh_label_image(img, vo);
    ASSERT_TRUE(mr) << mr.status().message();
    mesh::Mesh& m = mr->mesh;
    const std::vector<char> b = boundary_nodes(m);
    NodeConstraints c = all_roles(m.num_points(), NodeRole::kFree);
    c.surfaces.push_back(sphere_field(Eigen::Vector3d(c0, c0, c0), radius));
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      if (b[p]) {
        c.role[p] = NodeRole::kOnSurface;
        c.surface[p] = {0, -1};
      }
    }
    OptimizeOptions o = small_options();
    o.region = Region::kAll;
    o.max_rounds = 2;
    o.max_iterations = 60;
    auto r = optimize_mesh(m, c, o);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->after.inverted_cells, 0);
    EXPECT_EQ(count_inverted(m), 0);
    // A staircase ball of radius 4 voxels cannot put every node on the sphere without
    // flattening its boundary elements below the targets; most nodes get there.
    EXPECT_GT(r->before.surface_distance_mean, 0.2);
    EXPECT_LT(r->after.surface_distance_mean, 0.06) << describe(*r);
    EXPECT_LT(r->after.surface_distance_max, 0.3) << describe(*r);
    if (r->after.hexes > 0) {
      EXPECT_GE(r->after.min_scaled_jacobian, 0.3) << describe(*r);
    }
    if (r->after.tets > 0) {
      EXPECT_GE(r->after.min_dihedral_deg, 15.0) << describe(*r);
    }
  }
}

TEST(Optimize, RegionBadFreesOnlyNodesNearBadElements) {
  mesh::Mesh m = block_mesh(8, voxel::ElementType::kHex);
  const NodeConstraints c = fixed_boundary(m);
  // The node at (4, 4, 4) voxels (physical = index here) pushed through its neighbours.
  Index centre = -1;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const double* x = m.point(p);
    if (std::abs(x[0] - 3.5) < 1e-9 && std::abs(x[1] - 3.5) < 1e-9 && std::abs(x[2] - 3.5) < 1e-9) {
      centre = static_cast<Index>(p);
    }
  }
  ASSERT_GE(centre, 0);
  m.points[3 * centre] += 1.3;
  const std::vector<double> input = m.points;
  ASSERT_GT(count_inverted(m), 0);
  OptimizeOptions o = small_options();
  o.rings = 1;
  auto r = optimize_mesh(m, c, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->after.inverted_cells, 0) << describe(*r);
  // Bad cells: around the moved node and its new neighbours; with one ring, a few hundred
  // nodes of the 729 at most, and nodes far away untouched.
  EXPECT_GT(r->free_nodes, 0);
  EXPECT_LT(r->free_nodes, 200);
  std::int64_t moved = 0;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const bool differs = m.points[3 * p] != input[3 * p] ||
                         m.points[3 * p + 1] != input[3 * p + 1] ||
                         m.points[3 * p + 2] != input[3 * p + 2];
    moved += differs;
    if (differs) {
      // Within 3 edges of the centre node's start.
      for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(input[3 * p + k] - 3.5), 3.6);
    }
  }
  EXPECT_LE(moved, r->free_nodes);
}

TEST(Optimize, OptionsAndNamesAreChecked) {
  OptimizeOptions o;
  EXPECT_TRUE(o.validate());
  o.rings = -1;
  EXPECT_FALSE(o.validate());
  o = {};
  o.untangle_beta = 0;
  EXPECT_FALSE(o.validate());
  EXPECT_EQ(*parse_region("bad"), Region::kBad);
  EXPECT_EQ(*parse_region("all"), Region::kAll);
  EXPECT_FALSE(parse_region("some"));
  EXPECT_STREQ(region_name(Region::kAll), "all");
  EXPECT_STREQ(optimize_outcome_name(OptimizeOutcome::kTargetMissed), "target missed");
  mesh::Mesh m = block_mesh(2, voxel::ElementType::kHex);
  NodeConstraints c = fixed_boundary(m);
  c.role.pop_back();
  auto r = optimize_mesh(m, c);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::optimize
