// Guarded boundary smoothing and sliver repair. Smoothing: the guard holds tet by tet (positive,
// never below min(bound, its own angle before)), connectivity is kept, label volumes stay, a
// sphere's interfaces come closer to the true radii, nodes on image border planes stay in them
// (oblique frame), flat interfaces and the curves in them stay flat, hexahedra stay
// fixed, the result is the same for every thread count, and bad options are refused.
// Sliver repair: no tet at or above the bound falls below it, the worst angle rises, a
// flattened interior tet is repaired, boundaries keep their volume and place; flips keep
// every interface triangle and cure what relocation cannot (a wedge ring); collapses keep
// every label's pieces and every interface's Euler characteristic.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "util/synthetic.h"
#include "voxmesh/boundary/boundary_smoothing.h"
#include "voxmesh/boundary/sliver_repair.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/metrics.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh {
namespace {

quality::Point point_of(const mesh::Mesh& m, Index p) {
  return {m.points[3 * p], m.points[3 * p + 1], m.points[3 * p + 2]};
}

double min_dihedral(const mesh::Mesh& m, std::int64_t c) {
  const Index* t = m.cell_nodes(c);
  return quality::tet_dihedral_range(point_of(m, t[0]), point_of(m, t[1]), point_of(m, t[2]),
                                     point_of(m, t[3]))
      .min_deg;
}

double max_dihedral(const mesh::Mesh& m, std::int64_t c) {
  const Index* t = m.cell_nodes(c);
  return quality::tet_dihedral_range(point_of(m, t[0]), point_of(m, t[1]), point_of(m, t[2]),
                                     point_of(m, t[3]))
      .max_deg;
}

double signed_volume(const mesh::Mesh& m, std::int64_t c) {
  const Index* t = m.cell_nodes(c);
  return quality::tet_volume(point_of(m, t[0]), point_of(m, t[1]), point_of(m, t[2]),
                             point_of(m, t[3]));
}

// A small nested-sphere phantom (radii 10 12 15 mm at 1 mm) meshed by marching tets.
struct SmallPhantom {
  validate::SpherePhantomOptions options;
  image::LabelImage image;
};
SmallPhantom small_phantom() {
  SmallPhantom s;
  s.options.radii = {10, 12, 15};
  s.options.voxel_mm = 1;
  s.options.extent_mm = 34;
  s.image = *validate::make_sphere_phantom(s.options);
  return s;
}

pipeline::VoxelMeshOptions marching(int iterations) {
  pipeline::VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet6;
  o.marching = pipeline::MarchingSettings{};
  o.smoothing.iterations = iterations;
  return o;
}

TEST(BoundarySmoothing, GuardHoldsOnEveryTetAndVolumesStay) {
  const SmallPhantom s = small_phantom();
  auto before = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(before) << before.status().message();
  mesh::Mesh m = before->mesh;
  boundary::BoundarySmoothingOptions o;
  o.iterations = 10;
  auto r = boundary::smooth_boundary(m, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_GT(r->surface_nodes, 1000);
  EXPECT_GT(r->moves, r->refused_moves);
  EXPECT_GT(r->max_displacement_mm, 0.0);
  // Only positions change.
  EXPECT_EQ(m.connectivity, before->mesh.connectivity);
  EXPECT_EQ(m.labels, before->mesh.labels);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    ASSERT_GT(signed_volume(m, c), 0.0) << "tet " << c;
    const double floor = std::min(o.min_dihedral_deg, min_dihedral(before->mesh, c));
    ASSERT_GE(min_dihedral(m, c), floor - 1e-9) << "tet " << c;
    const double ceiling = std::max(o.max_dihedral_deg, max_dihedral(before->mesh, c));
    ASSERT_LE(max_dihedral(m, c), ceiling + 1e-9) << "tet " << c;
  }
  EXPECT_GE(r->min_dihedral_after_deg, std::min(o.min_dihedral_deg, r->min_dihedral_before_deg));
  EXPECT_TRUE(validate::check_conformity(m).ok());
  // Volume: measured 0.02 % on the 2 mm head phantom; the thin shells here are 2 and 3
  // voxels.
  EXPECT_LT(r->max_volume_change, 0.005);
  ASSERT_EQ(r->volumes.size(), 3u);
  for (const auto& v : r->volumes) EXPECT_NEAR(v.after_mm3 / v.before_mm3, 1.0, 0.005);
  // The interfaces come closer to the true spheres.
  auto error = [&](const mesh::Mesh& mm) {
    return validate::sphere_interface_error(mm, Eigen::Vector3d::Zero(), s.options.radii, 1.0);
  };
  EXPECT_LT(error(m).mean, error(before->mesh).mean);
}

TEST(BoundarySmoothing, SameResultForEveryThreadCount) {
  const SmallPhantom s = small_phantom();
  auto base = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(base);
  boundary::BoundarySmoothingOptions o;
  o.iterations = 3;
  mesh::Mesh one = base->mesh, many = base->mesh;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(boundary::smooth_boundary(one, o));
  }
  ASSERT_TRUE(boundary::smooth_boundary(many, o));
  EXPECT_EQ(one.points, many.points);
}

