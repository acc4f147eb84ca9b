#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "template_test_util_b.h"
#include "voxmesh/templates/bones.h"
#include "voxmesh/templates/measure.h"
#include "voxmesh/templates/parameters.h"
#include "voxmesh/templates/template.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::templates {
namespace {

using testing_b::default_json;

FemurParams default_femur() {
  auto p = parse_femur(default_json("distal_femur"), {"distal_femur.json", ""});
  EXPECT_TRUE(p) << p.status().message();
  return *p;
}

TibiaParams default_tibia() {
  auto p = parse_tibia(default_json("proximal_tibia"), {"proximal_tibia.json", ""});
  EXPECT_TRUE(p) << p.status().message();
  return *p;
}

TEST(Femur, DefaultParsesAndInsideIsExact) {
  const FemurParams p = default_femur();
  EXPECT_TRUE(p.frame.mirrored());  // a right knee in LPS with x medial
  // Known sides, local coordinates.
  EXPECT_TRUE(femur_inside_local(p, {19, 0, 0}));       // medial condyle centre
  EXPECT_TRUE(femur_inside_local(p, {-23, 0, -16.9}));  // just inside the lateral's bottom
  EXPECT_FALSE(femur_inside_local(p, {-23, 0, -17.1}));
  // Medial condyle boundary along y: |0|^6 + (y/20)^2 = 1.
  EXPECT_TRUE(femur_inside_local(p, {19, -20 + 1e-9, 0}));
  EXPECT_FALSE(femur_inside_local(p, {19, -20 - 1e-9, 0}));
  // Superellipsoid in x: at x - cx = 0.9 a: 0.9^6 = 0.531 -> |y| < 20 sqrt(0.469).
  EXPECT_TRUE(femur_inside_local(p, {19 + 14.4, -20 * std::sqrt(1 - std::pow(0.9, 6)) + 1e-9, 0}));
  EXPECT_FALSE(femur_inside_local(p, {19 + 14.4, -20 * std::sqrt(1 - std::pow(0.9, 6)) - 1e-9, 0}));
  // The notch: between the condyles, behind and below the axis.
  EXPECT_FALSE(femur_inside_local(p, {-4, -12, -12}));
  // The groove: at its centre x the trochlea's front is cut at y = gy - r = 37.
  EXPECT_TRUE(femur_inside_local(p, {-2, 36.99, 12}));
  EXPECT_FALSE(femur_inside_local(p, {-2, 37.01, 12}));
  // Shaft: inside at its top centre, outside above the cut.
  EXPECT_TRUE(femur_inside_local(p, {-2.9, 21, 54.99}));
  EXPECT_FALSE(femur_inside_local(p, {-2.9, 21, 55.01}));
  // World and local agree through the frame.
  auto shape = make_femur_shape(p);
  EXPECT_TRUE(shape->inside(p.frame.to_world({19, 0, 0})));
  EXPECT_NEAR(p.frame.to_world({0, 0, 0}).x(), -72.0, 1e-12);
}

TEST(Femur, LevelSignMatchesInsideAndBoundsContain) {
  const FemurParams p = default_femur();
  auto shape = make_femur_shape(p);
  const Box b = shape->bounds();
  std::mt19937 rng(7);
  int disagree = 0, inside = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d w;
    for (int k = 0; k < 3; ++k) {
      w[k] = std::uniform_real_distribution<double>(b.lo[k] - 5, b.hi[k] + 5)(rng);
    }
    const bool in = shape->inside(w);
    inside += in;
    if (in != (shape->level(w) <= 0)) ++disagree;
    if (in) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(w[k], b.lo[k]);
        ASSERT_LE(w[k], b.hi[k]);
      }
    }
  }
  EXPECT_GT(inside, n / 20);
  EXPECT_EQ(disagree, 0);
}

