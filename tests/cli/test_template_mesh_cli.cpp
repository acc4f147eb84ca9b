// voxmesh template mesh end to end: the report, the written formats (.inp with its
// *SURFACE names, .vtu with its point data), exit codes, the referee.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "util/process.h"
#include "voxmesh/io/mesh_io.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

// A medial meniscus (its section varies with the angle) at the pymskt knee's medial side.
std::string meniscus_json(double h_inner) {
  nlohmann::json j = {
      {"schema", "voxmesh-template/1"},
      {"type", "meniscus"},
      {"name", "medial_meniscus"},
      {"label", 10},
      {"side", "medial"},
      {"angle_deg", 280},
      {"r_inner", {12, 0.8, -0.1}},
      {"r_outer", {20, 1.0, -0.12}},
      {"h_inner", {h_inner, 0, 0}},
      {"h_outer", {6.5, 0.4, -0.08}},
      {"frame", {{"origin", {-50.4, -4.2, -6.5}}, {"axes", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}}},
      {"provenance", {{"method", "test"}}}};
  return j.dump(2);
}

nlohmann::json read_mesh_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(TemplateMeshCli, InpCarriesTheSurfacesAndTheReport) {
  TempDir dir;
  write_file(dir.file("m.json"), meniscus_json(0.8));
  auto r = run_voxmesh({"--quiet", "template", "mesh", dir.file("m.json"), "-o", dir.file("m.inp"),
                        "--json", dir.file("r.json")});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("min scaled Jacobian"), std::string::npos) << r.out;
  const std::string inp = read_file(dir.file("m.inp"));
  for (const char* s : {"FEMORAL", "TIBIAL", "INNER_RIM", "OUTER_RIM", "HORN_START", "HORN_END"}) {
    EXPECT_NE(inp.find("*SURFACE"), std::string::npos);
    EXPECT_NE(inp.find(std::string("MEDIAL_MENISCUS_") + s), std::string::npos) << s;
  }
  const auto j = read_mesh_json(dir.file("r.json"));
  EXPECT_TRUE(j["targets_met"].get<bool>());
  ASSERT_EQ(j["templates"].size(), 1u);
  const auto& t = j["templates"][0];
  EXPECT_EQ(t["method"], "sweep");
  EXPECT_LT(std::abs(t["volume_error"].get<double>()), 0.01);
  EXPECT_GE(t["min_scaled_jacobian_gauss"].get<double>(), 0.5);
  EXPECT_EQ(t["untagged_faces"], 0);
}

TEST(TemplateMeshCli, VtuRoundTripKeepsParamAndTags) {
  TempDir dir;
  write_file(dir.file("m.json"), meniscus_json(0.8));
  for (const char* element : {"hex", "tet5", "tet6"}) {
    const std::string out = dir.file(std::string("m_") + element + ".vtu");
    auto r = run_voxmesh(
        {"--quiet", "template", "mesh", dir.file("m.json"), "-o", out, "--element", element});
    // tet6 (Kuhn) misses the 15 degree target on this thin rim: exit 4, mesh written.
    ASSERT_EQ(r.exit_code, std::string(element) == "tet6" ? 4 : 0) << element << r.out << r.err;
    auto m = io::read_mesh(out);
    ASSERT_TRUE(m.is_ok()) << m.status().message();
    const auto* param = m->point_data.find("param");
    const auto* tags = m->point_data.find("surface_tags");
    ASSERT_NE(param, nullptr);
    ASSERT_NE(tags, nullptr);
    EXPECT_EQ(param->components, 3);
    EXPECT_EQ(param->count(), m->num_points());
    EXPECT_EQ(m->label_names.at(10), "medial_meniscus");
    // The referee (about 7 s each): the hexahedra, whose 5-tet view it checks.
    if (std::string(element) == "hex" && testutil::meshcheck_available()) {
      auto check = testutil::run_meshcheck(out);
      EXPECT_EQ(check.exit_code, 0) << element << check.out << check.err;
    }
  }
}

TEST(TemplateMeshCli, ErrorsAreOneLineWithTheirExitCodes) {
  TempDir dir;
  write_file(dir.file("m.json"), meniscus_json(0.8));
  auto bad_element = run_voxmesh(
      {"template", "mesh", dir.file("m.json"), "-o", dir.file("m.vtu"), "--element", "prism"});
  EXPECT_EQ(bad_element.exit_code, 2) << bad_element.err;
  auto bad_size =
      run_voxmesh({"template", "mesh", dir.file("m.json"), "-o", dir.file("m.vtu"), "--size", "0"});
  EXPECT_EQ(bad_size.exit_code, 2) << bad_size.err;
  auto missing = run_voxmesh({"template", "mesh", dir.file("none.json"), "-o", dir.file("m.vtu")});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;
  auto bad_format = run_voxmesh({"template", "mesh", dir.file("m.json"), "-o", dir.file("m.stl")});
  EXPECT_NE(bad_format.exit_code, 0);
  EXPECT_FALSE(std::ifstream(dir.file("m.stl")).good());
}

}  // namespace
}  // namespace voxmesh
