// voxmesh template info | voxelise end to end: exit codes and the JSON reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

nlohmann::json read_template_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string default_template(const std::string& name) {
  return std::string(VOXMESH_TEST_DATA) + "/../../templates/" + name;
}

// A knee file listing both default menisci.
std::string write_menisci_knee(const TempDir& dir) {
  const nlohmann::json knee = {
      {"schema", "voxmesh-template/1"},
      {"type", "knee"},
      {"name", "menisci"},
      {"templates",
       {default_template("medial_meniscus.json"), default_template("lateral_meniscus.json")}}};
  const std::string path = dir.file("knee.json");
  write_file(path, knee.dump(2));
  return path;
}

TEST(TemplateCli, InfoReportsPappusQuadratureAreaAndBox) {
  TempDir dir;
  auto r = run_voxmesh(
      {"template", "info", default_template("medial_meniscus.json"), "--json", dir.file("i.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Pappus"), std::string::npos) << r.out;
  const auto j = read_template_json(dir.file("i.json"));
  ASSERT_EQ(j["templates"].size(), 1u);
  const auto& t = j["templates"][0];
  EXPECT_EQ(t["type"], "meniscus");
  EXPECT_EQ(t["label"], 10);
  EXPECT_EQ(t["shape_parameters"].size(), 13u);
  EXPECT_TRUE(t["shape_parameters"].contains("r_inner[1]"));
  EXPECT_GT(t["volume_analytic_mm3"].get<double>(), 1000);
  EXPECT_LT(std::fabs(t["volume_relative_difference"].get<double>()), 1e-3);
  EXPECT_GT(t["area_mm2"].get<double>(), 500);
  const auto& size = t["bounding_box"]["size"];
  for (int k = 0; k < 3; ++k) EXPECT_GT(size[k].get<double>(), 5);
  EXPECT_EQ(t["definition"]["schema"], "voxmesh-template/1");
}

TEST(TemplateCli, InfoOnAKneeFileGivesEachTemplateAndTotals) {
  TempDir dir;
  auto r = run_voxmesh({"template", "info", write_menisci_knee(dir), "--json", dir.file("i.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_template_json(dir.file("i.json"));
  ASSERT_EQ(j["templates"].size(), 2u);
  EXPECT_EQ(j["totals"]["templates"], 2);
  const double sum = j["templates"][0]["volume_quadrature_mm3"].get<double>() +
                     j["templates"][1]["volume_quadrature_mm3"].get<double>();
  EXPECT_NEAR(j["totals"]["volume_quadrature_mm3"].get<double>(), sum, 1e-9 * sum);
}

TEST(TemplateCli, VoxeliseKneeMatchesAnalyticVolumes) {
  TempDir dir;
  for (const char* ext : {".nii.gz", ".nrrd"}) {
    const std::string out = dir.file(std::string("k") + ext);
    auto r = run_voxmesh({"template", "voxelise", write_menisci_knee(dir), "-o", out, "--voxel",
                          "0.4", "--supersample", "2", "--json", dir.file("v.json")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out));
    const auto j = read_template_json(dir.file("v.json"));
    ASSERT_EQ(j["labels"].size(), 2u);
    for (const auto& l : j["labels"]) {
      EXPECT_EQ(l["analytic_method"], "Pappus");
      EXPECT_LT(std::fabs(l["relative_difference"].get<double>()), 0.01) << l.dump();
    }
    EXPECT_EQ(j["overlap_samples"], 0);
    EXPECT_EQ(j["supersample"], 2);
  }
}

TEST(TemplateCli, BadInputExitsThreeWithOneLine) {
  TempDir dir;
  auto missing = run_voxmesh({"template", "info", dir.file("nope.json")});
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos);
  write_file(dir.file("bad.json"), "{\n  \"schema\": \"voxmesh-template/1\",\n  \"type\"\n}\n");
  auto bad = run_voxmesh({"template", "voxelise", dir.file("bad.json"), "-o", dir.file("o.nii")});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("line 4"), std::string::npos) << bad.err;
  std::ifstream in(default_template("medial_meniscus.json"));
  auto j = nlohmann::json::parse(in);
  j["r_iner"] = {1, 2, 3};
  write_file(dir.file("typo.json"), j.dump());
  auto typo = run_voxmesh({"template", "info", dir.file("typo.json")});
  EXPECT_EQ(typo.exit_code, 3);
  EXPECT_NE(typo.err.find("unknown key 'r_iner'"), std::string::npos) << typo.err;
  EXPECT_EQ(std::count(typo.err.begin(), typo.err.end(), '\n'), 1) << typo.err;
  // A grid over the size limit is refused before any allocation.
  auto huge = run_voxmesh({"template", "voxelise", default_template("medial_meniscus.json"), "-o",
                           dir.file("h.nii.gz"), "--voxel", "0.002"});
  EXPECT_EQ(huge.exit_code, 3);
  EXPECT_NE(huge.err.find("voxels"), std::string::npos) << huge.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("h.nii.gz")));
}

TEST(TemplateCli, BadOptionsExitTwo) {
  TempDir dir;
  const std::string t = default_template("medial_meniscus.json");
  EXPECT_EQ(
      run_voxmesh({"template", "voxelise", t, "-o", dir.file("o.nii.gz"), "--supersample", "0"})
          .exit_code,
      2);
  EXPECT_EQ(run_voxmesh({"template", "voxelise", t, "-o", dir.file("o.nii.gz"), "--voxel", "-1"})
                .exit_code,
            2);
  EXPECT_EQ(run_voxmesh({"template", "voxelise", t}).exit_code, 2);  // no -o
  EXPECT_EQ(run_voxmesh({"template"}).exit_code, 2);
  EXPECT_EQ(run_voxmesh({"template", "info", t, "--step", "0"}).exit_code, 2);
}

}  // namespace
}  // namespace voxmesh