// A ball cut by the image's low x plane, in an oblique frame: nodes on the border plane
// stay on it (the border is a cut, not a surface), and others move.
TEST(BoundarySmoothing, BorderNodesStayInTheirPlanes) {
  auto img = testutil::blank(14, 14, 14, Eigen::Vector3d(1.0, 1.2, 0.9),
                             testutil::oblique_rotation(), Eigen::Vector3d(3, -2, 5));
  for (int k = 0; k < 14; ++k) {
    for (int j = 0; j < 14; ++j) {
      for (int i = 0; i < 14; ++i) {
        const double r2 = i * i + (j - 6.5) * (j - 6.5) + (k - 6.5) * (k - 6.5);
        if (r2 < 36) img.at(i, j, k) = r2 < 12 ? 1 : 2;
      }
    }
  }
  auto smoothed = pipeline::mesh_label_image(img, marching(8));
  ASSERT_TRUE(smoothed) << smoothed.status().message();
  ASSERT_TRUE(smoothed->report.smoothing);
  EXPECT_GT(smoothed->report.smoothing->border_nodes, 10);
  auto plain = pipeline::mesh_label_image(img, marching(0));
  ASSERT_TRUE(plain);
  const mesh::Mesh& a = plain->mesh;
  const mesh::Mesh& b = smoothed->mesh;
  ASSERT_EQ(a.connectivity, b.connectivity);
  std::int64_t on_plane = 0, moved = 0;
  for (std::int64_t p = 0; p < a.num_points(); ++p) {
    const Eigen::Vector3d xa =
        img.geometry().physical_to_index(Eigen::Map<const Eigen::Vector3d>(a.point(p)));
    const Eigen::Vector3d xb =
        img.geometry().physical_to_index(Eigen::Map<const Eigen::Vector3d>(b.point(p)));
    if ((xa - xb).norm() > 1e-9) ++moved;
    if (std::abs(xa[0] + 0.5) < 1e-6) {
      ++on_plane;
      EXPECT_NEAR(xb[0], -0.5, 1e-6) << "node " << p;
    }
  }
  EXPECT_GT(on_plane, 10);
  EXPECT_GT(moved, 10);
  EXPECT_TRUE(validate::check_conformity(b).ok());
}

// Two half balls (labels 1 and 2) meeting in the voxel-face plane x = 5.5 of a tet5
// staircase mesh: the 1|2 interface and the curve where it meets the outside (a
// staircase in that plane) stay in the plane: the curve is smoothed along itself, not
// pulled into the outer surface.
TEST(BoundarySmoothing, FlatInterfaceAndItsCurveStayFlat) {
  auto img = testutil::blank(12, 12, 12);
  for (int k = 0; k < 12; ++k) {
    for (int j = 0; j < 12; ++j) {
      for (int i = 0; i < 12; ++i) {
        const double r2 = (i - 5.5) * (i - 5.5) + (j - 5.5) * (j - 5.5) + (k - 5.5) * (k - 5.5);
        if (r2 < 25) img.at(i, j, k) = i < 6 ? 1 : 2;
      }
    }
  }
  pipeline::VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet5;
  o.smoothing.iterations = 10;
  auto r = pipeline::mesh_label_image(img, o);
  ASSERT_TRUE(r) << r.status().message();
  ASSERT_TRUE(r->report.smoothing);
  EXPECT_GT(r->report.smoothing->curve_nodes, 10);
  EXPECT_GT(r->report.smoothing->moves, 0);
  const mesh::Mesh& m = r->mesh;
  // The nodes of tets of both labels: the interface and its curve.
  std::vector<int> seen(static_cast<std::size_t>(m.num_points()), 0);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    for (int k = 0; k < 4; ++k) seen[m.cell_nodes(c)[k]] |= m.labels[c] == 1 ? 1 : 2;
  }
  std::int64_t interface_nodes = 0;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (seen[p] != 3) continue;
    ++interface_nodes;
    const Eigen::Vector3d x =
        img.geometry().physical_to_index(Eigen::Map<const Eigen::Vector3d>(m.point(p)));
    EXPECT_NEAR(x[0], 5.5, 1e-9) << "node " << p;
  }
  EXPECT_GT(interface_nodes, 50);
  EXPECT_TRUE(validate::check_conformity(m).ok());
}

