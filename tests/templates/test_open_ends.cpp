// Open ends (open_ends.h): a bone's shaft cut moved past the frustum continues it as a
// cylinder of the end's section, moved inside it shortens it with the rest unchanged, and
// the keys round-trip through JSON.
#include <gtest/gtest.h>

#include <random>

#include "template_test_util_b.h"
#include "voxmesh/templates/open_ends.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {
namespace {

Template default_template(const std::string& name) {
  auto list = read_templates(testing_b::templates_dir() + "/" + name + ".json");
  EXPECT_TRUE(list) << list.status().message();
  return (*list)[0];
}

// Random local points in a box around the shaft, inside tests compared.
int differing_points(const Template& a, const Template& b, double z_lo, double z_hi) {
  auto sa = make_shape(a), sb = make_shape(b);
  const Frame& frame = std::get_if<FemurParams>(&a.params) ? std::get<FemurParams>(a.params).frame
                                                           : std::get<TibiaParams>(a.params).frame;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-40, 40), z(z_lo, z_hi);
  int differ = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d w = frame.to_world({xy(rng), xy(rng), z(rng)});
    differ += sa->inside(w) != sb->inside(w);
  }
  return differ;
}

TEST(OpenEnds, BonesHaveTheirShaftCutOthersNone) {
  const auto femur = open_ends(default_template("distal_femur"));
  ASSERT_EQ(femur.size(), 1u);
  EXPECT_EQ(femur[0].key, "shaft.cut_top");
  EXPECT_DOUBLE_EQ(femur[0].level, 53.4);
  EXPECT_EQ(femur[0].direction, 1);
  EXPECT_NEAR(femur[0].center_local.x(), -2.9, 1e-12);
  EXPECT_DOUBLE_EQ(femur[0].radius, 18.8);
  // 10 mm back inside is 10 mm lower on the axis.
  EXPECT_NEAR((femur[0].axis_world(0) - femur[0].axis_world(10)).norm(), 10.0, 0.1);
  const auto tibia = open_ends(default_template("proximal_tibia"));
  ASSERT_EQ(tibia.size(), 1u);
  EXPECT_EQ(tibia[0].key, "shaft.cut_bottom");
  EXPECT_DOUBLE_EQ(tibia[0].level, -60.1);
  EXPECT_EQ(tibia[0].direction, -1);
  EXPECT_TRUE(open_ends(default_template("medial_meniscus")).empty());
  EXPECT_TRUE(open_ends(default_template("femoral_cartilage")).empty());
}

TEST(OpenEnds, LongerShaftIsACylinderShorterKeepsTheRest) {
  const Template femur = default_template("distal_femur");
  auto longer = with_open_end(femur, "shaft.cut_top", 80);
  ASSERT_TRUE(longer) << longer.status().message();
  const auto& fp = std::get<FemurParams>(longer->params);
  // Below the old end nothing changes; above it the top section goes on up to 80.
  EXPECT_EQ(differing_points(femur, *longer, -30, 53.3), 0);
  EXPECT_TRUE(femur_inside_local(fp, {-2.9 + 18.7, 21, 79.9}));
  EXPECT_FALSE(femur_inside_local(fp, {-2.9 + 18.9, 21, 70}));
  EXPECT_FALSE(femur_inside_local(fp, {-2.9, 21, 80.1}));
  EXPECT_EQ(open_ends(*longer)[0].level, 80);
  auto shorter = with_open_end(femur, "shaft.cut_top", 45);
  ASSERT_TRUE(shorter);
  EXPECT_EQ(differing_points(femur, *shorter, -30, 44.9), 0);
  EXPECT_GT(differing_points(femur, *shorter, 45.1, 53.3), 0);
  EXPECT_FALSE(femur_inside_local(std::get<FemurParams>(shorter->params), {-2, 21, 45.1}));

  const Template tibia = default_template("proximal_tibia");
  auto tibia_longer = with_open_end(tibia, "shaft.cut_bottom", -90);
  ASSERT_TRUE(tibia_longer);
  EXPECT_EQ(differing_points(tibia, *tibia_longer, -60, 5), 0);
  EXPECT_TRUE(tibia_inside_local(std::get<TibiaParams>(tibia_longer->params), {2.5, 3.4, -89.9}));
}

TEST(OpenEnds, CutsRoundTripAndBadOnesAreRefused) {
  const Template femur = default_template("distal_femur");
  auto longer = with_open_end(femur, "shaft.cut_top", 75.5);
  ASSERT_TRUE(longer);
  const nlohmann::json j = template_to_json(*longer);
  EXPECT_DOUBLE_EQ(j["shaft"]["cut_top"].get<double>(), 75.5);
  auto back = parse_template(j, {"rt.json", ""}, "");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(template_to_json(*back), j);
  EXPECT_FALSE(template_to_json(femur)["shaft"].contains("cut_top"));

  // Below the shaft's start: refused, naming the key.
  auto through = with_open_end(femur, "shaft.cut_top", 20);
  ASSERT_FALSE(through);
  EXPECT_NE(through.status().message().find("cut_top"), std::string::npos);
  EXPECT_FALSE(with_open_end(femur, "shaft.cut_bottom", 0));  // the femur's is at the top
  EXPECT_FALSE(with_open_end(default_template("medial_meniscus"), "shaft.cut_top", 60));
  nlohmann::json bad = template_to_json(femur);
  bad["shaft"]["cut_top"] = "high";
  EXPECT_FALSE(parse_template(bad, {"bad.json", ""}, ""));
}

}  // namespace
}  // namespace voxmesh::templates
