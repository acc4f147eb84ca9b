// The meniscus sweep (meniscus_mesh.h) and its tet splits (hex_split.h): volume against
// Pappus, orientation, conformity, quality, the closed ring, the thin inner rim, tags.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "voxmesh/quality/report.h"
#include "voxmesh/templates/hex_split.h"
#include "voxmesh/templates/meniscus_mesh.h"
#include "voxmesh/templates/surface_tags.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::templates {
namespace {

using voxel::ElementType;

// Roughly the default medial meniscus: 270 degrees, a section varying with the angle.
MeniscusParams varying_meniscus() {
  MeniscusParams m;
  m.angle_deg = 280;
  m.r_inner = {12, 0.8, -0.1};
  m.r_outer = {20, 1.0, -0.12};
  m.h_inner = {0.6, 0.1, -0.01};
  m.h_outer = {6.5, 0.4, -0.08};
  m.frame.origin = {-50.4, -4.2, -6.5};
  return m;
}

mesh::Mesh sweep(const MeniscusParams& m, const MeniscusMeshOptions& o = {},
                 MeniscusMeshInfo* info = nullptr) {
  auto r = mesh_meniscus(m, "medial_meniscus", 10, o, info);
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  return r ? std::move(*r) : mesh::Mesh{};
}

void expect_valid(const mesh::Mesh& m, double min_sj, double min_dihedral) {
  ASSERT_TRUE(m.check_invariants().is_ok()) << m.check_invariants().message();
  const auto conf = validate::check_conformity(m);
  EXPECT_TRUE(conf.ok()) << (conf.problems().empty() ? "" : conf.problems()[0]);
  const auto q = quality::measure_quality(m);
  EXPECT_EQ(q.total.inverted, 0);
  EXPECT_GT(q.total.min_volume, 0);
  if (q.total.hexes > 0) {
    EXPECT_GE(q.total.min_scaled_jacobian_corner, min_sj);
    EXPECT_GE(q.total.min_scaled_jacobian_gauss, min_sj);
  }
  if (q.total.tets > 0) {
    EXPECT_GE(q.total.min_dihedral_deg, min_dihedral);
  }
  const auto cov = surface_coverage(m);
  EXPECT_TRUE(cov.ok()) << cov.untagged << " untagged, " << cov.multiply_tagged << " in two sets, "
                        << cov.not_boundary << " not on the boundary";
  EXPECT_GT(cov.boundary_faces, 0);
}

double mesh_volume(const mesh::Mesh& m) { return quality::measure_quality(m).total.volume; }

TEST(MeniscusMesh, ConstantSectionVolumeIsPappusTimesSinDOverD) {
  // Trilinear slabs between node columns: Jacobian r sin(D) instead of r D, exactly.
  MeniscusParams m;  // constant section
  for (int nt : {8, 16, 64}) {
    MeniscusMeshOptions o;
    o.n_theta = nt;
    const mesh::Mesh hex = sweep(m, o);
    const double d = m.angle_rad() / nt;
    EXPECT_NEAR(mesh_volume(hex) / meniscus_volume_pappus(m), std::sin(d) / d, 1e-10) << nt;
  }
}

TEST(MeniscusMesh, VolumeConvergesToPappusAndIsWithinOnePercentAtTheDefaultSize) {
  const MeniscusParams m = varying_meniscus();
  const double pappus = meniscus_volume_pappus(m);
  double previous = 1;
  for (double size : {4.0, 2.0, 1.0, 0.5}) {
    MeniscusMeshOptions o;
    o.size_mm = size;
    const double err = std::abs(mesh_volume(sweep(m, o)) / pappus - 1);
    EXPECT_LT(err, previous) << size;
    previous = err;
    if (size == MeniscusMeshOptions{}.size_mm) {
      EXPECT_LT(err, 0.01);
    }
  }
  EXPECT_LT(previous, 0.001);
}

TEST(MeniscusMesh, PositiveConformingAndWellShaped) {
  MeniscusMeshInfo info;
  const mesh::Mesh hex = sweep(varying_meniscus(), {}, &info);
  EXPECT_FALSE(info.closed);
  EXPECT_EQ(info.rho0, 0);
  EXPECT_GE(info.n_height, 3);
  EXPECT_GE(info.n_radial, 4);
  EXPECT_EQ(info.n_theta % 2, 0);
  EXPECT_EQ(info.outward_view_faces, 0);
  EXPECT_EQ(hex.num_cells(),
            static_cast<std::int64_t>(info.n_theta) * info.n_radial * info.n_height);
  expect_valid(hex, 0.5, 0);
  // Every node carries (tau, rho, eta) in [0, 1] and lies on the solid's parametrisation.
  const auto* param = hex.point_data.find(kParamAttribute);
  ASSERT_NE(param, nullptr);
  EXPECT_EQ(param->components, 3);
  for (double v : param->real) {
    EXPECT_GE(v, 0);
    EXPECT_LE(v, 1);
  }
  EXPECT_EQ(hex.label_names.at(10), "medial_meniscus");
  ASSERT_EQ(hex.face_sets.size(), 6u);
  EXPECT_EQ(hex.face_sets[0].name, "MEDIAL_MENISCUS_FEMORAL");
  EXPECT_EQ(hex.face_sets[5].name, "MEDIAL_MENISCUS_HORN_END");
}

TEST(MeniscusMesh, TagsMatchTheParametricCoordinates) {
  const mesh::Mesh hex = sweep(varying_meniscus());
  const auto* param = hex.point_data.find(kParamAttribute);
  const auto* tags = hex.point_data.find(kSurfaceTagsAttribute);
  ASSERT_NE(tags, nullptr);
  // bit -> (param component, value)
  const int comp[6] = {2, 2, 1, 1, 0, 0};
  const double value[6] = {1, 0, 0, 1, 0, 1};
  for (std::int64_t n = 0; n < hex.num_points(); ++n)
    for (int b = 0; b < 6; ++b) {
      const bool on = std::abs(param->real[3 * n + comp[b]] - value[b]) < 1e-12;
      EXPECT_EQ(((tags->integer[n] >> b) & 1) != 0, on) << "node " << n << " bit " << b;
    }
}

TEST(MeniscusMesh, FullRingClosesWithoutDuplicatesOrHorns) {
  MeniscusParams m;
  m.angle_deg = 360;
  MeniscusMeshOptions o;
  o.n_theta = 31;  // rounded up to 32 (even, for tet5)
  MeniscusMeshInfo info;
  const mesh::Mesh hex = sweep(m, o, &info);
  EXPECT_TRUE(info.closed);
  EXPECT_EQ(info.n_theta, 32);
  EXPECT_EQ(hex.num_points(), 32LL * (info.n_radial + 1) * (info.n_height + 1));
  expect_valid(hex, 0.5, 0);
  EXPECT_EQ(validate::check_conformity(hex).duplicate_nodes, 0);
  EXPECT_EQ(hex.face_sets.size(), 4u);  // no horns
  for (const auto& s : hex.face_sets) EXPECT_EQ(s.name.find("HORN"), std::string::npos);
  m.h_inner = {2, 0, 0};
  o = {};
  o.balance_aspect = true;
  const mesh::Mesh balanced = sweep(m, o);
  for (auto type : {ElementType::kTet5, ElementType::kTet6}) {
    auto tets = split_hexahedra(balanced, type);
    ASSERT_TRUE(tets.is_ok()) << tets.status().message();
    expect_valid(*tets, 0, 15);
  }
}

TEST(MeniscusMesh, FullRingWhoseSectionDoesNotCloseIsRefused) {
  MeniscusParams m;
  m.angle_deg = 360;
  m.r_outer = {22, 0.1, 0};
  auto r = mesh_meniscus(m, "ring", 1, {});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("does not close"), std::string::npos);
}

