// `voxmesh check` as a referee: it reads every format voxmesh writes, checks the cells of
// the highest dimension of a mixed-dimension file and counts the rest, fails non-finite
// coordinates, says why each failed check failed (ids and positions of the first
// offenders, in text and JSON), and takes --labels/--drop/--merge for --image as `mesh`
// does, with warnings for labels the image lacks and a refusal of merge cycles.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sphere_phantom_suite.h"
#include "util/process.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// An 8 mm sphere phantom (labels 1..4), small enough to mesh into every format quickly.
class CheckCli : public testutil::SpherePhantomSuite<8> {};

// ---- every format we write --------------------------------------------------------------

struct Written {
  std::string file;
  std::vector<std::string> options;
};

TEST_F(CheckCli, ReadsEveryFormatItWrites) {
  TempDir t;
  const std::vector<Written> cases = {{"m.vtu", {}},
                                      {"m.vtk", {}},
                                      {"a.vtk", {"--ascii"}},
                                      {"m.v", {}},
                                      {"b22.msh", {}},
                                      {"a22.msh", {"--ascii"}},
                                      {"b41.msh", {"--msh-version", "4.1"}},
                                      {"a41.msh", {"--msh-version", "4.1", "--ascii"}},
                                      {"m.inp", {}},
                                      {"m.mesh", {}},
                                      {"t.msh", {"--element", "tet5"}},
                                      {"t.inp", {"--element", "tet6"}},
                                      {"t.mesh", {"--element", "tet5"}}};
  for (const Written& w : cases) {
    std::vector<std::string> args = {"mesh", phantom_, "-o", t.file(w.file)};
    args.insert(args.end(), w.options.begin(), w.options.end());
    auto m = run_voxmesh(args);
    ASSERT_EQ(m.exit_code, 0) << w.file << ": " << m.err;
    auto c = run_voxmesh(
        {"check", t.file(w.file), "--image", phantom_, "--centroids", "--json", t.file("c.json")});
    EXPECT_EQ(c.exit_code, 0) << w.file << ": " << c.out << c.err;
    EXPECT_TRUE(c.err.empty()) << w.file << ": " << c.err;
    const auto j = nlohmann::json::parse(read_file(t.file("c.json")));
    EXPECT_TRUE(j["ok"].get<bool>()) << w.file;
    EXPECT_EQ(j["volumes"].size(), 4u) << w.file;
    EXPECT_EQ(j["checked_cells"], j["cells"]) << w.file;
  }
}

// ---- mixed-dimension files -------------------------------------------------------------

// Gmsh 4.1 as Gmsh exports it: a point, a triangle on an entity without a physical group
// and three tets, which make a conforming, positively oriented pair plus one more.
constexpr const char* kGmshExport = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
1 0 1 1
7 0 0 0 0
5 0 0 0 1 1 1 0 0
1 0 0 0 1 1 1 1 42 0
$EndEntities
$Nodes
1 5 1 5
3 1 0 5
1
2
3
4
5
0 0 0
1 0 0
0 1 0
0 0 1
1 1 1
$EndNodes
$Elements
3 4 1 4
0 7 15 1
1 1
2 5 2 1
2 1 3 2
3 1 4 2
3 1 2 3 4
4 2 3 4 5
$EndElements
)";

