// `voxmesh fit` and `voxmesh fit knee`: a fit through the real command line (mesh file read
// back, JSON report fields), and the one-line errors and exit codes of bad input, with no
// output file left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "util/process.h"
#include "voxmesh/io/mesh_io.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_voxmesh;
using testutil::TempDir;

const std::string kFitCliTemplates = std::string(VOXMESH_TEST_DATA) + "/../../templates";

bool fit_cli_has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

int fit_cli_lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// A synthetic knee at 1 mm, shared by the tests.
class FitCli : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    knee_ = dir_->file("knee.nii.gz");
    auto r = run_voxmesh({"phantom", "knee", "--seed", "3", "--voxel", "1", "-o", knee_});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
  static std::string knee_;
};
TempDir* FitCli::dir_ = nullptr;
std::string FitCli::knee_;

TEST_F(FitCli, FitsAMeniscusAndReportsEveryStage) {
  const std::string out = dir_->file("meniscus.vtu"), json = dir_->file("meniscus.json");
  auto r = run_voxmesh({"fit", "--template", kFitCliTemplates + "/lateral_meniscus.json",
                        "--segmentation", knee_, "--label", "9", "-o", out, "--json", json,
                        "--size", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_TRUE(fit_cli_has(r.out, "Dice")) << r.out;
  auto mesh = io::read_mesh(out);
  ASSERT_TRUE(mesh) << mesh.status().message();
  for (Label l : mesh->labels) ASSERT_EQ(l, 9);
  const auto j = nlohmann::json::parse(read_file(json));
  const auto& s = j.at("structure");
  EXPECT_EQ(s.at("name"), "lateral_meniscus");
  EXPECT_EQ(s.at("patient_label"), 9);
  EXPECT_TRUE(s.at("connectivity_kept").get<bool>());
  EXPECT_EQ(s.at("quality").at("fitted").at("inverted"), 0);
  EXPECT_GT(s.at("score").at("fitted").at("dice").get<double>(), 0.6);
  for (const char* stage :
       {"template_mesh", "distance_maps", "registration", "mapping", "repair", "score", "total"})
    EXPECT_TRUE(s.at("seconds").contains(stage)) << stage;
  EXPECT_EQ(mesh->num_cells(), s.at("cells").get<std::int64_t>());
}

TEST_F(FitCli, BadInputIsOneLineAndNoOutput) {
  const std::string out = dir_->file("bad.vtu");
  const std::string meniscus = kFitCliTemplates + "/medial_meniscus.json";
  struct Case {
    std::vector<std::string> args;
    int exit_code;
    const char* says;
  };
  const std::vector<Case> cases = {
      {{"fit", "--segmentation", knee_, "--label", "10", "-o", out}, 2, "--template"},
      {{"fit", "--template", meniscus, "--segmentation", knee_, "-o", out}, 2, "--label"},
      {{"fit", "--template", meniscus, "--segmentation", knee_, "--label", "42", "-o", out},
       3,
       "label 42"},
      {{"fit", "--template", meniscus, "--segmentation", dir_->file("missing.nii.gz"), "--label",
        "10", "-o", out},
       3,
       "missing.nii.gz"},
      {{"fit", "--template", meniscus, "--segmentation", knee_, "--label", "5", "-o", out},
       3,
       "differ too much in size"},
      {{"fit", "--template", meniscus, "--segmentation", knee_, "--label", "10", "-o", out,
        "--bspline-levels", "9"},
       2,
       "--bspline-levels"},
      {{"fit", "--template", meniscus, "--segmentation", knee_, "--label", "10", "-o",
        dir_->file("bad.xyz")},
       3,
       "bad.xyz"},
      {{"fit", "knee", "--segmentation", knee_, "-o", out, "--map", "femur=5,patella=7"},
       2,
       "patella"},
      {{"fit", "knee", "--segmentation", knee_, "-o", out, "--map", "femur=5,tibia=66"},
       3,
       "label 66"},
  };
  for (const auto& c : cases) {
    auto r = run_voxmesh(c.args);
    std::string line;
    for (const auto& a : c.args) line += a + " ";
    EXPECT_EQ(r.exit_code, c.exit_code) << line << "\n" << r.err;
    EXPECT_TRUE(fit_cli_has(r.err, c.says)) << line << "\n" << r.err;
    EXPECT_EQ(fit_cli_lines(r.err), 1) << line << "\n" << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << line;
  }
}

}  // namespace
}  // namespace voxmesh