TEST(MeniscusMesh, MirroredFrameKeepsVolumesPositive) {
  MeniscusParams m = varying_meniscus();
  m.frame.u = -Eigen::Vector3d::UnitX();  // left-handed
  ASSERT_TRUE(m.frame.mirrored());
  const mesh::Mesh hex = sweep(m);
  expect_valid(hex, 0.5, 0);
  EXPECT_NEAR(mesh_volume(hex) / meniscus_volume_pappus(m), 1, 0.01);
  for (auto type : {ElementType::kTet5, ElementType::kTet6}) {
    auto tets = split_hexahedra(hex, type);
    ASSERT_TRUE(tets.is_ok()) << tets.status().message();
    expect_valid(*tets, 0, 0.5);
  }
}

TEST(MeniscusMesh, TetSplitsConformKeepVolumeAndCarryTags) {
  // Balanced sizing (the tets' sweep): inner rim 0.6-0.8 mm high, outer 6.5-7 mm, so the
  // best aspect is sqrt(h_outer / h_inner) ~ 3.3: tet5 >= 15 deg, Kuhn's tet6 ~ 9 deg.
  MeniscusMeshOptions o;
  o.balance_aspect = true;
  const mesh::Mesh hex = sweep(varying_meniscus(), o);
  const double v = mesh_volume(hex);
  for (auto type : {ElementType::kTet5, ElementType::kTet6}) {
    auto tets = split_hexahedra(hex, type);
    ASSERT_TRUE(tets.is_ok()) << tets.status().message();
    EXPECT_EQ(tets->num_cells(), hex.num_cells() * (type == ElementType::kTet5 ? 5 : 6));
    expect_valid(*tets, 0, type == ElementType::kTet5 ? 15 : 8);
    // Curved (non-planar) quads: the split volume differs from the trilinear one a little.
    EXPECT_NEAR(mesh_volume(*tets) / v, 1, 1e-3);
    ASSERT_EQ(tets->face_sets.size(), hex.face_sets.size());
    for (std::size_t s = 0; s < hex.face_sets.size(); ++s) {
      EXPECT_EQ(tets->face_sets[s].name, hex.face_sets[s].name);
      EXPECT_EQ(tets->face_sets[s].faces.size(), 2 * hex.face_sets[s].faces.size());
      EXPECT_EQ(tets->node_sets[s].nodes, hex.node_sets[s].nodes);
    }
    ASSERT_NE(tets->point_data.find(kSurfaceTagsAttribute), nullptr);
    ASSERT_NE(tets->point_data.find(kParamAttribute), nullptr);
  }
}