TEST_F(CheckCli, MixedDimensionFilesCheckTheVolumeCells) {
  TempDir t;
  write_file(t.file("g.msh"), kGmshExport);
  auto c = run_voxmesh({"check", t.file("g.msh"), "--json", t.file("g.json")});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_TRUE(
      contains(c.out, "checked: the 2 cells of dimension 3; not checked: 1 triangle 1 vertex"))
      << c.out;
  const auto j = nlohmann::json::parse(read_file(t.file("g.json")));
  EXPECT_EQ(j["checked_cells"], 2);
  EXPECT_EQ(j["not_checked"]["vertex"], 1);
  EXPECT_EQ(j["not_checked"]["triangle"], 1);
  EXPECT_TRUE(j["ok"].get<bool>());

  // The same as a .vtu with vertex, line and triangle cells (meshio writes them).
  if (!testutil::program_available("/usr/bin/python3") ||
      run_process({"/usr/bin/python3", "-c", "import meshio"}).exit_code != 0) {
    GTEST_SKIP() << "python3 with meshio not installed";
  }
  const std::string script =
      "import sys, meshio, numpy as np\n"
      "p = np.array([[0,0,0],[1,0,0],[0,1,0],[0,0,1],[1,1,1]], dtype=float)\n"
      "cells = [('vertex', [[0]]), ('line', [[0,1],[1,2]]), ('triangle', [[0,2,1]]),"
      " ('tetra', [[0,1,2,3],[1,2,3,4]])]\n"
      "lab = [np.array([1]*len(c[1]), dtype='int32') for c in cells]\n"
      "meshio.write(sys.argv[1], meshio.Mesh(p, cells, cell_data={'label': lab}))\n";
  write_file(t.file("mixed.py"), script);
  ASSERT_EQ(run_process({"/usr/bin/python3", t.file("mixed.py"), t.file("x.vtu")}).exit_code, 0);
  auto v = run_voxmesh({"check", t.file("x.vtu"), "--json", t.file("x.json")});
  EXPECT_EQ(v.exit_code, 0) << v.out << v.err;
  EXPECT_TRUE(contains(v.out, "not checked: 2 line 1 triangle 1 vertex")) << v.out;
  EXPECT_EQ(nlohmann::json::parse(read_file(t.file("x.json")))["not_checked"]["line"], 2);
}

// ---- failures say why ---------------------------------------------------------------------

struct BadMesh {
  std::string name;
  std::string file;  // name with the extension that selects the reader
  std::string contents;
  std::vector<std::string> lines;  // each must appear in stdout
  std::string json_key;            // a findings key of the JSON report
  std::int64_t json_count;
  std::int64_t first_id;  // id of the first offender listed
};

class CheckFailure : public CheckCli, public testing::WithParamInterface<BadMesh> {};

TEST_P(CheckFailure, TextAndJsonNameTheOffenders) {
  const BadMesh& b = GetParam();
  TempDir t;
  write_file(t.file(b.file), b.contents);
  auto c = run_voxmesh({"check", t.file(b.file), "--json", t.file("r.json")});
  EXPECT_EQ(c.exit_code, 4) << c.out << c.err;
  for (const std::string& line : b.lines)
    EXPECT_TRUE(contains(c.out, line)) << line << "\n" << c.out;
  EXPECT_TRUE(contains(c.out, "check FAILED"));
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  EXPECT_FALSE(j["ok"].get<bool>());
  nlohmann::json finding;
  if (j["inverted_cells"]["key"] == b.json_key && j["inverted_cells"]["count"] != 0) {
    finding = j["inverted_cells"];
  }
  for (const auto& f : j["conformity"]["findings"]) {
    if (f["key"] == b.json_key) finding = f;
  }
  ASSERT_FALSE(finding.is_null()) << j.dump(1);
  EXPECT_EQ(finding["count"], b.json_count);
  ASSERT_FALSE(finding["first"].empty());
  EXPECT_EQ(finding["first"][0]["id"], b.first_id);
  EXPECT_LE(finding["first"].size(), 5u);
  EXPECT_EQ(finding["first"][0]["position"].size(), 3u);
}

