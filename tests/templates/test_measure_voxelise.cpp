// measure_shape (volume, area, bounding box by ray quadrature) and voxelise (label images
// of templates, overlaps, size guard), on menisci with known volume and area.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "util/synthetic.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/templates/measure.h"
#include "voxmesh/templates/parameters.h"
#include "voxmesh/templates/template.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::templates {
namespace {

// A half ring of constant trapezoidal section (10..20 mm, heights 2 and 6): every face's
// area in closed form.
MeniscusParams half_ring() {
  MeniscusParams m;
  m.angle_deg = 180;
  m.r_inner = {10, 0, 0};
  m.r_outer = {20, 0, 0};
  m.h_inner = {2, 0, 0};
  m.h_outer = {6, 0, 0};
  return m;
}

double half_ring_area() {
  const double bottom = M_PI / 2 * (400 - 100);
  const double inner = M_PI * 10 * 2, outer = M_PI * 20 * 6;
  const double top = M_PI * std::sqrt(100.0 + 16.0) * 15;  // Pappus: length x path of centroid
  const double horns = 2 * (10 * (2 + 6) / 2.0);
  return bottom + inner + outer + top + horns;
}

Template as_template(const MeniscusParams& m, const std::string& name, Label label) {
  Template t;
  t.name = name;
  t.label = label;
  t.params = m;
  return t;
}

std::string default_templates_dir() { return std::string(VOXMESH_TEST_DATA) + "/../../templates"; }

TEST(Measure, HalfRingVolumeAreaAndBox) {
  auto shape = make_params_shape(half_ring());
  auto r = measure_shape(*shape);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const double v = meniscus_volume_pappus(half_ring());
  EXPECT_NEAR(r->volume_mm3, v, 1e-3 * v);
  EXPECT_NEAR(r->area_mm2, half_ring_area(), 2e-3 * half_ring_area());
  EXPECT_EQ(r->grid_step_mm, 0.2);
  // The solid spans x in [-20, 20], y in [0, 20], z in [0, 6].
  EXPECT_NEAR(r->bounding_box.lo.x(), -20, 0.2);
  EXPECT_NEAR(r->bounding_box.hi.x(), 20, 0.2);
  EXPECT_NEAR(r->bounding_box.lo.y(), 0, 0.2);
  EXPECT_NEAR(r->bounding_box.hi.y(), 20, 0.2);
  EXPECT_NEAR(r->bounding_box.lo.z(), 0, 0.2);
  EXPECT_NEAR(r->bounding_box.hi.z(), 6, 0.2);
  std::printf(
      "[ measure ] half ring: volume %.3f (Pappus %.3f), area %.3f (exact %.3f) mm^2, "
      "%lld rays\n",
      r->volume_mm3, v, r->area_mm2, half_ring_area(), static_cast<long long>(r->rays));
}

// Theta = 360 with a constant section: a torus of trapezoidal section, no horns.
TEST(Measure, FullRingArea) {
  MeniscusParams m = half_ring();
  m.angle_deg = 360;
  const double exact =
      2 * (half_ring_area() - 2 * (10 * (2 + 6) / 2.0));  // twice the half ring, less horns
  auto r = measure_shape(*make_params_shape(m));
  ASSERT_TRUE(r.is_ok());
  EXPECT_NEAR(r->area_mm2, exact, 1e-3 * exact);
  EXPECT_NEAR(r->volume_mm3, meniscus_volume_pappus(m), 1e-3 * meniscus_volume_pappus(m));
  std::printf("[ measure ] full ring: area %.3f (exact %.3f) mm^2\n", r->area_mm2, exact);
}

TEST(Measure, InvariantUnderRigidAndScalesWithSimilarity) {
  const Template t = as_template(half_ring(), "m", 1);
  Eigen::Affine3d a = Eigen::Translation3d(-40, 10, 5) *
                      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()) *
                      Eigen::Scaling(1.5);
  const Template moved = transformed(t, a);
  const auto& mm = std::get<MeniscusParams>(moved.params);
  EXPECT_NEAR(mm.r_outer[0], 30, 1e-12);
  EXPECT_NEAR(mm.angle_deg, 180, 1e-12);
  EXPECT_NEAR(meniscus_volume_pappus(mm), std::pow(1.5, 3) * meniscus_volume_pappus(half_ring()),
              1e-9);
  EXPECT_TRUE(mm.frame.validate().is_ok());
  MeasureOptions o;
  o.grid_step_mm = 0.3;
  auto r = measure_shape(*make_shape(moved), o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_NEAR(r->area_mm2, 2.25 * half_ring_area(), 3e-3 * 2.25 * half_ring_area());
  EXPECT_NEAR(r->volume_mm3, std::pow(1.5, 3) * meniscus_volume_pappus(half_ring()),
              1e-3 * std::pow(1.5, 3) * meniscus_volume_pappus(half_ring()));
  // A point maps as the affine says.
  const Eigen::Vector3d local(15 * std::cos(1.0), 15 * std::sin(1.0), 1);
  EXPECT_TRUE(make_shape(moved)->inside(a * local));
}

TEST(Measure, OptionsAreValidated) {
  MeasureOptions o;
  o.grid_step_mm = 0;
  EXPECT_FALSE(measure_shape(*make_params_shape(half_ring()), o).is_ok());
}

// The half ring in an oblique frame: in an axis-aligned one its flat bottom would lie in a
// plane of voxel centres (a tie that the closed inside test gives to the solid: +3 %).
TEST(Voxelise, HalfRingVolumeWithinOnePercent) {
  Template t = as_template(half_ring(), "m", 7);
  t = transformed(t, Eigen::Translation3d(0.3, -0.2, 0.1) *
                         Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()) *
                         Eigen::Affine3d::Identity());
  const std::vector<Template> ts = {t};
  const double v = meniscus_volume_pappus(half_ring());
  for (int k : {1, 2}) {
    VoxeliseOptions o;
    o.voxel_mm = 0.25;
    o.supersample = k;
    auto r = voxelise(ts, o);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    const double vox = static_cast<double>(r->voxel_counts.at(7)) * std::pow(0.25, 3);
    EXPECT_NEAR(vox, v, 0.01 * v) << k;
    EXPECT_EQ(r->overlap_samples, 0);
    std::printf("[ voxelise ] half ring 0.25 mm K=%d: %.3f vs %.3f mm^3 (%+.3f %%)\n", k, vox, v,
                100 * (vox - v) / v);
  }
}