TEST(Femur, JsonRoundTrip) {
  const FemurParams p = default_femur();
  nlohmann::json j = femur_to_json(p);
  j["name"] = "x";
  auto q = parse_femur(j, {"rt.json", ""});
  ASSERT_TRUE(q) << q.status().message();
  EXPECT_EQ(femur_to_json(*q), femur_to_json(p));
  // Without the groove.
  j.erase("groove");
  auto r = parse_femur(j, {"rt.json", ""});
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->has_groove);
  EXPECT_TRUE(femur_inside_local(*r, {-2, 37.01, 12}));
}

void expect_error(const nlohmann::json& j, const std::string& fragment, bool femur = true) {
  Status s =
      femur ? parse_femur(j, {"f.json", ""}).status() : parse_tibia(j, {"t.json", ""}).status();
  EXPECT_FALSE(s.is_ok()) << fragment;
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(s.message().find(fragment), std::string::npos) << s.message();
}

TEST(Femur, SchemaErrorsNameTheKey) {
  const nlohmann::json base = default_json("distal_femur");
  {
    auto j = base;
    j["condyle_medial"]["radii"][1] = -1;
    expect_error(j, "f.json: condyle_medial.radii[1]: must be > 0");
  }
  {
    auto j = base;
    j["condyle_lateral"]["exponent"] = 1.5;
    expect_error(j, "condyle_lateral.exponent: must be in [2, 20]");
  }
  {
    auto j = base;
    j["shaft"]["z_top"] = 10;
    expect_error(j, "shaft.z_top: must be > z_bottom");
  }
  {
    auto j = base;
    j["condyle_medial"]["radii"][0] = 40;
    expect_error(j, "the condyles overlap");
  }
  {
    auto j = base;
    j["condyle_medial"]["center"][0] = -5;
    expect_error(j, "condyle_medial.center[0]: the medial condyle must lie at x > 0");
  }
  {
    auto j = base;
    j["trochlea"]["radii"] = {1, 2};
    expect_error(j, "trochlea.radii: expected an array of 3 numbers");
  }
  {
    auto j = base;
    j["groove"]["radius"] = 0;
    expect_error(j, "groove.radius: must be > 0");
  }
  {
    auto j = base;
    j["shaft"].erase("radii_top");
    expect_error(j, "shaft: missing key 'radii_top'");
  }
  {
    auto j = base;
    j["condyle_medal"] = j["condyle_medial"];
    expect_error(j, "unknown key 'condyle_medal'");
  }
  {
    auto j = base;
    j["frame"]["axes"][0] = {1, 1, 0};
    expect_error(j, "frame.axes: axis u is not a unit vector");
  }
}

TEST(Tibia, DefaultParsesAndInsideIsExact) {
  const TibiaParams p = default_tibia();
  // Plateau top is z = 0 outside the compartments.
  EXPECT_TRUE(tibia_inside_local(p, {0, 20, -1e-9}));
  EXPECT_FALSE(tibia_inside_local(p, {0, 20, 1e-9}));
  // Medial dish centre at depth 1.5.
  EXPECT_TRUE(tibia_inside_local(p, {19, 0, -1.5 - 1e-9}));
  EXPECT_FALSE(tibia_inside_local(p, {19, 0, -1.5 + 1e-9}));
  EXPECT_NEAR(p.plateau_top(19, 0), -1.5, 1e-15);
  EXPECT_NEAR(p.plateau_top(19 + 7, 0), -1.5 * 0.75, 1e-12);
  // The eminence rises above the plateau.
  EXPECT_TRUE(tibia_inside_local(p, {0, 1, 6.49}));
  EXPECT_FALSE(tibia_inside_local(p, {0, 1, 6.51}));
  // Shaft cut at its bottom.
  EXPECT_TRUE(tibia_inside_local(p, {2.5, 3.4, -60.09}));
  EXPECT_FALSE(tibia_inside_local(p, {2.5, 3.4, -60.11}));
  // Plateau rim: the superellipse.
  EXPECT_TRUE(tibia_inside_local(p, {34.49, 0, -5}));
  EXPECT_FALSE(tibia_inside_local(p, {34.51, 0, -5}));
  auto shape = make_tibia_shape(p);
  const Box b = shape->bounds();
  std::mt19937 rng(3);
  int disagree = 0;
  for (int i = 0; i < 100000; ++i) {
    Eigen::Vector3d w;
    for (int k = 0; k < 3; ++k) {
      w[k] = std::uniform_real_distribution<double>(b.lo[k] - 5, b.hi[k] + 5)(rng);
    }
    if (shape->inside(w) != (shape->level(w) <= 0)) ++disagree;
  }
  EXPECT_EQ(disagree, 0);
}

