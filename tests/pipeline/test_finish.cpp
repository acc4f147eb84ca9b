// The finishing stage on meshes from any producer: verification, repair strategies,
// quality targets, renumbering and the outcome.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "mesh/grid.h"
#include "voxmesh/boundary/shift_validity.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/order/bandwidth.h"
#include "voxmesh/pipeline/finish.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::pipeline {
namespace {

using mesh::testing::cube_grid;

image::LabelImage phantom(double voxel_mm) {
  validate::SpherePhantomOptions o;
  o.voxel_mm = voxel_mm;
  return validate::make_sphere_phantom(o).value();
}

TEST(Finish, ValidMeshIsDoneAndMeasured) {
  mesh::Mesh m = cube_grid(3, /*kuhn=*/true);
  auto r = finish_mesh(m, FinishOptions{});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->outcome, Outcome::kDone);
  EXPECT_TRUE(r->missed.empty());
  EXPECT_EQ(r->quality.total.tets, m.num_cells());
  EXPECT_NEAR(r->quality.total.volume, 27.0, 1e-12);
  EXPECT_EQ(r->bandwidth, order::bandwidth(m));
  EXPECT_EQ(r->bandwidth, r->bandwidth_before);
}

TEST(Finish, RepairStrategyRestoresInvalidCellsAndTheHandOverIsRemoved) {
  mesh::Mesh m = cube_grid(2, /*kuhn=*/true);
  m.point_data.set(mesh::Attribute::float64(boundary::kUnshiftedPositionAttribute, 3, m.points));
  m.points[3 * 13 + 0] += 5.0;  // drag the centre node far out: its tets invert
  FinishOptions o;
  o.repair = boundary::restore_unshifted_nodes;
  o.consumed_point_attributes = {boundary::kUnshiftedPositionAttribute};
  auto r = finish_mesh(m, o);
  ASSERT_TRUE(r);
  EXPECT_GT(r->cells_invalid_before_repair, 0);
  EXPECT_EQ(r->outcome, Outcome::kDone);
  EXPECT_EQ(r->repair_rounds, 1);
  EXPECT_GE(r->nodes_repaired, 1);
  EXPECT_EQ(r->quality.total.inverted, 0);
  EXPECT_EQ(m.point(13)[0], 1.0);
  EXPECT_TRUE(m.point_data.empty());
}

TEST(Finish, InvalidWithoutRepairFails) {
  mesh::Mesh m = cube_grid(2, /*kuhn=*/true);
  m.points[3 * 13 + 0] += 5.0;
  auto r = finish_mesh(m, FinishOptions{});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->outcome, Outcome::kFailed);
  ASSERT_EQ(r->missed.size(), 1u);
  EXPECT_NE(r->missed[0].find("non-positive"), std::string::npos);
}