TEST(Voxelise, OverlapsAreCountedPerPairNotOverwritten) {
  MeniscusParams b = half_ring();
  b.frame.origin = {5, 0, 0};  // overlaps the first
  const std::vector<Template> ts = {as_template(half_ring(), "a", 3), as_template(b, "b", 2)};
  VoxeliseOptions o;
  o.voxel_mm = 0.5;
  auto r = voxelise(ts, o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_GT(r->overlap_samples, 0);
  ASSERT_EQ(r->overlap_pairs.size(), 1u);
  EXPECT_EQ(r->overlap_pairs.begin()->first, std::make_pair(Label{2}, Label{3}));
  EXPECT_EQ(r->overlap_pairs.begin()->second, r->overlap_samples);
  // The overlap went to the first template (label 3).
  const Eigen::Vector3d p(17, 0.5, 1);  // inside both
  ASSERT_TRUE(make_shape(ts[0])->inside(p) && make_shape(ts[1])->inside(p));
  const Eigen::Vector3d idx = r->image.geometry().physical_to_index(p);
  EXPECT_EQ(r->image.at(std::lround(idx.x()), std::lround(idx.y()), std::lround(idx.z())), 3);
}

TEST(Voxelise, ProvidedGeometryIsUsed) {
  const Template t = as_template(half_ring(), "m", 4);
  auto g = image::ImageGeometry::create(
      {120, 70, 30}, Eigen::Vector3d(0.4, 0.4, 0.3), Eigen::Vector3d(-22, -3, -1),
      Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  ASSERT_TRUE(g.is_ok());
  VoxeliseOptions o;
  o.supersample = 2;
  auto r = voxelise({t}, *g, o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_EQ(r->image.size(), g->size());
  const double vox = static_cast<double>(r->voxel_counts.at(4)) * g->voxel_volume();
  const double v = meniscus_volume_pappus(half_ring());
  EXPECT_NEAR(vox, v, 0.02 * v);
}

TEST(Voxelise, TooLargeGridIsRefusedWithItsSize) {
  VoxeliseOptions o;
  o.voxel_mm = 0.001;
  auto r = voxelise({as_template(half_ring(), "m", 1)}, o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kTooLarge);
  EXPECT_NE(r.status().message().find(" x "), std::string::npos) << r.status().message();
  o.voxel_mm = 0.5;
  o.supersample = 0;
  EXPECT_EQ(voxelise({as_template(half_ring(), "m", 1)}, o).status().code(),
            ErrorCode::kInvalidArgument);
}

TEST(Voxelise, Deterministic) {
  const std::vector<Template> ts = {as_template(half_ring(), "m", 7)};
  VoxeliseOptions o;
  o.voxel_mm = 0.4;
  o.supersample = 2;
  auto a = voxelise(ts, o);
  auto b = voxelise(ts, o);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_EQ(a->image.labels(), b->image.labels());
  EXPECT_EQ(a->image.geometry().origin(), b->image.geometry().origin());
}

// The default menisci (templates/*.json): voxelised at 0.25 mm within 1 % of Pappus, with
// the centre rule and with 2^3 sub-samples.
TEST(Voxelise, DefaultMenisciWithinOnePercentAtQuarterMillimetre) {
  for (const char* name : {"medial_meniscus.json", "lateral_meniscus.json"}) {
    const std::string path = default_templates_dir() + "/" + name;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not there yet";
    auto ts = read_templates(path);
    ASSERT_TRUE(ts.is_ok()) << ts.status().message();
    const double v = meniscus_volume_pappus(std::get<MeniscusParams>((*ts)[0].params));
    for (int k : {1, 2}) {
      VoxeliseOptions o;
      o.voxel_mm = 0.25;
      o.supersample = k;
      auto r = voxelise(*ts, o);
      ASSERT_TRUE(r.is_ok()) << r.status().message();
      const double vox =
          static_cast<double>(r->voxel_counts.at((*ts)[0].label)) * std::pow(0.25, 3);
      EXPECT_NEAR(vox, v, 0.01 * v) << name << " K=" << k;
      std::printf("[ voxelise ] %s 0.25 mm K=%d: %.2f vs Pappus %.2f mm^3 (%+.3f %%)\n", name, k,
                  vox, v, 100 * (vox - v) / v);
    }
  }
}

}  // namespace
}  // namespace voxmesh::templates

namespace voxmesh::templates {
namespace {

TEST(Measure, Deterministic) {
  auto shape = make_params_shape(half_ring());
  MeasureOptions o;
  o.grid_step_mm = 0.4;
  auto a = measure_shape(*shape, o);
  auto b = measure_shape(*shape, o);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_EQ(a->volume_mm3, b->volume_mm3);
  EXPECT_EQ(a->area_mm2, b->area_mm2);
  EXPECT_EQ(a->crossings, b->crossings);
}

// The default menisci on the pymskt knee's own grid (oblique, 0.36 x 0.36 x 0.7 mm): the
// Dice against the segmentation the defaults were measured from is the one the authoring
// script reports (same inside test, same LPS frame), so frames and conventions agree.
TEST(Voxelise, DefaultMenisciOnTheSegmentationGrid) {
  const std::string knee = std::string(VOXMESH_SHARED_DATA) + "/knee/pymskt_right_knee_labels.nrrd";
  if (!std::filesystem::exists(knee)) GTEST_SKIP() << "no shared data";
  auto seg = io::read_label_image(knee);
  ASSERT_TRUE(seg.is_ok()) << seg.status().message();
  for (const char* name : {"medial_meniscus.json", "lateral_meniscus.json"}) {
    auto ts = read_templates(default_templates_dir() + "/" + name);
    ASSERT_TRUE(ts.is_ok()) << ts.status().message();
    auto r = voxelise(*ts, seg->geometry(), VoxeliseOptions{});
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    const Label l = (*ts)[0].label;
    std::int64_t both = 0, a = 0, b = 0;
    for (std::size_t i = 0; i < seg->labels().size(); ++i) {
      const bool s = seg->labels()[i] == l, t = r->image.labels()[i] == l;
      both += s && t;
      a += s;
      b += t;
    }
    const double dice = 2.0 * static_cast<double>(both) / static_cast<double>(a + b);
    std::printf("[ voxelise ] %s on the pymskt grid: Dice %.4f\n", name, dice);
    EXPECT_GT(dice, 0.75) << name;
  }
}

}  // namespace
}  // namespace voxmesh::templates
