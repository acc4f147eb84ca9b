// Template pre-meshes through mesh_template / mesh_templates (premesh.h): the meniscus
// sweep for every element type, the knee file's appended mesh, the bones' voxel path,
// the default templates when present.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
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

const std::string kPremeshTemplatesDir = std::string(VOXMESH_TEST_DATA) + "/../../templates";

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
    const std::string path = kPremeshTemplatesDir + "/" + file;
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

double face_set_area(const mesh::Mesh& m, const std::string& name) {
  double area = 0;
  for (const auto& set : m.face_sets) {
    if (set.name != name) continue;
    for (const auto& f : set.faces) {
      const auto& lf = mesh::cell_info(m.cell_type(f.cell)).faces[f.local];
      const Index* v = m.cell_nodes(f.cell);
      Eigen::Vector3d p[4];
      for (int k = 0; k < lf.size; ++k)
        p[k] = Eigen::Map<const Eigen::Vector3d>(m.point(v[lf.nodes[k]]));
      area += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
      if (lf.size == 4) area += 0.5 * (p[2] - p[0]).cross(p[3] - p[0]).norm();
    }
  }
  return area;
}

// The default knee (bones by the voxel path, cartilage layers, menisci) at a coarse 2 mm:
// volumes, quality, tags, and the bones' cartilage interface against the cartilage's own
// bone interface (the same surface, seen from both sides).
TEST(Premesh, DefaultKneeAtTwoMillimetres) {
  const std::string path = kPremeshTemplatesDir + "/default_right_knee.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  auto list = read_templates(path);
  ASSERT_TRUE(list.is_ok()) << list.status().message();
  TemplateMeshOptions o;
  o.size_mm = 2;
  o.analytic_grid_mm = 0.5;
  auto knee = mesh_templates(*list, o);
  ASSERT_TRUE(knee.is_ok()) << knee.status().message();
  ASSERT_EQ(knee->reports.size(), list->size());
  for (const auto& r : knee->reports) {
    EXPECT_EQ(r.inverted, 0) << r.name;
    EXPECT_EQ(r.untagged_faces + r.multiply_tagged_faces, 0) << r.name;
    EXPECT_LT(std::abs(r.volume_error), 0.01) << r.name;
    const double target = r.method == "voxel" ? 0.3 : 0.5;
    EXPECT_GE(r.min_scaled_jacobian_corner, target) << r.name;
    EXPECT_GE(r.min_scaled_jacobian_gauss, target) << r.name;
  }
  EXPECT_TRUE(surface_coverage(knee->mesh).ok());
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"DISTAL_FEMUR_CARTILAGE_INTERFACE", "FEMORAL_CARTILAGE_BONE_INTERFACE"},
      {"PROXIMAL_TIBIA_CARTILAGE_INTERFACE", "MEDIAL_TIBIAL_CARTILAGE_BONE_INTERFACE"}};
  const double femur = face_set_area(knee->mesh, pairs[0].first);
  const double femoral = face_set_area(knee->mesh, pairs[0].second);
  // A node-shifted staircase has more area than the smooth surface it follows (1.21 on the
  // curved condyles at 2 mm, 1.0 on the flat plateau), and the probes reach up to a brick
  // beyond the cartilage's edge.
  EXPECT_GT(femur / femoral, 0.95) << femur << " vs " << femoral;
  EXPECT_LT(femur / femoral, 1.35) << femur << " vs " << femoral;
  const double tibia = face_set_area(knee->mesh, pairs[1].first);
  const double tibial = face_set_area(knee->mesh, pairs[1].second) +
                        face_set_area(knee->mesh, "LATERAL_TIBIAL_CARTILAGE_BONE_INTERFACE");
  EXPECT_NEAR(tibia / tibial, 1, 0.15) << tibia << " vs " << tibial;
  // Bones have no parametric coordinates: -1 on their nodes in the knee mesh.
  const auto* param = knee->mesh.point_data.find(kParamAttribute);
  ASSERT_NE(param, nullptr);
  EXPECT_EQ(param->real[0], -1);  // the femur is listed first
}

}  // namespace
}  // namespace voxmesh::templates
