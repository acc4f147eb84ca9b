// The checker must catch what it claims to catch: each broken mesh has its own test.
#include <gtest/gtest.h>

#include <cmath>

#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh {
namespace {

using mesh::CellType;
using mesh::Mesh;

// Lattice points of an (nx+1) x (ny+1) x (nz+1) grid of unit cubes, x fastest.
Mesh grid_points(int nx, int ny, int nz) {
  Mesh m;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.points.insert(m.points.end(), {double(i), double(j), double(k)});
  return m;
}

Index node(int i, int j, int k, int nx, int ny) { return i + (nx + 1) * (j + (ny + 1) * k); }

void add_hex(Mesh& m, int i, int j, int k, int nx, int ny) {
  Index v[8] = {node(i, j, k, nx, ny),
                node(i + 1, j, k, nx, ny),
                node(i + 1, j + 1, k, nx, ny),
                node(i, j + 1, k, nx, ny),
                node(i, j, k + 1, nx, ny),
                node(i + 1, j, k + 1, nx, ny),
                node(i + 1, j + 1, k + 1, nx, ny),
                node(i, j + 1, k + 1, nx, ny)};
  m.add_cell(CellType::kHexahedron, v, 1);
}

// One cube of 6 Kuhn tets along diagonal c0-c6, or along c3-c5 (rotated 270 deg about z).
void add_kuhn(Mesh& m, const Index c[8], bool other_diagonal) {
  static const int kA[6][4] = {{0, 1, 2, 6}, {0, 5, 1, 6}, {0, 2, 3, 6},
                               {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 7, 4, 6}};
  // Rotating the cube 90 degrees about z maps c0->c1 etc.; reuse the table on
  // the rotated corner list.
  Index r[8];
  for (int i = 0; i < 8; ++i) r[i] = other_diagonal ? c[(i % 4 + 3) % 4 + 4 * (i / 4)] : c[i];
  for (const auto& t : kA) {
    Index v[4] = {r[t[0]], r[t[1]], r[t[2]], r[t[3]]};
    m.add_cell(CellType::kTetrahedron, v, 1);
  }
}

TEST(Conformity, GoodHexGrid) {
  Mesh m = grid_points(2, 2, 2);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) add_hex(m, i, j, k, 2, 2);
  const auto r = validate::check_conformity(m);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.boundary_faces, 24);
  EXPECT_EQ(r.faces, 36);
}

TEST(Conformity, MismatchedDiagonalsAreCaught) {
  Mesh m = grid_points(2, 1, 1);
  auto corners = [&](int i) {
    std::array<Index, 8> c = {
        node(i, 0, 0, 2, 1), node(i + 1, 0, 0, 2, 1), node(i + 1, 1, 0, 2, 1), node(i, 1, 0, 2, 1),
        node(i, 0, 1, 2, 1), node(i + 1, 0, 1, 2, 1), node(i + 1, 1, 1, 2, 1), node(i, 1, 1, 2, 1)};
    return c;
  };
  auto a = corners(0), b = corners(1);
  add_kuhn(m, a.data(), false);
  add_kuhn(m, b.data(), false);
  EXPECT_TRUE(validate::check_conformity(m).ok());
  Mesh bad = grid_points(2, 1, 1);
  add_kuhn(bad, a.data(), false);
  add_kuhn(bad, b.data(), true);  // shared face split along the other diagonal
  const auto r = validate::check_conformity(bad);
  EXPECT_FALSE(r.ok());
  EXPECT_GT(r.boundary_faces_inside, 0);
}

TEST(Conformity, HangingNodeIsCaught) {
  // A 2x2x2 hex next to four 1x1x1 hexes on its x = 2 face: nodes (2,1,*) and (2,*,1)
  // hang on the big face.
  Mesh m = grid_points(3, 2, 2);
  const Index big[8] = {node(0, 0, 0, 3, 2), node(2, 0, 0, 3, 2), node(2, 2, 0, 3, 2),
                        node(0, 2, 0, 3, 2), node(0, 0, 2, 3, 2), node(2, 0, 2, 3, 2),
                        node(2, 2, 2, 3, 2), node(0, 2, 2, 3, 2)};
  m.add_cell(CellType::kHexahedron, big, 1);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j) add_hex(m, 2, j, k, 3, 2);
  // Drop the unused lattice points so only the hanging node problem remains.
  const auto r = validate::check_conformity(m);
  EXPECT_GT(r.boundary_faces_inside, 0);
  EXPECT_FALSE(r.ok());
}

TEST(Conformity, MisorientedOvershareUnusedDuplicate) {
  Mesh m = grid_points(1, 1, 1);
  add_hex(m, 0, 0, 0, 1, 1);
  m.points.insert(m.points.end(), {5, 5, 5});  // unused
  m.points.insert(m.points.end(), {0, 0, 0});  // unused duplicate of node 0
  auto r = validate::check_conformity(m);
  EXPECT_EQ(r.unused_nodes, 2);
  EXPECT_EQ(r.duplicate_nodes, 1);

  Mesh tets;
  tets.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1};
  const Index t1[4] = {0, 1, 2, 3};
  const Index t2[4] = {0, 1, 2, 4};  // same side orientation of face 012 as t1: misoriented
  tets.add_cell(CellType::kTetrahedron, t1, 1);
  tets.add_cell(CellType::kTetrahedron, t2, 1);
  r = validate::check_conformity(tets);
  EXPECT_EQ(r.misoriented_faces, 1);
  const Index t3[4] = {0, 2, 1, 5};
  tets.add_cell(CellType::kTetrahedron, t3, 1);
  r = validate::check_conformity(tets);
  EXPECT_EQ(r.overshared_faces, 1);

  Mesh broken;
  broken.points = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Index t4[4] = {0, 1, 2, 7};
  broken.add_cell(CellType::kTetrahedron, t4, 1);
  EXPECT_EQ(validate::check_conformity(broken).invalid_node_ids, 1);
}