TEST(Tibia, JsonRoundTripAndErrors) {
  const TibiaParams p = default_tibia();
  nlohmann::json j = tibia_to_json(p);
  auto q = parse_tibia(j, {"rt.json", ""});
  ASSERT_TRUE(q) << q.status().message();
  EXPECT_EQ(tibia_to_json(*q), j);
  const nlohmann::json base = default_json("proximal_tibia");
  {
    auto k = base;
    k["compartment_medial"]["depth"] = 20;
    expect_error(k, "compartment_medial.depth: must be in [0, plateau thickness", false);
  }
  {
    auto k = base;
    k["compartment_lateral"]["radii"] = {30, 16};
    expect_error(k, "compartment_lateral.radii: the compartment's rim leaves the plateau", false);
  }
  {
    auto k = base;
    k["compartment_medial"]["center"][0] = -18;
    expect_error(k, "the compartments overlap or lie on the wrong sides", false);
  }
  {
    auto k = base;
    k["plateau"]["z_bottom"] = 1;
    expect_error(k, "plateau.z_bottom: must be < 0", false);
  }
  {
    auto k = base;
    k["plateau"]["exponent"] = "two";
    expect_error(k, "plateau.exponent: expected a number, got a string", false);
  }
  {
    auto k = base;
    k["shaft"]["z_top"] = -30;
    expect_error(k, "shaft.z_top: the shaft must reach into the plateau", false);
  }
  {
    auto k = base;
    k["eminence"]["radii"][2] = 0;
    expect_error(k, "eminence.radii[2]: must be > 0", false);
  }
}

TEST(Bones, ParamRefsAndScaling) {
  FemurParams f = default_femur();
  auto refs = femur_param_refs(&f);
  EXPECT_EQ(refs.size(), 7u * 3 + 3 + 10);
  EXPECT_EQ(refs[0].key, "condyle_medial.center[0]");
  const double r1 = f.condyle_medial.radii[1];
  const double n = f.condyle_medial.exponent;
  scale_param_refs(refs, 1.1);
  EXPECT_DOUBLE_EQ(f.condyle_medial.radii[1], 1.1 * r1);
  EXPECT_DOUBLE_EQ(f.condyle_medial.exponent, n);
  EXPECT_TRUE(f.validate());
  TibiaParams t = default_tibia();
  auto trefs = tibia_param_refs(&t);
  EXPECT_EQ(trefs.size(), 2u + 2 + 1 + 1 + 2 * 5 + 6 + 10);
  for (const ParamRef& r : trefs) EXPECT_TRUE(std::isfinite(*r.value)) << r.key;
}

}  // namespace
}  // namespace voxmesh::templates