TEST(BoundarySmoothing, HexahedraStayFixed) {
  const SmallPhantom s = small_phantom();
  pipeline::VoxelMeshOptions o;  // hex
  auto r = pipeline::mesh_label_image(s.image, o);
  ASSERT_TRUE(r);
  mesh::Mesh m = r->mesh;
  boundary::BoundarySmoothingOptions so;
  so.iterations = 2;
  auto rep = boundary::smooth_boundary(m, so);
  ASSERT_TRUE(rep);
  EXPECT_EQ(rep->surface_nodes + rep->curve_nodes, 0);
  EXPECT_GT(rep->fixed_nodes, 0);
  EXPECT_EQ(m.points, r->mesh.points);
}

TEST(BoundarySmoothing, ZeroIterationsMoveNothing) {
  const SmallPhantom s = small_phantom();
  auto r = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(r);
  mesh::Mesh m = r->mesh;
  auto rep = boundary::smooth_boundary(m, {});
  ASSERT_TRUE(rep);
  EXPECT_EQ(m.points, r->mesh.points);
  EXPECT_EQ(rep->max_volume_change, 0.0);
}

TEST(BoundarySmoothing, BadOptionsAndInputsAreRefused) {
  auto bad = [](auto edit) {
    boundary::BoundarySmoothingOptions o;
    edit(o);
    return o.validate().code();
  };
  using O = boundary::BoundarySmoothingOptions;
  EXPECT_EQ(bad([](O& o) { o.iterations = -1; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.iterations = 1001; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.lambda = 0; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.lambda = 1.5; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.pass_band = 0; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.pass_band = 1; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.min_dihedral_deg = -1; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.min_dihedral_deg = 60; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.min_dihedral_deg = std::nan(""); }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.max_halvings = 21; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.max_dihedral_deg = 90; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O& o) { o.max_dihedral_deg = 181; }), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad([](O&) {}), ErrorCode::kOk);
  EXPECT_LT(O{}.mu(), -O{}.lambda);  // Taubin: |mu| > lambda inflates back

  const SmallPhantom s = small_phantom();
  auto r = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(r);
  boundary::BoundarySmoothingOptions o;
  o.iterations = 1;
  boundary::BorderPlanes planes;
  planes.node_planes.assign(3, 0);  // not #points
  EXPECT_EQ(boundary::smooth_boundary(r->mesh, o, planes).status().code(),
            ErrorCode::kInvalidArgument);
  // The pipeline refuses smoothing of hexahedral meshes with a message.
  pipeline::VoxelMeshOptions hex;
  hex.smoothing.iterations = 2;
  auto refused = pipeline::mesh_label_image(s.image, hex);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("tetrahedral"), std::string::npos);
}

