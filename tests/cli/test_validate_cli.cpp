// voxmesh validate sphere / validate mesh end to end: the JSON table, the solutions file
// read back by meshio and checked against the analytic potential, the plot, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

nlohmann::json validate_cli_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// meshio reads the solution file; prints "<points> <cells> <labels> <max |potential + z/1000|>
// over the exterior-medium nodes>": far from the spheres the potential is close to the
// applied -E0 z (E0 = 1 V/m, z in mm), and the exterior label is 5.
constexpr const char* kValidateSolution = R"(
import sys, meshio, numpy as np
m = meshio.read(sys.argv[1])
u = m.point_data["potential"]
labels = np.concatenate([d for d in m.cell_data["label"]]) if "label" in m.cell_data else None
corner = np.argmax(np.abs(m.points).sum(axis=1))
print(len(m.points), sum(len(c.data) for c in m.cells), sorted(set(labels.tolist())),
      abs(u[corner] + m.points[corner][2] / 1000.0) / abs(m.points[corner][2] / 1000.0))
)";

TEST(ValidateCli, SphereTableJsonSolutionsAndPlot) {
  TempDir dir;
  const std::string json = dir.file("r.json"), plot = dir.file("p.png"), sol = dir.file("sol");
  auto r = run_voxmesh({"validate", "sphere", "--voxel", "8", "--methods", "hex,tet5-shift",
                        "--dipole-directions", "1", "--electrodes", "40", "--json", json, "--plot",
                        plot, "--write-solutions", sol, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("l1 energy"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tangential"), std::string::npos) << r.out;
  const auto j = validate_cli_json(json);
  ASSERT_EQ(j["methods"].size(), 2u);
  for (const auto& m : j["methods"]) {
    for (const char* key : {"method", "nodes", "elements", "l1_rel_l2", "l1_energy", "mesh_s",
                            "solve_s", "dipoles"}) {
      EXPECT_TRUE(m.contains(key)) << key;
    }
    EXPECT_EQ(m["l1_variant"], "embedded");
    EXPECT_GT(m["l1_rel_l2"].get<double>(), 0);
    EXPECT_LT(m["l1_rel_l2"].get<double>(), 1);
    // 3 eccentricities x radial/tangential x 1 direction.
    ASSERT_EQ(m["dipoles"].size(), 6u);
    for (const auto& d : m["dipoles"]) {
      EXPECT_TRUE(d.contains("eccentricity") && d.contains("orientation"));
      EXPECT_GE(d["rdm"].get<double>(), 0);
      EXPECT_LE(d["rdm"].get<double>(), 2);
      EXPECT_TRUE(std::isfinite(d["lnmag"].get<double>()));
    }
  }
  EXPECT_EQ(j["methods"][0]["method"], "hex");
  EXPECT_GT(std::filesystem::file_size(plot), 1000u);
  for (const char* method : {"hex", "tet5-shift"}) {
    const std::string vtu = sol + "/" + method + ".vtu";
    ASSERT_TRUE(std::filesystem::exists(vtu)) << vtu;
    if (!testutil::program_available("/usr/bin/python3")) continue;
    auto py = run_process({"/usr/bin/python3", "-c", kValidateSolution, vtu});
    ASSERT_EQ(py.exit_code, 0) << py.err;
    EXPECT_NE(py.out.find("[1, 2, 3, 4, 5]"), std::string::npos) << py.out;
    // At the box corner (about 110 mm from the centre) the perturbation of the spheres
    // has decayed to a few percent of the applied potential.
    const double rel = std::stod(py.out.substr(py.out.rfind(' ') + 1));
    EXPECT_LT(rel, 0.1) << py.out;
  }
}

TEST(ValidateCli, ConvergenceOverVoxelSizes) {
  TempDir dir;
  const std::string json = dir.file("c.json");
  auto r = run_voxmesh({"validate", "sphere", "--voxel", "12,8", "--shells", "3", "--methods",
                        "hex", "--no-dipoles", "--json", json, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("convergence"), std::string::npos) << r.out;
  const auto j = validate_cli_json(json);
  ASSERT_EQ(j["methods"].size(), 2u);
  ASSERT_EQ(j["convergence"].size(), 1u);
  EXPECT_TRUE(j["convergence"][0]["l2_slope"].is_number());
}

TEST(ValidateCli, OwnMeshOfASphereModel) {
  TempDir dir;
  const std::string image = dir.file("s.nii.gz"), mesh = dir.file("s.vtu"),
                    json = dir.file("m.json");
  ASSERT_EQ(run_voxmesh({"phantom", "sphere4", "--radii", "30,40", "--extent", "96", "--voxel", "4",
                         "-o", image, "-q"})
                .exit_code,
            0);
  ASSERT_EQ(run_voxmesh({"mesh", image, "-o", mesh, "--shift", "0.3", "-q"}).exit_code, 0);
  // One conductivity: the Dirichlet variant's solution is linear, so it is exact.
  auto r = run_voxmesh({"validate", "mesh", mesh, "--sphere", "30,40", "--sigma", "0.33,0.33",
                        "--dipole-directions", "1", "--electrodes", "30", "--json", json});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto j = validate_cli_json(json);
  EXPECT_EQ(j["methods"][0]["l1_variant"], "dirichlet");
  EXPECT_LT(j["methods"][0]["l1_rel_l2"].get<double>(), 1e-8);
  EXPECT_EQ(j["methods"][0]["dipoles"].size(), 6u);
  // Labels the model does not have (label 2 would be the exterior of one shell by default).
  auto bad = run_voxmesh(
      {"validate", "mesh", mesh, "--sphere", "30", "--sigma", "0.33", "--exterior-label", "9"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("label 2"), std::string::npos) << bad.err;
}

TEST(ValidateCli, BadInputIsRefusedWithOneLine) {
  TempDir dir;
  struct Case {
    std::vector<std::string> args;
    int code;
  };
  const std::vector<Case> cases = {
      {{"validate", "sphere", "--methods", "hex,bogus"}, 2},
      {{"validate", "sphere", "--voxel", "0"}, 2},
      {{"validate", "sphere", "--shells", "5"}, 2},
      {{"validate", "sphere", "--plot", dir.file("p.txt")}, 2},
      {{"validate", "sphere", "--eccentricities", "1.2"}, 2},
      {{"validate", "sphere", "--no-dipoles", "--no-uniform-field"}, 2},
      {{"validate", "sphere", "--anisotropic-skull", "-1"}, 2},
      {{"validate", "mesh", dir.file("missing.vtu"), "--sphere", "1", "--sigma", "1"}, 3},
      {{"validate", "mesh", dir.file("missing.vtu"), "--sphere", "2,1", "--sigma", "1,1"}, 2},
      {{"validate", "mesh", dir.file("missing.vtu"), "--sphere", "1,2", "--sigma", "1"}, 2},
  };
  for (const auto& c : cases) {
    auto r = run_voxmesh(c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, c.code) << joined << "\n" << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << joined;
  }
  write_file(dir.file("junk.vtu"), "not a mesh");
  auto r = run_voxmesh({"validate", "mesh", dir.file("junk.vtu"), "--sphere", "1", "--sigma", "1"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
}

}  // namespace
}  // namespace voxmesh