TEST(Finish, StrategyThatCannotHelpEndsTheLoop) {
  mesh::Mesh m = cube_grid(2, /*kuhn=*/true);
  m.points[3 * 13 + 0] += 5.0;
  int calls = 0;
  FinishOptions o;
  o.repair = [&](mesh::Mesh&, const std::vector<std::int64_t>&) -> std::int64_t {
    ++calls;
    return 0;
  };
  auto r = finish_mesh(m, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(r->outcome, Outcome::kFailed);
  EXPECT_EQ(r->repair_rounds, 0);
}

TEST(Finish, MissedTargetsAreNamed) {
  mesh::Mesh tets = cube_grid(2, /*kuhn=*/true);  // Kuhn tets: smallest dihedral 45
  FinishOptions o;
  o.targets.min_dihedral_deg = 50;
  auto r = finish_mesh(tets, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->outcome, Outcome::kTargetMissed);
  ASSERT_EQ(r->missed.size(), 1u);
  EXPECT_NE(r->missed[0].find("dihedral angle 45 degrees"), std::string::npos) << r->missed[0];
  o.targets.min_dihedral_deg = 44;
  EXPECT_EQ(finish_mesh(tets, o)->outcome, Outcome::kDone);

  mesh::Mesh hexes = cube_grid(2);
  hexes.points[3 * 13 + 0] += 0.3;  // shear the centre node: scaled Jacobian < 1
  hexes.points[3 * 13 + 1] += 0.3;
  FinishOptions h;
  h.targets.min_scaled_jacobian = 0.99;
  auto rh = finish_mesh(hexes, h);
  ASSERT_TRUE(rh);
  EXPECT_EQ(rh->outcome, Outcome::kTargetMissed);
  EXPECT_NE(rh->missed[0].find("scaled Jacobian"), std::string::npos);
}

TEST(Finish, OptionAndInvariantErrors) {
  mesh::Mesh m = cube_grid(1);
  FinishOptions o;
  o.targets.min_dihedral_deg = 80;
  EXPECT_EQ(finish_mesh(m, o).status().code(), ErrorCode::kInvalidArgument);
  o = {};
  o.targets.min_scaled_jacobian = 1.5;
  EXPECT_EQ(finish_mesh(m, o).status().code(), ErrorCode::kInvalidArgument);
  mesh::Mesh broken = m;
  broken.labels.push_back(1);
  EXPECT_EQ(finish_mesh(broken, FinishOptions{}).status().code(), ErrorCode::kInternal);
  EXPECT_EQ(parse_renumbering("rcm").value(), Renumbering::kReverseCuthillMcKee);
  EXPECT_EQ(parse_renumbering("amd").status().code(), ErrorCode::kInvalidArgument);
}

TEST(Finish, ReverseCuthillMcKeeRepairsAScrambledNumbering) {
  mesh::Mesh m = cube_grid(8, /*kuhn=*/true);
  const mesh::Mesh original = m;
  std::vector<Index> scramble(static_cast<std::size_t>(m.num_points()));
  std::iota(scramble.begin(), scramble.end(), 0);
  std::shuffle(scramble.begin(), scramble.end(), std::mt19937(7));
  ASSERT_TRUE(mesh::permute_nodes(m, scramble).is_ok());
  FinishOptions o;
  o.renumbering = Renumbering::kReverseCuthillMcKee;
  auto r = finish_mesh(m, o);
  ASSERT_TRUE(r);
  // The slice order of a 9^3 lattice has bandwidth 9*9 + 9 + 2 = 92; RCM must come close
  // from a random start, which is near the node count.
  EXPECT_GT(r->bandwidth_before, 500);
  EXPECT_LE(r->bandwidth, 140);
  EXPECT_EQ(r->bandwidth, order::bandwidth(m));
  EXPECT_NEAR(r->quality.total.volume, 512.0, 1e-9);
  // Same cells, same positions: only the ids changed.
  for (std::int64_t c = 0; c < m.num_cells(); ++c)
    for (int i = 0; i < 4; ++i)
      for (int d = 0; d < 3; ++d)
        EXPECT_EQ(m.point(m.cell_nodes(c)[i])[d], original.point(original.cell_nodes(c)[i])[d]);
}

TEST(VoxelPath, ShiftedMeshHandsNoInternalAttributeOn) {
  image::LabelImage im = phantom(8.0);
  VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet5;
  o.shift.surface_factor = o.shift.interface_factor = 0.3;
  auto r = mesh_label_image(im, o);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->report.finish.outcome, Outcome::kDone);
  EXPECT_TRUE(r->mesh.point_data.empty());
  EXPECT_GT(r->report.shift.surface_nodes_shifted, 0);
}

TEST(VoxelPath, RcmNeverWorsensTheSliceOrderMuch) {
  image::LabelImage im = phantom(6.0);
  VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet5;
  auto keep = mesh_label_image(im, o);
  o.renumbering = Renumbering::kReverseCuthillMcKee;
  auto rcm = mesh_label_image(im, o);
  ASSERT_TRUE(keep && rcm);
  EXPECT_EQ(rcm->report.finish.bandwidth_before, keep->report.finish.bandwidth);
  EXPECT_LE(rcm->report.finish.bandwidth, keep->report.finish.bandwidth * 3 / 2);
  EXPECT_EQ(rcm->report.finish.quality.total.volume, keep->report.finish.quality.total.volume);
}

}  // namespace
}  // namespace voxmesh::pipeline