// Nodes 1..5 of a unit tet and a point above: tet 1 2 3 4 is positive.
constexpr const char* kNodes =
    "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n6, 0, 0, -1\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, CheckFailure,
    testing::Values(
        BadMesh{"inverted_tet",
                "inv.inp",
                std::string(kNodes) + "*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 2, 3, 4\n"
                                      "2, 2, 4, 3, 5\n3, 1, 3, 2, 6\n",
                {"valid elements: FAILED (1 inverted)\n    cell 1 at (0.5, 0.5, 0.5)\n"},
                "inverted_cells",
                1,
                1},
        BadMesh{"nonfinite_coordinates",
                "nan.msh",
                "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 nan 0 0\n3 0 1 0\n"
                "4 0 0 inf\n5 1 1 1\n$EndNodes\n$Elements\n2\n1 4 2 1 1 1 2 3 4\n"
                "2 4 2 1 1 2 3 5 4\n$EndElements\n",
                {"2 nodes have a NaN or infinite coordinate", "node 1 at (nan, 0, 0)",
                 "node 3 at (0, 0, inf)", "valid elements: not measured"},
                "nonfinite_nodes",
                2,
                1},
        BadMesh{"unused_and_duplicate_nodes",
                "dup.mesh",
                "MeshVersionFormatted 2\nDimension 3\nVertices\n11\n0 0 0 0\n1 0 0 0\n0 1 0 0\n"
                "0 0 1 0\n1 0 0 0\n7 7 7 0\n8 8 8 0\n9 9 9 0\n10 10 10 0\n11 11 11 0\n"
                "12 12 12 0\nTetrahedra\n1\n1 2 3 4 1\nEnd\n",
                {"7 nodes are used by no cell", "node 4 at (1, 0, 0)", "node 7 at (9, 9, 9)",
                 "... 7 in all", "1 nodes duplicate another node's coordinates"},
                "unused_nodes",
                7,
                4},
        BadMesh{"overshared_face",
                "over.inp",
                std::string(kNodes) + "*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 2, 3, 4\n"
                                      "2, 1, 3, 2, 6\n3, 1, 2, 3, 5\n",
                {"conformity: FAILED", "1 faces are shared by more than two cells", "cell 0 at ("},
                "overshared_faces",
                1,
                0},
        BadMesh{"misoriented_face",
                "mis.inp",
                std::string(kNodes) + "*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 2, 3, 4\n"
                                      "2, 1, 2, 3, 5\n",
                {"1 shared faces have the same orientation in both cells",
                 "cell 0 at (0.25, 0.25, 0.25)", "cell 1 at (0.5, 0.5, 0.25)"},
                "misoriented_faces",
                1,
                0},
        // A hexahedron beside two hexahedra of half its height: a hanging node. The big
        // face and both small faces at x = 1 have mesh on their outer side.
        BadMesh{
            "hanging_node",
            "hang.inp",
            "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n4, 0, 1, 0\n5, 0, 0, 2\n6, 1, 0, 2\n"
            "7, 1, 1, 2\n8, 0, 1, 2\n9, 2, 0, 0\n10, 2, 1, 0\n11, 2, 0, 1\n12, 2, 1, 1\n"
            "13, 1, 0, 1\n14, 1, 1, 1\n15, 2, 0, 2\n16, 2, 1, 2\n"
            "*ELEMENT, TYPE=C3D8, ELSET=LABEL_1\n1, 1, 2, 3, 4, 5, 6, 7, 8\n"
            "2, 2, 9, 10, 3, 13, 11, 12, 14\n3, 13, 11, 12, 14, 6, 15, 16, 7\n",
            {"3 boundary faces lie inside the mesh (hanging node or mismatched split)",
             "cell 0 at (0.5, 0.5, 1)", "cell 1 at (1.5, 0.5, 0.5)", "cell 2 at (1.5, 0.5, 1.5)"},
            "boundary_faces_inside",
            3,
            0}),
    [](const testing::TestParamInfo<BadMesh>& i) { return i.param.name; });

// Wrong per-label volumes and centroids in the wrong label name their labels and cells.
TEST_F(CheckCli, ImageDisagreementSaysWhere) {
  TempDir t;
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", t.file("m.vtu"), "--merge", "4:3"}).exit_code, 0);
  auto c = run_voxmesh(
      {"check", t.file("m.vtu"), "--image", phantom_, "--centroids", "--json", t.file("r.json")});
  EXPECT_EQ(c.exit_code, 4) << c.out << c.err;
  EXPECT_TRUE(contains(c.out, "FAILED: beyond --volume-tol")) << c.out;
  EXPECT_TRUE(contains(c.out, "FAILED: label not in the mesh")) << c.out;
  EXPECT_TRUE(contains(c.out, "centroids in a voxel of another label")) << c.out;
  EXPECT_TRUE(contains(c.out, "    cell ")) << c.out;
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  EXPECT_GT(j["centroids"]["wrong_label"].get<std::int64_t>(), 5);
  EXPECT_EQ(j["centroids"]["first_wrong_label"].size(), 5u);
  bool label4_missing = false;
  for (const auto& v : j["volumes"]) label4_missing |= v["label"] == 4 && !v["ok"].get<bool>();
  EXPECT_TRUE(label4_missing);
}

// ---- label selection for --image ----------------------------------------------------------