TEST(MeniscusMesh, ZeroInnerHeightStartsTheRadialParametrisationInside) {
  MeniscusParams m;
  m.h_inner = {0, 0, 0};
  MeniscusMeshInfo info;
  const mesh::Mesh hex = sweep(m, {}, &info);
  EXPECT_GT(info.rho0, 0);
  EXPECT_LT(info.rho0, 0.05);
  expect_valid(hex, 0.5, 0);
  const auto conf = validate::check_conformity(hex);
  EXPECT_EQ(conf.degenerate_cells, 0);
  // The mesh plus the cut-off tip is the chord-corrected Pappus volume.
  const double d = m.angle_rad() / info.n_theta;
  EXPECT_NEAR(
      (mesh_volume(hex) / (std::sin(d) / d) + info.volume_cut_mm3) / meniscus_volume_pappus(m), 1,
      1e-6);
  EXPECT_LT(info.volume_cut_mm3 / meniscus_volume_pappus(m), 1e-3);
}

TEST(MeniscusMesh, BadOptionsAreRefused) {
  MeniscusMeshOptions o;
  o.size_mm = 0;
  EXPECT_FALSE(mesh_meniscus(MeniscusParams{}, "m", 1, o).is_ok());
  o = {};
  o.n_radial = -1;
  EXPECT_FALSE(mesh_meniscus(MeniscusParams{}, "m", 1, o).is_ok());
}

}  // namespace
}  // namespace voxmesh::templates
