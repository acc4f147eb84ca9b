// The voxmesh executable end to end: reports, exit codes, one-line errors, no partial
// outputs, determinism across thread counts, and the shared referee on its meshes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sphere_phantom_suite.h"
#include "util/process.h"
#include "util/synthetic.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

// Counts files in dir (temporary files must not be left behind).
int count_files(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

// A shared 4 mm phantom image for the suite.
class Cli : public testutil::SpherePhantomSuite<4> {};

TEST_F(Cli, InfoReportsLabels) {
  TempDir t;
  auto r = run_voxmesh({"info", phantom_, "--json", t.file("info.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_file(t.file("info.json")));
  EXPECT_EQ(j["size"][0], 50);
  EXPECT_EQ(j["labels"].size(), 5u);  // background + 4 shells
  EXPECT_EQ(j["convention"], "LPS");
}

TEST_F(Cli, MeshReportAndVolumes) {
  TempDir t;
  auto r = run_voxmesh({"mesh", phantom_, "-o", t.file("m.vtu"), "--element", "tet5", "--json",
                        t.file("r.json"), "--check"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bandwidth"), std::string::npos);
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  EXPECT_EQ(j["element"], "tet5");
  EXPECT_EQ(j["elements"].get<long long>(), 5 * j["bricks"].get<long long>());
  EXPECT_TRUE(j["quality"]["all_valid"].get<bool>());
  EXPECT_TRUE(j["conformity"]["ok"].get<bool>());
  EXPECT_NEAR(j["labels"][0]["min_dihedral_deg"].get<double>(), 54.7356, 1e-3);
  // Our own check agrees, including per-label volumes and centroids.
  auto c = run_voxmesh({"check", t.file("m.vtu"), "--image", phantom_, "--centroids"});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

// A RAS mesh records its frame: check converts it back without being told, and --ras
// overrides the record (with a warning when it disagrees).
TEST_F(Cli, RasMeshesRecordTheirFrame) {
  TempDir t;
  for (const char* ext : {".vtu", ".vtk", ".v"}) {
    const std::string out = t.file(std::string("ras") + ext);
    auto r = run_voxmesh({"mesh", phantom_, "-o", out, "--element", "tet5", "--ras"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("RAS coordinates"), std::string::npos) << r.out;
    auto c =
        run_voxmesh({"check", out, "--image", phantom_, "--centroids", "--json", t.file("c.json")});
    EXPECT_EQ(c.exit_code, 0) << ext << c.out << c.err;
    EXPECT_NE(c.out.find("frame: RAS (recorded)"), std::string::npos) << c.out;
    EXPECT_EQ(nlohmann::json::parse(read_file(t.file("c.json")))["frame"], "RAS");
  }
  const std::string lps = t.file("lps.vtu");
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", lps}).exit_code, 0);
  auto c = run_voxmesh({"check", lps, "--ras"});
  EXPECT_NE(c.out.find("frame: RAS (from --ras)"), std::string::npos) << c.out;
  EXPECT_NE(c.err.find("records frame LPS; --ras overrides it"), std::string::npos) << c.err;
}

TEST_F(Cli, ShiftReportsNodesAndSphereError) {
  TempDir t;
  auto plain = run_voxmesh({"mesh", phantom_, "-o", t.file("p.vtu")});
  auto shifted = run_voxmesh(
      {"mesh", phantom_, "-o", t.file("s.vtu"), "--shift", "0.3", "--json", t.file("s.json")});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(shifted.exit_code, 0) << shifted.err;
  const auto j = nlohmann::json::parse(read_file(t.file("s.json")));
  EXPECT_GT(j["shift"]["surface_nodes"].get<long long>(), 0);
  EXPECT_GT(j["shift"]["interface_nodes"].get<long long>(), 0);
  EXPECT_GE(j["quality"]["total"]["min_scaled_jacobian_corner"].get<double>(), 0.1 - 1e-9);
  auto e0 = run_voxmesh(
      {"check", t.file("p.vtu"), "--sphere", "78,80,86,92", "--json", t.file("e0.json")});
  auto e1 = run_voxmesh(
      {"check", t.file("s.vtu"), "--sphere", "78,80,86,92", "--json", t.file("e1.json")});
  ASSERT_EQ(e0.exit_code, 0) << e0.out;
  ASSERT_EQ(e1.exit_code, 0) << e1.out;
  const double m0 = nlohmann::json::parse(read_file(t.file("e0.json")))["sphere_error_mm"]["mean"];
  const double m1 = nlohmann::json::parse(read_file(t.file("e1.json")))["sphere_error_mm"]["mean"];
  EXPECT_LT(m1, m0);
}

TEST_F(Cli, SameBytesWhateverTheThreadCount) {
  TempDir t;
  for (const char* ext : {".vtu", ".vtk", ".msh", ".inp", ".mesh", ".v"}) {
    for (const char* element : {"hex", "tet5"}) {
      const std::string a = t.file(std::string("one") + ext), b = t.file(std::string("two") + ext);
      auto r1 = run_voxmesh(
          {"--threads", "1", "mesh", phantom_, "-o", a, "--element", element, "--shift", "0.2"});
      auto r2 = run_voxmesh(
          {"--threads", "2", "mesh", phantom_, "-o", b, "--element", element, "--shift", "0.2"});
      ASSERT_EQ(r1.exit_code, 0) << ext << r1.err;
      ASSERT_EQ(r2.exit_code, 0) << ext << r2.err;
      EXPECT_EQ(read_file(a), read_file(b)) << ext << " " << element;
    }
  }
}

// One test per element type, so that CTest runs them side by side (a minute each).
class CliReferee : public Cli, public testing::WithParamInterface<const char*> {};

TEST_P(CliReferee, AcceptsEveryFormat) {
  if (!testutil::meshcheck_available())
    GTEST_SKIP() << "meshcheck or python3-meshio/nibabel missing";
  TempDir t;
  const std::string element = GetParam();
  for (const char* ext : {".vtu", ".msh", ".v"}) {
    const std::string out = t.file(element + ext);
    auto r = run_voxmesh({"mesh", phantom_, "-o", out, "--element", element});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto mc = testutil::run_meshcheck(out, {"--image", phantom_});
    EXPECT_EQ(mc.exit_code, 0) << element << ext << "\n" << mc.out << mc.err;
  }
  const std::string shifted = t.file(element + "_shift.vtu");
  auto r = run_voxmesh({"mesh", phantom_, "-o", shifted, "--element", element, "--shift", "0.3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto mc = testutil::run_meshcheck(shifted, {"--min-scaled-jacobian", "0.0999"});
  EXPECT_EQ(mc.exit_code, 0) << element << " shifted\n" << mc.out << mc.err;
}

INSTANTIATE_TEST_SUITE_P(EveryElementType, CliReferee, testing::Values("hex", "tet5", "tet6"),
                         [](const testing::TestParamInfo<const char*>& i) {
                           return std::string(i.param);
                         });

// Bad input: one line on stderr, a non-zero exit code, no output file.
struct BadCase {
  std::string name;
  std::vector<std::string> args;  // "@IMG" = the phantom, "@OUT" = output path
  int exit_code;
  std::string message = "";  // when set, a part of the error line
};

class CliBadInput : public Cli, public testing::WithParamInterface<BadCase> {};

TEST_P(CliBadInput, OneLineErrorNoOutput) {
  TempDir t;
  const std::string out = t.file("out.vtu");
  std::ofstream(t.file("text.nii.gz")) << "this is not an image\n";
  std::vector<std::string> args;
  for (auto a : GetParam().args) {
    if (a == "@IMG") a = phantom_;
    if (a == "@OUT") a = out;
    if (a == "@TEXT") a = t.file("text.nii.gz");
    if (a == "@NODIR") a = t.file("missing/dir/out.vtu");
    args.push_back(a);
  }
  auto r = run_voxmesh(args);
  EXPECT_EQ(r.exit_code, GetParam().exit_code) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(count_files(t.path()), 1);  // only text.nii.gz: no temporary left behind
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find("voxmesh: error:"), 0u) << r.err;
  // One line (CLI11 usage errors add a "Run with --help" hint line).
  const auto first_newline = r.err.find('\n');
  EXPECT_NE(first_newline, std::string::npos);
  if (GetParam().exit_code != 2) {
    EXPECT_EQ(first_newline + 1, r.err.size()) << r.err;
  }
  EXPECT_NE(r.err.find(GetParam().message), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    testing::Values(
        BadCase{"missing_file", {"mesh", "/nonexistent/x.nii.gz", "-o", "@OUT"}, 3},
        BadCase{"unknown_image_ext", {"mesh", "/etc/hostname", "-o", "@OUT"}, 3},
        BadCase{"text_as_nifti", {"mesh", "@TEXT", "-o", "@OUT"}, 3},
        BadCase{"unknown_mesh_ext", {"mesh", "@IMG", "-o", "@OUT.xyz"}, 2},
        BadCase{"surface_only_format", {"mesh", "@IMG", "-o", "@OUT.stl"}, 2},
        BadCase{"bad_element", {"mesh", "@IMG", "-o", "@OUT", "--element", "tet4"}, 2},
        BadCase{"emin_zero",
                {"mesh", "@IMG", "-o", "@OUT", "--emin", "0"},
                2,
                "error: --emin: brick edge e_min must be an integer >= 1 (got 0)"},
        BadCase{"shift_too_big", {"mesh", "@IMG", "-o", "@OUT", "--shift", "0.4"}, 2},
        BadCase{"shift_negative", {"mesh", "@IMG", "-o", "@OUT", "--shift-surface", "-0.1"}, 2},
        BadCase{"no_labels_left",
                {"mesh", "@IMG", "-o", "@OUT", "--labels", "77"},
                3,
                "no non-background voxel left after label selection (--labels: label 77 is "
                "not in the image)"},
        BadCase{"label_out_of_range", {"mesh", "@IMG", "-o", "@OUT", "--labels", "70000"}, 2},
        BadCase{"bad_merge", {"mesh", "@IMG", "-o", "@OUT", "--merge", "4-3"}, 2},
        BadCase{"keep_and_drop",
                {"mesh", "@IMG", "-o", "@OUT", "--labels", "1", "--drop", "1"},
                2,
                "error: --labels/--drop: label 1 is both kept and dropped"},
        BadCase{"keep_background",
                {"mesh", "@IMG", "-o", "@OUT", "--labels", "2,0"},
                2,
                "error: --labels: the label selection cannot keep background label 0"},
        BadCase{"merge_background",
                {"mesh", "@IMG", "-o", "@OUT", "--merge", "0:3"},
                2,
                "error: --merge: cannot merge background label 0 into a tissue"},
        BadCase{"ras_and_lps", {"mesh", "@IMG", "-o", "@OUT", "--ras", "--lps"}, 2},
        BadCase{"unwritable_output", {"mesh", "@IMG", "-o", "@NODIR"}, 1},
        BadCase{"no_subcommand", {}, 2}, BadCase{"missing_output", {"mesh", "@IMG"}, 2},
        BadCase{"phantom_bad_radii",
                {"phantom", "sphere4", "-o", "@OUT", "--radii", "5,3"},
                2,
                "error: --radii: phantom radii must be positive and strictly increasing"},
        BadCase{"phantom_bad_voxel",
                {"phantom", "sphere4", "-o", "@OUT", "--voxel", "0"},
                2,
                "error: --voxel: phantom voxel edge must be a positive size in mm"},
        BadCase{"phantom_bad_extent",
                {"phantom", "sphere4", "-o", "@OUT", "--extent", "0"},
                2,
                "error: --extent: phantom extent must be a positive size in mm"},
        BadCase{"check_missing", {"check", "/nonexistent.vtu"}, 3}),
    [](const testing::TestParamInfo<BadCase>& i) { return i.param.name; });

TEST_F(Cli, LabelSelection) {
  TempDir t;
  auto r = run_voxmesh({"mesh", phantom_, "-o", t.file("m.vtu"), "--labels", "3,4", "--merge",
                        "4:3", "--json", t.file("r.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  ASSERT_EQ(j["labels"].size(), 1u);
  EXPECT_EQ(j["labels"][0]["label"], 3);
  auto d = run_voxmesh(
      {"mesh", phantom_, "-o", t.file("d.vtu"), "--drop", "1,2", "--json", t.file("d.json")});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(nlohmann::json::parse(read_file(t.file("d.json")))["labels"].size(), 2u);
}

}  // namespace
}  // namespace voxmesh
