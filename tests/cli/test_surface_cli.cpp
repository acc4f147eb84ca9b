// voxmesh surface end to end: closed per label, enclosed volumes equal to the mesh's
// label volumes, and the files read back by meshio and gmsh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// meshio's view of a surface file: "<triangles> <quads> <points>".
constexpr const char* kCount = R"(
import sys, meshio
m = meshio.read(sys.argv[1])
tri = sum(len(c.data) for c in m.cells if c.type == "triangle")
quad = sum(len(c.data) for c in m.cells if c.type == "quad")
other = sum(len(c.data) for c in m.cells if c.type not in ("triangle", "quad"))
print(tri, quad, other)
)";

TEST(SurfaceCli, ClosedPerLabelAndEnclosingTheMeshVolume) {
  TempDir dir;
  const std::string image = dir.file("ph.nii.gz"), volume = dir.file("ph.vtu");
  ASSERT_EQ(run_voxmesh({"phantom", "sphere4", "-o", image, "--voxel", "4"}).exit_code, 0);
  for (const char* element : {"hex", "tet5"}) {
    auto m = run_voxmesh(
        {"--quiet", "mesh", image, "-o", volume, "--element", element, "--shift", "0.3"});
    ASSERT_EQ(m.exit_code, 0) << m.err;
    for (const bool interfaces : {false, true}) {
      std::vector<std::string> args = {
          "--quiet", "surface", volume, "-o", dir.file("s.vtu"), "--json", dir.file("s.json")};
      if (interfaces) args.push_back("--interfaces");
      auto r = run_voxmesh(args);
      ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
      const auto j = read_json(dir.file("s.json"));
      EXPECT_TRUE(j["ok"].get<bool>());
      ASSERT_EQ(j["labels"].size(), 4u);
      for (const auto& l : j["labels"]) {
        EXPECT_TRUE(l["closed"].get<bool>()) << element << " label " << l["label"];
        EXPECT_LT(std::abs(l["relative_difference"].get<double>()), 1e-9)
            << element << " label " << l["label"];
      }
      if (std::string(element) == "hex") {
        EXPECT_GT(j["quads"].get<int>(), 0);
        EXPECT_EQ(j["triangles"].get<int>(), 0);
      }
    }
  }
}

TEST(SurfaceCli, EveryFormatReadBackByMeshioAndGmsh) {
  if (!testutil::program_available("/usr/bin/python3")) GTEST_SKIP() << "python3 missing";
  TempDir dir;
  const std::string image = dir.file("ph.nii.gz"), volume = dir.file("ph.vtu");
  ASSERT_EQ(run_voxmesh({"phantom", "sphere4", "-o", image, "--voxel", "4"}).exit_code, 0);
  ASSERT_EQ(run_voxmesh({"--quiet", "mesh", image, "-o", volume, "--element", "tet5"}).exit_code,
            0);
  std::ofstream(dir.file("count.py")) << kCount;
  std::string expected;
  for (const char* ext : {".vtu", ".vtk", ".msh", ".obj", ".stl"}) {
    const std::string out = dir.file(std::string("s") + ext);
    auto r = run_voxmesh(
        {"--quiet", "surface", volume, "-o", out, "--labels", "2,3", "--json", dir.file("s.json")});
    ASSERT_EQ(r.exit_code, 0) << ext << ": " << r.err;
    const auto j = read_json(dir.file("s.json"));
    auto c = run_process({"/usr/bin/python3", dir.file("count.py"), out});
    if (c.exit_code != 0 && c.err.find("No module named") != std::string::npos) {
      GTEST_SKIP() << "python3-meshio missing";
    }
    ASSERT_EQ(c.exit_code, 0) << ext << ": " << c.err;
    // meshio may print notes first: the counts are the last line.
    std::string last = c.out.substr(0, c.out.find_last_not_of('\n') + 1);
    last = last.substr(last.find_last_of('\n') + 1);
    EXPECT_EQ(last, std::to_string(j["triangles"].get<int>()) + " 0 0") << ext;
  }
  // Gmsh checks coherence; in the default mode a face between labels 2 and 3 is written
  // once for each (two closed surfaces), which gmsh -check counts as duplicate elements,
  // so it reads the interfaces-once form.
  if (testutil::program_available("gmsh")) {
    const std::string out = dir.file("once.msh");
    ASSERT_EQ(run_voxmesh({"--quiet", "surface", volume, "-o", out, "--interfaces"}).exit_code, 0);
    auto g = run_process({"gmsh", "-check", out});
    EXPECT_EQ(g.exit_code, 0) << g.out << g.err;
    EXPECT_EQ(g.out.find("Error"), std::string::npos) << g.out;
  }
}

TEST(SurfaceCli, BadInputIsOneLineAndWritesNothing) {
  TempDir dir;
  auto missing = run_voxmesh({"surface", dir.file("none.vtu"), "-o", dir.file("s.stl")});
  EXPECT_EQ(missing.exit_code, 3);
  auto bad_ext = run_voxmesh({"surface", dir.file("none.vtu"), "-o", dir.file("s.xyz")});
  EXPECT_EQ(bad_ext.exit_code, 2);
  for (const auto* r : {&missing, &bad_ext}) {
    EXPECT_EQ(std::count(r->err.begin(), r->err.end(), '\n'), 1) << r->err;
  }
  EXPECT_TRUE(dir.listing().empty());
}

}  // namespace
}  // namespace voxmesh