// Sliver repair on the small phantom's marching mesh: per tet, nothing at or above the
// bound falls below it; fewer tets below it; the worst angle rises; boundaries stay
// (volumes, distance from the true spheres).
TEST(SliverRepair, NeverWorseAndBoundariesStay) {
  const SmallPhantom s = small_phantom();
  auto before = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(before);
  boundary::SliverRepairOptions o;
  o.below_deg = 20;  // the small phantom has few tets below 10 degrees
  o.flips = false;   // relocation only: the same cells (flips: the tests below)
  mesh::Mesh m = before->mesh;
  auto r = boundary::repair_slivers(m, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_GT(r->bad_before, 20);
  EXPECT_LT(r->bad_after, r->bad_before);
  EXPECT_GT(r->interior_moves + r->surface_moves, 0);
  EXPECT_GE(r->min_dihedral_after_deg, r->min_dihedral_before_deg);
  EXPECT_EQ(m.connectivity, before->mesh.connectivity);
  std::int64_t bad = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    ASSERT_GT(signed_volume(m, c), 0.0) << "tet " << c;
    const double now = min_dihedral(m, c);
    if (min_dihedral(before->mesh, c) >= o.below_deg) {
      ASSERT_GE(now, o.below_deg - 1e-9) << "tet " << c;
    }
    ASSERT_LE(max_dihedral(m, c),
              std::max(o.max_dihedral_deg, max_dihedral(before->mesh, c)) + 1e-9)
        << "tet " << c;
    if (now < o.below_deg) ++bad;
  }
  EXPECT_EQ(bad, r->bad_after);
  EXPECT_TRUE(validate::check_conformity(m).ok());
  const auto vb = validate::compare_label_volumes(before->mesh, s.image);
  const auto va = validate::compare_label_volumes(m, s.image);
  for (const auto& [label, v] : vb) {
    EXPECT_NEAR(va.at(label).mesh / v.mesh, 1.0, 1e-3) << "label " << label;
  }
  auto error = [&](const mesh::Mesh& mm) {
    return validate::sphere_interface_error(mm, Eigen::Vector3d::Zero(), s.options.radii, 1.0);
  };
  EXPECT_NEAR(error(m).mean, error(before->mesh).mean, 0.01);
}

// A staircase tet6 block of 2x2x2 voxels whose centre node (interior) is pushed almost
// onto a face of its tets: the repair moves it back and no tet stays below 10 degrees.
TEST(SliverRepair, FlattenedInteriorTetIsRepaired) {
  auto img = testutil::blank(2, 2, 2);
  for (auto& l : img.labels()) l = 1;
  pipeline::VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet6;
  auto r = pipeline::mesh_label_image(img, o);
  ASSERT_TRUE(r);
  mesh::Mesh m = r->mesh;
  // The centre node: the one at the image centre (index 0.5, 0.5, 0.5).
  Index centre = -1;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const Eigen::Vector3d x =
        img.geometry().physical_to_index(Eigen::Map<const Eigen::Vector3d>(m.point(p)));
    if ((x - Eigen::Vector3d(0.5, 0.5, 0.5)).norm() < 1e-9) centre = static_cast<Index>(p);
  }
  ASSERT_GE(centre, 0);
  // Push it towards a corner until the worst tet is below 5 degrees but still positive.
  const std::array<double, 3> start = {m.points[3 * centre], m.points[3 * centre + 1],
                                       m.points[3 * centre + 2]};
  auto place = [&](double f) {
    for (int d = 0; d < 3; ++d) m.points[3 * centre + d] = start[d] + f * (d == 0 ? 0.5 : 0.45);
  };
  auto all_positive = [&] {
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      if (signed_volume(m, c) <= 0) return false;
    }
    return true;
  };
  double lo = 0, hi = 2;  // positive at lo, not at hi
  place(hi);
  ASSERT_FALSE(all_positive());
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    place(mid);
    (all_positive() ? lo : hi) = mid;
  }
  place(lo - 1e-3);
  double worst = 90;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) worst = std::min(worst, min_dihedral(m, c));
  ASSERT_TRUE(all_positive());
  ASSERT_LT(worst, 5.0);
  auto rep = boundary::repair_slivers(m, {});
  ASSERT_TRUE(rep);
  EXPECT_GT(rep->bad_before, 0);
  EXPECT_EQ(rep->bad_after, 0);
  EXPECT_GE(rep->min_dihedral_after_deg, 10.0);
  EXPECT_GT(rep->interior_moves, 0);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) EXPECT_GT(signed_volume(m, c), 0.0);
}

// Sliver repair of two copies of `mesh`: with `o` as given (the mesh is returned) and
// with `off` applied to it (the report only), so a test can say what one step adds.
struct RepairedTwice {
  mesh::Mesh mesh;
  boundary::SliverRepairReport with, without;
};
template <class Off>
RepairedTwice repair_with_and_without(const mesh::Mesh& mesh, boundary::SliverRepairOptions o,
                                      Off off) {
  RepairedTwice out;
  mesh::Mesh other = mesh;
  boundary::SliverRepairOptions less = o;
  off(less);
  auto without = boundary::repair_slivers(other, less);
  EXPECT_TRUE(without) << without.status().message();
  if (without) out.without = *without;
  out.mesh = mesh;
  auto with = boundary::repair_slivers(out.mesh, o);
  EXPECT_TRUE(with) << with.status().message();
  if (with) out.with = *with;
  return out;
}