namespace voxmesh::templates {
namespace {

// Volumes of the default bones: quadrature of the exact solid (measure_shape) against the
// voxel count at 0.25 mm (voxel centres), and the template files read through the generic
// reader with their parameters and similarity transforms.
TEST(Bones, DefaultsVoxeliseWithinOnePercentAtQuarterMillimetre) {
  for (const char* stem : {"distal_femur", "proximal_tibia"}) {
    auto ts = read_templates(testing_b::templates_dir() + "/" + stem + ".json");
    ASSERT_TRUE(ts) << ts.status().message();
    ASSERT_EQ(ts->size(), 1u);
    auto shape = make_shape((*ts)[0]);
    auto m = measure_shape(*shape);
    ASSERT_TRUE(m) << m.status().message();
    VoxeliseOptions o;
    o.voxel_mm = 0.25;
    auto r = voxelise(*ts, o);
    ASSERT_TRUE(r) << r.status().message();
    const double vox = static_cast<double>(r->voxel_counts.at((*ts)[0].label)) * std::pow(0.25, 3);
    std::printf(
        "[ bones ] %s: analytic (quadrature) %.1f mm^3, voxelised 0.25 mm %.1f (%+.3f%%), "
        "area %.1f mm^2\n",
        stem, m->volume_mm3, vox, 100 * (vox / m->volume_mm3 - 1), m->area_mm2);
    EXPECT_NEAR(vox / m->volume_mm3, 1.0, 0.01);
  }
}

TEST(Bones, GenericTemplateApi) {
  auto ts = read_templates(testing_b::templates_dir() + "/distal_femur.json");
  ASSERT_TRUE(ts) << ts.status().message();
  Template t = (*ts)[0];
  EXPECT_STREQ(template_type_name(t.params), "femur");
  EXPECT_EQ(t.label, 5);
  // JSON round trip through the generic writer and reader.
  auto back = parse_template(template_to_json(t), {"rt.json", ""}, testing_b::templates_dir());
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(template_to_json(*back), template_to_json(t));
  // Shape parameters: values, bounds, set back, refused when degenerate.
  auto sp = shape_parameters(t);
  ASSERT_EQ(sp.size(), femur_param_refs(&std::get<FemurParams>(t.params)).size());
  std::vector<double> values;
  for (const auto& p : sp) {
    EXPECT_LE(p.lower, p.value) << p.key;
    EXPECT_GE(p.upper, p.value) << p.key;
    values.push_back(p.value);
  }
  EXPECT_EQ(sp[4].key, "condyle_medial.radii[1]");
  values[4] += 1.0;
  ASSERT_TRUE(set_shape_parameters(&t, values));
  EXPECT_DOUBLE_EQ(std::get<FemurParams>(t.params).condyle_medial.radii[1], sp[4].value + 1.0);
  values[4] = -1;
  const Status bad = set_shape_parameters(&t, values);
  EXPECT_FALSE(bad.is_ok());
  EXPECT_NE(bad.message().find("condyle_medial.radii[1]"), std::string::npos) << bad.message();
  // A similarity moves the frame and scales the lengths, not the exponents.
  const FemurParams before = std::get<FemurParams>(t.params);
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.linear() = 1.1 * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  a.translation() = Eigen::Vector3d(5, -2, 1);
  const Template moved = transformed(t, a);
  const FemurParams& after = std::get<FemurParams>(moved.params);
  EXPECT_NEAR(after.condyle_medial.radii[1], 1.1 * before.condyle_medial.radii[1], 1e-12);
  EXPECT_EQ(after.condyle_medial.exponent, before.condyle_medial.exponent);
  const Eigen::Vector3d local(19, 0, -5);
  EXPECT_TRUE((after.frame.to_world(1.1 * local) - a * before.frame.to_world(local)).norm() < 1e-9);
  auto ms = make_shape(moved);
  auto bs = make_shape(t);
  EXPECT_EQ(ms->inside(a * before.frame.to_world({-23, 0, -16.9})), true);
  EXPECT_EQ(bs->inside(before.frame.to_world({-23, 0, -16.9})), true);
}

TEST(Bones, KneeFileListsTheDefaults) {
  const std::string knee = testing_b::templates_dir() + "/default_right_knee.json";
  for (const char* m : {"medial_meniscus.json", "lateral_meniscus.json"}) {
    if (!std::filesystem::exists(testing_b::templates_dir() + "/" + m)) {
      GTEST_SKIP() << m << " not there yet";
    }
  }
  auto ts = read_templates(knee);
  ASSERT_TRUE(ts) << ts.status().message();
  std::map<Label, std::string> labels;
  for (const auto& t : *ts) labels[t.label] = t.name;
  const std::map<Label, std::string> expected = {
      {1, "femoral_cartilage"}, {2, "medial_tibial_cartilage"}, {3, "lateral_tibial_cartilage"},
      {5, "distal_femur"},      {6, "proximal_tibia"},          {9, "lateral_meniscus"},
      {10, "medial_meniscus"}};
  EXPECT_EQ(labels, expected);
}

}  // namespace
}  // namespace voxmesh::templates
