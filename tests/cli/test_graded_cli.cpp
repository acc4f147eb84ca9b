// voxmesh mesh --emax: graded meshes end to end - the shared referee on every format
// (pyramids and hexahedra in hybrid meshes included), per-label control, the report, and
// one-line refusals of bad octree options.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "sphere_phantom_suite.h"
#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

class GradedCli : public testutil::SpherePhantomSuite<4> {};

class GradedReferee : public GradedCli, public testing::WithParamInterface<const char*> {};

// Conforming, positive, exact per-label volumes per the shared referee, in every format
// it reads; shifted meshes stay valid. Hybrid meshes hold pyramids: meshio's Abaqus reader
// has no C3D5 and the Vista layout no pyramid (refused up front), so those two formats
// are left out for hybrid.
TEST_P(GradedReferee, AcceptsEveryFormat) {
  if (!testutil::meshcheck_available())
    GTEST_SKIP() << "meshcheck or python3-meshio/nibabel missing";
  TempDir t;
  const std::string element = GetParam();
  for (const std::string ext : {".vtu", ".msh", ".inp", ".mesh", ".v"}) {
    if (element == "hybrid" && (ext == ".inp" || ext == ".v")) continue;
    const std::string out = t.file(element + ext);
    auto r = run_voxmesh({"mesh", phantom_, "-o", out, "--element", element, "--emax", "4"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto mc = testutil::run_meshcheck(out, {"--image", phantom_});
    EXPECT_EQ(mc.exit_code, 0) << element << ext << "\n" << mc.out << mc.err;
  }
  const std::string shifted = t.file(element + "_shift.vtu");
  auto r = run_voxmesh(
      {"mesh", phantom_, "-o", shifted, "--element", element, "--emax", "4", "--shift", "0.3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto mc = testutil::run_meshcheck(shifted);
  EXPECT_EQ(mc.exit_code, 0) << element << " shifted\n" << mc.out << mc.err;
}

INSTANTIATE_TEST_SUITE_P(Graded, GradedReferee, testing::Values("tet5", "tet6", "hybrid"),
                         [](const testing::TestParamInfo<const char*>& i) {
                           return std::string(i.param);
                         });

TEST_F(GradedCli, ReportKeepFineMaterialsAndBoundaryLayers) {
  TempDir t;
  const std::string materials = t.file("materials.json");
  write_file(materials, R"({"e_max": {"4": 2, "1": 8}})");
  auto iso = run_voxmesh({"mesh", phantom_, "-o", t.file("iso.vtu"), "--element", "tet6", "--json",
                          t.file("iso.json")});
  ASSERT_EQ(iso.exit_code, 0) << iso.err;
  auto r = run_voxmesh({"mesh", phantom_, "-o", t.file("g.vtu"), "--element", "tet6", "--emax", "4",
                        "--keep-fine", "2", "--materials", materials, "--boundary-layers", "1",
                        "--json", t.file("g.json"), "--check"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("element tet6 (graded), e_min 1, e_max 4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("octree cells by edge:"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(read_file(t.file("g.json")));
  const auto ji = nlohmann::json::parse(read_file(t.file("iso.json")));
  EXPECT_EQ(j["element"], "tet6");
  EXPECT_EQ(j["octree"]["max_level"], 2);
  EXPECT_EQ(j["octree"]["boundary_layers"], 1);
  EXPECT_GT(j["octree"]["bricks_fine_by_boundary_layers"].get<long long>(), 0);
  EXPECT_EQ(j["octree"]["cells_by_level"].size(), 4u);  // label 1 may reach e_max 8
  EXPECT_LT(j["elements"].get<long long>(), ji["elements"].get<long long>());
  EXPECT_TRUE(j["conformity"]["ok"].get<bool>());
  EXPECT_GE(j["quality"]["total"]["min_dihedral_deg"].get<double>(), 30 - 1e-9);
  auto c = run_voxmesh({"check", t.file("g.vtu"), "--image", phantom_, "--centroids"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

// Refused before any work, with one line naming the option, and nothing written.
TEST_F(GradedCli, BadOctreeOptionsAreOneLineAndWriteNothing) {
  TempDir t;
  const std::string corrupt = t.file("corrupt.json"), not_label = t.file("label.json"),
                    not_power = t.file("power.json");
  write_file(corrupt, "{\"e_max\": [1, 2");
  write_file(not_label, R"({"e_max": {"brain": 4}})");
  write_file(not_power, R"({"e_max": {"1": 3}})");
  struct Bad {
    std::vector<std::string> args;
    int exit_code;
    std::string says;
    std::string output = "out.vtu";
  };
  const std::vector<Bad> cases = {
      {{"--element", "hex", "--emax", "4"}, 2, "use --element hybrid"},
      {{"--element", "tet6", "--emax", "3"}, 2, "times a power of two"},
      {{"--element", "tet6", "--emin", "2", "--emax", "1"}, 2, "times a power of two"},
      {{"--element", "tet6", "--emax", "4096"}, 2, "times a power of two"},
      {{"--element", "tet6", "--emax", "4", "--keep-fine", "0"}, 2, "--keep-fine"},
      {{"--element", "tet6", "--emax", "4", "--boundary-layers", "-1"}, 2, "boundary layers"},
      {{"--element", "tet6", "--emax", "4", "--materials", corrupt}, 3, "expected JSON"},
      {{"--element", "tet6", "--emax", "4", "--materials", not_label}, 3, "not a tissue label"},
      {{"--element", "tet6", "--emax", "4", "--materials", not_power}, 3, "power of two"},
      {{"--element", "hybrid", "--emax", "4"}, 2, "Vista", "out.v"},
  };
  for (const Bad& b : cases) {
    const std::string out = t.file(b.output);
    std::vector<std::string> args = {"mesh", phantom_, "-o", out};
    args.insert(args.end(), b.args.begin(), b.args.end());
    auto r = run_voxmesh(args);
    std::string joined;
    for (const auto& a : b.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, b.exit_code) << joined << r.err;
    EXPECT_NE(r.err.find(b.says), std::string::npos) << joined << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << joined << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << joined;
  }
}

}  // namespace
}  // namespace voxmesh