// The boundary and interface triangles of a tet mesh: sorted node ids and the labels on
// either side (0 outside), smaller first.
std::vector<std::array<Index, 5>> interface_triangles(const mesh::Mesh& m) {
  std::map<std::array<Index, 3>, std::vector<Label>> sides;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* t = m.cell_nodes(c);
    for (int i = 0; i < 4; ++i) {
      std::array<Index, 3> f{t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]};
      std::sort(f.begin(), f.end());
      sides[f].push_back(m.labels[c]);
    }
  }
  std::vector<std::array<Index, 5>> out;
  for (auto& [f, labels] : sides) {
    EXPECT_LE(labels.size(), 2u) << "a face in three tets";
    if (labels.size() == 1) labels.push_back(0);
    if (labels[0] == labels[1]) continue;
    std::sort(labels.begin(), labels.end());
    out.push_back({f[0], f[1], f[2], static_cast<Index>(labels[0]), static_cast<Index>(labels[1])});
  }
  return out;
}

// With flips (the default), the phantom's repair re-splits tets inside labels: more tets
// come above the bound than by relocation alone, every boundary and interface triangle stays
// (same nodes, same labels on either side), the mesh stays conforming and positive.
TEST(SliverRepair, FlipsKeepEveryInterfaceAndDoBetter) {
  const SmallPhantom s = small_phantom();
  auto before = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(before);
  boundary::SliverRepairOptions o;
  o.below_deg = 20;
  o.collapses = false;  // they merge interface nodes (their own test below)
  RepairedTwice twice =
      repair_with_and_without(before->mesh, o, [](auto& less) { less.flips = false; });
  const mesh::Mesh& m = twice.mesh;
  const boundary::SliverRepairReport* r = &twice.with;
  EXPECT_GT(r->flips_2_3 + r->edge_removals, 0);
  EXPECT_LT(r->bad_after, twice.without.bad_after);
  EXPECT_GE(r->min_dihedral_after_deg, r->min_dihedral_before_deg);
  std::int64_t bad = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    ASSERT_GT(signed_volume(m, c), 0.0) << "tet " << c;
    if (min_dihedral(m, c) < o.below_deg) ++bad;
  }
  EXPECT_EQ(bad, r->bad_after);
  EXPECT_EQ(interface_triangles(m), interface_triangles(before->mesh));
  EXPECT_TRUE(validate::check_conformity(m).ok());
  EXPECT_TRUE(m.check_invariants().ok());
  const auto vb = validate::compare_label_volumes(before->mesh, s.image);
  const auto va = validate::compare_label_volumes(m, s.image);
  for (const auto& [label, v] : vb) {
    EXPECT_NEAR(va.at(label).mesh / v.mesh, 1.0, 1e-3) << "label " << label;
  }
}

// Four tets around the edge between two poles (8 degrees): one ring node 0.1 from the axis
// makes two tets wedges. With every node held, removing the edge, the ring split along the
// diagonal through that node, cures them (54.7 degrees); the hull stays.
TEST(SliverRepair, EdgeRemovalCuresAWedgeRing) {
  mesh::Mesh m;
  m.points = {0, 0, 1, 0, 0, -1, 1, 0, 0, 0, 0.1, 0, -1, 0, 0, 0, -1, 0};
  m.set_uniform(mesh::CellType::kTetrahedron);
  for (int i = 0; i < 4; ++i) {
    std::array<Index, 4> t{0, 1, static_cast<Index>(2 + i), static_cast<Index>(2 + (i + 1) % 4)};
    if (quality::tet_volume(point_of(m, t[0]), point_of(m, t[1]), point_of(m, t[2]),
                            point_of(m, t[3])) < 0) {
      std::swap(t[2], t[3]);
    }
    m.add_cell(mesh::CellType::kTetrahedron, t.data(), 1);
  }
  const mesh::Mesh before = m;
  double worst = 90;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) worst = std::min(worst, min_dihedral(m, c));
  ASSERT_LT(worst, 10.0);
  // Every node held as on three image border planes (a box corner), so none moves: a
  // tangential move of a pole would also cure it.
  boundary::BorderPlanes corners;
  corners.node_planes.assign(6, 0b010101);
  corners.axis_normal = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  auto r = boundary::repair_slivers(m, {}, corners);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->edge_removals, 1);
  EXPECT_EQ(r->surface_moves + r->interior_moves + r->curve_moves, 0);
  EXPECT_EQ(m.num_cells(), 4);
  EXPECT_EQ(r->bad_after, 0);
  EXPECT_GE(r->min_dihedral_after_deg, 10.0);
  EXPECT_EQ(interface_triangles(m), interface_triangles(before));
  double volume = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    ASSERT_GT(signed_volume(m, c), 0.0);
    volume += signed_volume(m, c);
  }
  EXPECT_NEAR(volume, 1.1 * 2.0 / 3.0, 0.01);  // ring area 1.1, height 2
}

