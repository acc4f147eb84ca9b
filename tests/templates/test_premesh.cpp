// Template pre-meshes through mesh_template / mesh_templates (premesh.h): the meniscus
// sweep for every element type, the knee file's appended mesh, the bones' voxel path,
// the default templates when present.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "voxmesh/templates/premesh.h"
#include "voxmesh/templates/surface_tags.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::templates {
namespace {

using voxel::ElementType;

Template meniscus_template(const std::string& name, Label label, double x) {
  MeniscusParams m;
  m.r_inner = {12, 0.8, -0.1};
  m.r_outer = {20, 1.0, -0.12};
  m.h_inner = {0.6, 0.1, -0.01};
  m.h_outer = {6.5, 0.4, -0.08};
  m.frame.origin = {x, -4, -6};
  Template t;
  t.name = name;
  t.label = label;
  t.params = m;
  return t;
}

const std::string kTemplatesDir = std::string(VOXMESH_TEST_DATA) + "/../../templates";

TEST(Premesh, MeniscusEveryElementType) {
  const Template t = meniscus_template("medial_meniscus", 10, -50);
  for (auto type : {ElementType::kHex, ElementType::kTet5, ElementType::kTet6}) {
    TemplateMeshOptions o;
    o.element = type;
    auto r = mesh_template(t, o);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    ASSERT_EQ(r->reports.size(), 1u);
    const auto& rep = r->reports[0];
    EXPECT_EQ(rep.method, "sweep");
    EXPECT_EQ(rep.analytic_method, "pappus");
    EXPECT_EQ(rep.inverted, 0);
    EXPECT_LT(std::abs(rep.volume_error), 0.01) << voxel::element_type_name(type);
    EXPECT_EQ(rep.untagged_faces, 0);
    EXPECT_EQ(rep.multiply_tagged_faces, 0);
    EXPECT_GT(rep.boundary_faces, 0);
    EXPECT_TRUE(validate::check_conformity(r->mesh).ok());
    if (type == ElementType::kHex) {
      EXPECT_GE(rep.min_scaled_jacobian_corner, 0.5);
      EXPECT_GE(rep.min_scaled_jacobian_gauss, 0.5);
      EXPECT_TRUE(rep.targets_met());
    }
    if (type == ElementType::kTet5) {
      EXPECT_GE(rep.min_dihedral_deg, 15);
      EXPECT_TRUE(rep.targets_met());
    }
    const auto j = rep.to_json();
    EXPECT_EQ(j["name"], "medial_meniscus");
    EXPECT_EQ(j["cells"], r->mesh.num_cells());
  }
}

TEST(Premesh, MissedTargetsAreReportedNotErrors) {
  TemplateMeshOptions o;
  o.min_scaled_jacobian = 0.99;
  auto r = mesh_template(meniscus_template("m", 1, 0), o);
  ASSERT_TRUE(r.is_ok());
  EXPECT_FALSE(r->reports[0].targets_met());
  EXPECT_NE(r->reports[0].missed[0].find("scaled Jacobian"), std::string::npos);
}

TEST(Premesh, KneeAppendsPartsWithUniqueSetsAndPaddedAttributes) {
  const std::vector<Template> knee = {meniscus_template("medial_meniscus", 10, -50),
                                      meniscus_template("lateral_meniscus", 9, -95)};
  auto one = mesh_template(knee[0], {});
  auto both = mesh_templates(knee, {});
  ASSERT_TRUE(both.is_ok()) << both.status().message();
  EXPECT_EQ(both->reports.size(), 2u);
  EXPECT_EQ(both->mesh.num_cells(), 2 * one->mesh.num_cells());
  EXPECT_TRUE(both->mesh.check_invariants().is_ok());
  std::set<std::string> names;
  for (const auto& s : both->mesh.face_sets) EXPECT_TRUE(names.insert(s.name).second) << s.name;
  EXPECT_EQ(names.size(), 12u);
  EXPECT_TRUE(surface_coverage(both->mesh).ok());
  EXPECT_EQ(both->mesh.label_names.at(9), "lateral_meniscus");
  EXPECT_EQ(both->mesh.label_names.at(10), "medial_meniscus");
  ASSERT_NE(both->mesh.point_data.find(kParamAttribute), nullptr);
  EXPECT_EQ(both->mesh.point_data.find(kParamAttribute)->count(), both->mesh.num_points());
}

TEST(Premesh, BadOptionsAreRefused) {
  TemplateMeshOptions o;
  o.size_mm = -1;
  EXPECT_FALSE(mesh_template(meniscus_template("m", 1, 0), o).is_ok());
  o = {};
  o.bone_shift = 0.5;
  EXPECT_FALSE(o.validate().is_ok());
  EXPECT_FALSE(mesh_templates({}, {}).is_ok());
}

// The default menisci of templates/ (when that file is there): the acceptance numbers.
TEST(Premesh, DefaultMenisci) {
  for (const char* file : {"medial_meniscus.json", "lateral_meniscus.json"}) {
    const std::string path = kTemplatesDir + "/" + file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
    auto list = read_templates(path);
    ASSERT_TRUE(list.is_ok()) << list.status().message();
    for (auto type : {ElementType::kHex, ElementType::kTet5}) {
      TemplateMeshOptions o;
      o.element = type;
      auto r = mesh_templates(*list, o);
      ASSERT_TRUE(r.is_ok()) << r.status().message();
      const auto& rep = r->reports[0];
      EXPECT_LT(std::abs(rep.volume_error), 0.01) << file;
      EXPECT_EQ(rep.inverted, 0);
      EXPECT_EQ(rep.untagged_faces + rep.multiply_tagged_faces, 0);
      EXPECT_TRUE(validate::check_conformity(r->mesh).ok());
      if (type == ElementType::kHex) {
        EXPECT_GE(rep.min_scaled_jacobian_corner, 0.5) << file;
        EXPECT_GE(rep.min_scaled_jacobian_gauss, 0.5) << file;
      }
    }
  }
}

}  // namespace
}  // namespace voxmesh::templates