TEST_F(CheckCli, ImageSelectionMatchesTheMeshedSubset) {
  TempDir t;
  const std::vector<std::vector<std::string>> selections = {{"--labels", "2,3"},
                                                            {"--drop", "1,4"},
                                                            {"--merge", "4:3", "--labels", "3"},
                                                            {"--merge", "1:2,4:3"}};
  for (const auto& sel : selections) {
    std::vector<std::string> mesh = {"mesh", phantom_, "-o", t.file("m.vtu")};
    mesh.insert(mesh.end(), sel.begin(), sel.end());
    ASSERT_EQ(run_voxmesh(mesh).exit_code, 0);
    // Against the whole image the subset fails; with the same selection it passes.
    EXPECT_EQ(run_voxmesh({"check", t.file("m.vtu"), "--image", phantom_}).exit_code, 4);
    std::vector<std::string> check = {"check", t.file("m.vtu"), "--image", phantom_, "--centroids"};
    check.insert(check.end(), sel.begin(), sel.end());
    auto c = run_voxmesh(check);
    EXPECT_EQ(c.exit_code, 0) << sel[1] << "\n" << c.out << c.err;
    EXPECT_TRUE(c.err.empty()) << c.err;
  }
}

TEST_F(CheckCli, SelectionWarningsAndRefusals) {
  TempDir t;
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", t.file("m.vtu"), "--labels", "2"}).exit_code, 0);
  // Absent labels warn (once per flag), in mesh and check alike.
  for (const std::string cmd : {"mesh", "check"}) {
    std::vector<std::string> args =
        cmd == "mesh" ? std::vector<std::string>{"mesh", phantom_, "-o", t.file("w.vtu")}
                      : std::vector<std::string>{"check", t.file("m.vtu"), "--image", phantom_};
    for (const char* a : {"--labels", "2,9", "--drop", "7", "--merge", "8:2"}) args.push_back(a);
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, 0) << cmd << ": " << r.out << r.err;
    EXPECT_TRUE(contains(r.err, "voxmesh: warning: --labels: label 9 is not in the image"))
        << r.err;
    EXPECT_TRUE(contains(r.err, "voxmesh: warning: --drop: label 7 is not in the image")) << r.err;
    EXPECT_TRUE(contains(r.err, "voxmesh: warning: --merge: label 8 is not in the image")) << r.err;
  }
  // A merge that an earlier one makes stop short warns.
  auto chain = run_voxmesh({"mesh", phantom_, "-o", t.file("c.vtu"), "--merge", "2:3,1:2"});
  EXPECT_EQ(chain.exit_code, 0) << chain.err;
  EXPECT_TRUE(contains(chain.err, "warning: --merge: 1:2 comes after 2:3")) << chain.err;
  // Cycles are refused, in both subcommands, before any reading.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"mesh", phantom_, "-o", t.file("x.vtu"), "--merge", "1:2,2:1"},
        std::vector<std::string>{"check", t.file("m.vtu"), "--image", phantom_, "--merge", "1:2",
                                 "--merge", "2:3", "--merge", "3:1"}}) {
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("voxmesh: error: --merge: label merges form a cycle", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(t.file("x.vtu")));
  // A selection without an image to apply it to is a usage error.
  auto no_image = run_voxmesh({"check", t.file("m.vtu"), "--labels", "2"});
  EXPECT_EQ(no_image.exit_code, 2);
  EXPECT_TRUE(contains(no_image.err, "give --image")) << no_image.err;
  // A selection that leaves nothing.
  auto empty = run_voxmesh({"check", t.file("m.vtu"), "--image", phantom_, "--labels", "9"});
  EXPECT_EQ(empty.exit_code, 3) << empty.err;
}

// Corrupt inputs of the new readers: one error line, exit 3.
TEST_F(CheckCli, CorruptMeshesGiveOneLine) {
  TempDir t;
  ASSERT_EQ(run_voxmesh({"mesh", phantom_, "-o", t.file("m.msh")}).exit_code, 0);
  const std::string whole = read_file(t.file("m.msh"));
  write_file(t.file("cut.msh"), whole.substr(0, whole.size() / 2));
  write_file(t.file("cut.inp"), "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 1\n");
  write_file(t.file("cut.mesh"), "MeshVersionFormatted 2\nDimension 3\nVertices\n3\n0 0 0 0\n");
  for (const char* f : {"cut.msh", "cut.inp", "cut.mesh"}) {
    auto r = run_voxmesh({"check", t.file(f)});
    EXPECT_EQ(r.exit_code, 3) << f << ": " << r.err;
    EXPECT_EQ(r.err.rfind("voxmesh: error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }
}

}  // namespace
}  // namespace voxmesh