// Leaving the surface (second attempt of a boundary node, within 0.1 of its mean boundary
// edge in total): fewer tets stay bad than when boundary nodes stay in their surfaces,
// and the interfaces stay where they were (mean within 0.01 voxel, max within 0.1).
TEST(SliverRepair, LeavingTheSurfaceIsBoundedAndHelps) {
  const SmallPhantom s = small_phantom();
  auto before = pipeline::mesh_label_image(s.image, marching(0));
  ASSERT_TRUE(before);
  boundary::SliverRepairOptions o;
  o.below_deg = 20;
  o.flips = o.collapses = false;
  RepairedTwice twice =
      repair_with_and_without(before->mesh, o, [](auto& less) { less.leave_surface = 0; });
  const mesh::Mesh& m = twice.mesh;
  EXPECT_EQ(twice.without.off_surface_moves, 0);
  EXPECT_GT(twice.with.off_surface_moves, 0);
  EXPECT_LT(twice.with.bad_after, twice.without.bad_after);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) ASSERT_GT(signed_volume(m, c), 0.0);
  auto error = [&](const mesh::Mesh& mm) {
    return validate::sphere_interface_error(mm, Eigen::Vector3d::Zero(), s.options.radii, 1.0);
  };
  EXPECT_NEAR(error(m).mean, error(before->mesh).mean, 0.01);
  EXPECT_LT(error(m).max, error(before->mesh).max + 0.1);
  o.leave_surface = 0.6;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
}

// Three overlapping balls of labels 1-3 in background 0: surfaces, curves where three
// materials meet and points where four do.
image::LabelImage three_balls() {
  image::LabelImage img = testutil::blank(26, 26, 26);
  const double centres[3][3] = {{10, 11, 12}, {15.5, 11, 12.5}, {12.5, 15.5, 12}};
  for (int k = 0; k < 26; ++k) {
    for (int j = 0; j < 26; ++j) {
      for (int i = 0; i < 26; ++i) {
        for (int b = 0; b < 3; ++b) {
          const double dx = i - centres[b][0], dy = j - centres[b][1], dz = k - centres[b][2];
          if (dx * dx + dy * dy + dz * dz < 6.2 * 6.2) {
            img.at(i, j, k) = static_cast<Label>(b + 1);
            break;
          }
        }
      }
    }
  }
  return img;
}

// Topology of a tet mesh's labels: per label the number of face-connected pieces, per
// label pair (0 outside) the Euler characteristic V - E + F of its interface surface.
struct LabelTopology {
  std::map<Label, int> pieces;
  std::map<std::pair<Label, Label>, std::int64_t> euler;
  bool operator==(const LabelTopology& o) const { return pieces == o.pieces && euler == o.euler; }
};

