// voxmesh mesh --boundary marching: end to end on the 4 mm phantom (isotropic and graded
// backgrounds, the shared referee, the JSON report) and one-line refusals of options that
// do not combine with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "sphere_phantom_suite.h"
#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_voxmesh;
using testutil::TempDir;

class MarchingCli : public testutil::SpherePhantomSuite<4> {};

TEST_F(MarchingCli, ValidConformingAndReported) {
  TempDir t;
  for (const std::vector<std::string>& extra : {std::vector<std::string>{"--element", "tet"},
                                                {"--element", "tet5"},
                                                {"--element", "tet6", "--emax", "4"}}) {
    const std::string out = t.file("m.vtu"), json = t.file("m.json");
    std::vector<std::string> args = {"mesh",     phantom_, "-o", out,      "--boundary",
                                     "marching", "--json", json, "--check"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = run_voxmesh(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(read_file(json));
    EXPECT_EQ(j["boundary"], "marching");
    EXPECT_TRUE(j["quality"]["all_valid"].get<bool>());
    EXPECT_EQ(j["conformity"]["ok"], true);
    EXPECT_GT(j["marching"]["cut_edges"].get<long>(), 0);
    EXPECT_EQ(j["marching"]["degenerate_tets"].get<long>(), 0);
    EXPECT_NE(r.out.find("marching:"), std::string::npos);
    if (testutil::meshcheck_available()) {
      // Without --image: the boundary follows the smooth surfaces, not the voxels, so
      // per-label volumes differ from voxel counts by design.
      auto mc = testutil::run_meshcheck(out);
      EXPECT_EQ(mc.exit_code, 0) << mc.out << mc.err;
    }
  }
}

// Guarded boundary smoothing and sliver repair after marching: valid, refereed, reported
// in JSON and in the summary; volumes kept, no more tets below the bound.
TEST_F(MarchingCli, SmoothedBoundaryIsValidAndReported) {
  TempDir t;
  const std::string out = t.file("s.vtu"), json = t.file("s.json");
  auto r = run_voxmesh({"mesh", phantom_, "-o", out, "--element", "tet", "--boundary", "marching",
                        "--smooth-iterations", "4", "--repair-below", "10", "--json", json,
                        "--check", "--quality-report", "--worst", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("boundary smoothing: 4 lambda/mu iterations"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(read_file(json));
  EXPECT_TRUE(j["quality"]["all_valid"].get<bool>());
  EXPECT_EQ(j["conformity"]["ok"], true);
  const auto& sm = j["smoothing"];
  ASSERT_TRUE(sm.is_object());
  EXPECT_EQ(sm["iterations"], 4);
  EXPECT_GT(sm["surface_nodes"].get<long>(), 0);
  EXPECT_GT(sm["moves"].get<long>(), 0);
  EXPECT_LT(sm["max_volume_change"].get<double>(), 0.01);
  EXPECT_GE(sm["min_dihedral_after_deg"].get<double>(),
            std::min(10.0, sm["min_dihedral_before_deg"].get<double>()));
  const auto& sr = j["sliver_repair"];
  ASSERT_TRUE(sr.is_object());
  EXPECT_LE(sr["bad_after"].get<long>(), sr["bad_before"].get<long>());
  EXPECT_GE(sr["min_dihedral_after_deg"].get<double>(),
            sr["min_dihedral_before_deg"].get<double>());
  for (const char* key : {"flips_2_3", "edge_removals", "collapses", "off_surface_moves"}) {
    EXPECT_GE(sr[key].get<long>(), 0) << key;
  }
  EXPECT_NE(r.out.find("sliver repair: tets below 10 deg"), std::string::npos) << r.out;
  // --quality-report: the per-element report of `voxmesh quality`, also in the JSON.
  EXPECT_NE(r.out.find("min rr"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("worst tetra"), std::string::npos) << r.out;
  ASSERT_TRUE(j["element_report"].is_object());
  EXPECT_EQ(j["element_report"]["worst_tets"].size(), 3u);
  EXPECT_GT(j["element_report"]["totals"][0]["min_radius_ratio"].get<double>(), 0.0);
  if (testutil::meshcheck_available()) {
    auto mc = testutil::run_meshcheck(out);
    EXPECT_EQ(mc.exit_code, 0) << mc.out << mc.err;
  }
  // Staircase tets smooth too; hexahedra are refused in one line.
  const std::string tets = t.file("t.vtu"), hexes = t.file("h.vtu");
  auto staircase = run_voxmesh(
      {"mesh", phantom_, "-o", tets, "--element", "tet5", "--smooth-iterations", "2", "--check"});
  EXPECT_EQ(staircase.exit_code, 0) << staircase.err;
  EXPECT_NE(staircase.out.find("boundary smoothing:"), std::string::npos);
  auto hex = run_voxmesh({"mesh", phantom_, "-o", hexes, "--smooth-iterations", "2"});
  EXPECT_EQ(hex.exit_code, 2);
  EXPECT_NE(hex.err.find("tetrahedral"), std::string::npos) << hex.err;
  EXPECT_EQ(std::count(hex.err.begin(), hex.err.end(), '\n'), 1) << hex.err;
  EXPECT_FALSE(std::filesystem::exists(hexes));
}

TEST_F(MarchingCli, BadCombinationsAreOneLineAndWriteNothing) {
  TempDir t;
  struct Bad {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Bad> cases = {
      {{"--element", "hex"}, "cuts tetrahedra"},
      {{"--element", "hybrid"}, "cuts tetrahedra"},
      {{"--element", "tet", "--emin", "2"}, "e_min 1"},
      {{"--element", "tet", "--shift", "0.2"}, "no node shifting"},
      {{"--element", "tet", "--snap", "0.5"}, "--snap"},
      {{"--element", "tet", "--improve"}, "optimiser"},
      {{"--element", "tet", "--smooth-iterations", "-1"}, "--smooth-iterations"},
      {{"--element", "tet", "--smooth-iterations", "2", "--smooth-lambda", "0"}, "lambda"},
      {{"--element", "tet", "--smooth-iterations", "2", "--smooth-min-dihedral", "70"}, "bound"},
      {{"--element", "tet", "--repair-leave", "0.9"}, "leave-surface"},
  };
  for (const Bad& b : cases) {
    const std::string out = t.file("out.vtu");
    std::vector<std::string> args = {"mesh", phantom_, "-o", out, "--boundary", "marching"};
    args.insert(args.end(), b.args.begin(), b.args.end());
    auto r = run_voxmesh(args);
    std::string joined;
    for (const auto& a : b.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << r.err;
    EXPECT_NE(r.err.find(b.says), std::string::npos) << joined << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << joined << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << joined;
  }
}

}  // namespace
}  // namespace voxmesh