TEST(SpherePhantom, ShellVolumes) {
  validate::SpherePhantomOptions o;
  o.voxel_mm = 2;
  auto im = validate::make_sphere_phantom(o);
  ASSERT_TRUE(im);
  EXPECT_EQ(im->size()[0], 100);
  const auto counts = image::label_counts(*im);
  double inner = 0;
  for (std::size_t k = 0; k < o.radii.size(); ++k) {
    const double outer = 4.0 / 3.0 * M_PI * std::pow(o.radii[k], 3);
    const double expected = outer - inner;
    inner = outer;
    const double got = counts.at(static_cast<Label>(k + 1)) * 8.0;
    EXPECT_NEAR(got / expected, 1.0, 0.03) << "shell " << k + 1;
  }
  // The centre of the spheres is the physical origin.
  const auto& g = im->geometry();
  const Eigen::Vector3d c = g.index_to_physical(Eigen::Vector3d::Constant(49.5));
  EXPECT_NEAR(c.norm(), 0, 1e-12);
}

TEST(SpherePhantom, BadOptions) {
  validate::SpherePhantomOptions o;
  o.radii = {5, 3};
  EXPECT_EQ(validate::make_sphere_phantom(o).status().code(), ErrorCode::kInvalidArgument);
  // Messages name the phantom parameter, not the CLI flag the value came from.
  EXPECT_EQ(o.validate().message(), "phantom radii must be positive and strictly increasing");
  o = {};
  o.voxel_mm = 0;
  EXPECT_EQ(validate::make_sphere_phantom(o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(o.validate().message(), "phantom voxel edge must be a positive size in mm");
  o = {};
  o.extent_mm = -1;
  EXPECT_EQ(o.validate().message(), "phantom extent must be a positive size in mm");
  o = {};
  o.radii.clear();
  EXPECT_EQ(o.validate().message(), "phantom radii: at least one radius is needed");
  o = {};
  o.voxel_mm = 0.01;
  EXPECT_EQ(validate::make_sphere_phantom(o).status().code(), ErrorCode::kTooLarge);
}

// Non-finite coordinates fail the check, with the nodes named; the geometric checks
// (which NaN would make meaningless or undefined) are not run.
TEST(Conformity, NonFiniteCoordinatesAreCaught) {
  for (const double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    Mesh m = grid_points(2, 1, 1);
    add_hex(m, 0, 0, 0, 2, 1);
    add_hex(m, 1, 0, 0, 2, 1);
    m.points[3 * 4 + 1] = bad;  // node 4, y
    m.points[3 * 9 + 2] = bad;  // node 9, z
    const auto r = validate::check_conformity(m);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.nonfinite_nodes, 2);
    EXPECT_EQ(r.duplicate_nodes, 0);
    ASSERT_EQ(r.findings.size(), 1u);
    EXPECT_EQ(r.findings[0].key, "nonfinite_nodes");
    EXPECT_FALSE(r.findings[0].cells);
    ASSERT_EQ(r.findings[0].first.size(), 2u);
    EXPECT_EQ(r.findings[0].first[0].id, 4);
    EXPECT_EQ(r.findings[0].first[1].id, 9);
    EXPECT_EQ(r.problems().back(), "2 nodes have a NaN or infinite coordinate");
  }
}

// Findings list at most kMaxOffenders offenders, lowest ids first, with their positions,
// while the count is complete.
TEST(Conformity, FindingsNameTheFirstOffenders) {
  Mesh m = grid_points(3, 3, 3);  // 64 nodes
  add_hex(m, 1, 1, 1, 3, 3);      // uses 8 of them
  const auto r = validate::check_conformity(m);
  EXPECT_EQ(r.unused_nodes, 56);
  ASSERT_EQ(r.findings.size(), 1u);
  const validate::Finding& f = r.findings[0];
  EXPECT_EQ(f.count, 56);
  EXPECT_EQ(f.description, "56 nodes are used by no cell");
  ASSERT_EQ(f.first.size(), static_cast<std::size_t>(validate::kMaxOffenders));
  for (int i = 0; i < validate::kMaxOffenders; ++i) {
    EXPECT_EQ(f.first[i].id, i);
    EXPECT_EQ(f.first[i].position[0], double(i % 4));
  }
  // Misoriented and overshared faces name the cells that hold them.
  Mesh t;
  t.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1};
  const Index a[4] = {0, 1, 2, 3}, b[4] = {0, 2, 1, 4}, c[4] = {0, 1, 2, 5};
  t.add_cell(CellType::kTetrahedron, a, 1);
  t.add_cell(CellType::kTetrahedron, b, 1);
  t.add_cell(CellType::kTetrahedron, c, 1);
  const auto o = validate::check_conformity(t);
  EXPECT_EQ(o.overshared_faces, 1);
  bool found = false;
  for (const validate::Finding& g : o.findings) {
    if (g.key != "overshared_faces") continue;
    found = true;
    ASSERT_EQ(g.first.size(), 3u);
    EXPECT_EQ(g.first[2].id, 2);
    EXPECT_DOUBLE_EQ(g.first[2].position[2], 0.25);  // centroid of cell 2
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace voxmesh
