// voxmesh quality: every format the project writes, bounds with exit 4, JSON, the PNG
// histogram, and one-line refusals of bad input.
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

class QualityCli : public testutil::SpherePhantomSuite<4> {};

TEST_F(QualityCli, EveryFormatBoundsJsonAndHistogram) {
  TempDir t;
  for (const std::string ext : {".vtu", ".msh", ".inp", ".mesh", ".v"}) {
    const std::string out = t.file("tet6" + ext);
    ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", out, "--element", "tet6"}).exit_code, 0);
    const std::string json = t.file("q" + ext + ".json");
    auto r = run_voxmesh({"quality", out, "--json", json, "--min-dihedral", "44.9"});
    EXPECT_EQ(r.exit_code, 0) << ext << r.err;
    const auto j = nlohmann::json::parse(read_file(json));
    EXPECT_NEAR(j["totals"][0]["min_dihedral_deg"].get<double>(), 45.0, 1e-6) << ext;
    EXPECT_EQ(j["groups"].size(), 4u) << ext;
    // Kuhn tets have 45 degrees: a bound of 50 is missed.
    EXPECT_EQ(run_voxmesh({"quality", out, "--min-dihedral", "50"}).exit_code, 4) << ext;
  }
  const std::string hex = t.file("hex.vtu");
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", hex, "--shift", "0.3"}).exit_code, 0);
  EXPECT_EQ(run_voxmesh({"quality", hex, "--min-sj", "0.1"}).exit_code, 0);
  auto missed = run_voxmesh({"quality", hex, "--min-sj", "0.99"});
  EXPECT_EQ(missed.exit_code, 4);
  EXPECT_NE(missed.out.find("worst hexahedron"), std::string::npos) << missed.out;
  const std::string png = t.file("h.png");
  ASSERT_EQ(run_voxmesh({"quality", t.file("tet6.vtu"), "--histogram", png}).exit_code, 0);
  const std::string bytes = read_file(png);
  ASSERT_GE(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

TEST_F(QualityCli, BadInputIsOneLine) {
  TempDir t;
  const std::string mesh = t.file("m.vtu");
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", mesh, "--element", "tet6"}).exit_code, 0);
  testutil::write_file(t.file("bad.vtu"), "<VTKFile garbage");
  struct Bad {
    std::vector<std::string> args;
    int exit_code;
  };
  const std::vector<Bad> cases = {
      {{"quality", t.file("missing.vtu")}, 3},
      {{"quality", t.file("bad.vtu")}, 3},
      {{"quality", mesh, "--histogram", t.file("h.txt")}, 2},
      {{"quality", mesh, "--min-dihedral", "80"}, 2},
      {{"quality", mesh, "--json", mesh}, 2},
  };
  for (const Bad& b : cases) {
    auto r = run_voxmesh(b.args);
    EXPECT_EQ(r.exit_code, b.exit_code) << b.args.back() << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(t.file("h.txt")));
}

}  // namespace
}  // namespace voxmesh