LabelTopology label_topology(const mesh::Mesh& m) {
  std::map<std::array<Index, 3>, std::vector<std::int64_t>> holders;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* t = m.cell_nodes(c);
    for (int i = 0; i < 4; ++i) {
      std::array<Index, 3> f{t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]};
      std::sort(f.begin(), f.end());
      holders[f].push_back(c);
    }
  }
  std::vector<std::int64_t> parent(static_cast<std::size_t>(m.num_cells()));
  for (std::size_t c = 0; c < parent.size(); ++c) parent[c] = static_cast<std::int64_t>(c);
  auto root = [&](std::int64_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::map<std::pair<Label, Label>, std::vector<std::array<Index, 3>>> surfaces;
  for (const auto& [f, cells] : holders) {
    const Label a = m.labels[cells[0]];
    const Label b = cells.size() > 1 ? m.labels[cells[1]] : Label{0};
    if (cells.size() > 1 && a == b) parent[root(cells[0])] = root(cells[1]);
    if (a != b) surfaces[{std::min(a, b), std::max(a, b)}].push_back(f);
  }
  LabelTopology out;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    if (root(c) == c) ++out.pieces[m.labels[c]];
  }
  for (const auto& [pair, triangles] : surfaces) {
    std::vector<Index> nodes;
    std::vector<std::array<Index, 2>> edges;
    for (const auto& f : triangles) {
      nodes.insert(nodes.end(), f.begin(), f.end());
      edges.push_back({f[0], f[1]});
      edges.push_back({f[0], f[2]});
      edges.push_back({f[1], f[2]});
    }
    std::sort(nodes.begin(), nodes.end());
    std::sort(edges.begin(), edges.end());
    const auto v = std::unique(nodes.begin(), nodes.end()) - nodes.begin();
    const auto e = std::unique(edges.begin(), edges.end()) - edges.begin();
    out.euler[pair] = v - e + static_cast<std::int64_t>(triangles.size());
  }
  return out;
}

// Edge collapses on a three-material marching mesh (bound 20 degrees, so many tets are
// bad): fewer tets stay bad than with relocation and flips alone, and what collapses must
// keep is kept: every label's pieces, every interface surface's Euler characteristic,
// conformity, positive tets, no unused node, label volumes within 1 %.
TEST(SliverRepair, CollapsesKeepLabelAndInterfaceTopology) {
  const image::LabelImage img = three_balls();
  pipeline::VoxelMeshOptions mo = marching(0);
  auto before = pipeline::mesh_label_image(img, mo);
  ASSERT_TRUE(before) << before.status().message();
  boundary::SliverRepairOptions o;
  o.below_deg = 20;
  RepairedTwice twice =
      repair_with_and_without(before->mesh, o, [](auto& less) { less.collapses = false; });
  const mesh::Mesh& m = twice.mesh;
  const boundary::SliverRepairReport* r = &twice.with;
  EXPECT_GT(r->collapses, 0);
  EXPECT_LT(r->bad_after, twice.without.bad_after);
  EXPECT_LT(m.num_points(), before->mesh.num_points());
  std::vector<char> used(static_cast<std::size_t>(m.num_points()), 0);
  for (const Index v : m.connectivity) used[v] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << "unused nodes";
  std::int64_t bad = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    ASSERT_GT(signed_volume(m, c), 0.0) << "tet " << c;
    if (min_dihedral(m, c) < o.below_deg) ++bad;
  }
  EXPECT_EQ(bad, r->bad_after);
  const LabelTopology tb = label_topology(before->mesh), ta = label_topology(m);
  EXPECT_EQ(ta.pieces, tb.pieces);
  EXPECT_EQ(ta.euler, tb.euler);
  EXPECT_GE(tb.euler.size(), 6u);  // 1|0 2|0 3|0 1|2 1|3 2|3
  EXPECT_TRUE(validate::check_conformity(m).ok());
  EXPECT_TRUE(m.check_invariants().ok());
  const auto vb = validate::compare_label_volumes(before->mesh, img);
  const auto va = validate::compare_label_volumes(m, img);
  for (const auto& [label, v] : vb) {
    EXPECT_NEAR(va.at(label).mesh / v.mesh, 1.0, 0.01) << "label " << label;
  }
}

TEST(SliverRepair, BadOptionsAreRefused) {
  boundary::SliverRepairOptions o;
  o.below_deg = 0;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o.below_deg = 60;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o.below_deg = 10;
  o.max_passes = 0;
  EXPECT_EQ(o.validate().code(), ErrorCode::kInvalidArgument);
  o.max_passes = 5;
  EXPECT_TRUE(o.validate());
  pipeline::VoxelMeshOptions hex;
  hex.sliver_repair = boundary::SliverRepairOptions{};
  auto refused = pipeline::mesh_label_image(testutil::blank(2, 2, 2), hex);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.status().code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh
