// `voxmesh improve`: round trips through every format it reads and writes (positions
// change only), tangled meshes untangled (checked by `voxmesh check` on the file read
// back), exit codes 0 / 4, one-line errors, the JSON report, and never a half-written or
// worse output.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "util/process.h"
#include "voxmesh/io/mesh_io.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_voxmesh;
using testutil::TempDir;

bool improve_contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

int lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// The 8 mm sphere phantom (labels 1..4, radii 78 80 86 92 mm) meshed in hexahedra and tet5,
// and the same meshes with the nodes well inside label 1 (r < 40 mm, far from its surface)
// displaced at random by up to 0.45 of the 8 mm edge per axis: tangled.
class ImproveCli : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    phantom_ = dir_->file("p8.nii.gz");
    auto r = run_voxmesh({"phantom", "sphere4", "-o", phantom_, "--voxel", "8"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* element : {"hex", "tet5"}) {
      const std::string clean = dir_->file(std::string(element) + ".vtu");
      r = run_voxmesh({"mesh", phantom_, "-o", clean, "--element", element});
      ASSERT_EQ(r.exit_code, 0) << r.err;
      auto m = io::read_mesh(clean);
      ASSERT_TRUE(m) << m.status().message();
      std::mt19937 rng(17);
      std::uniform_real_distribution<double> d(-0.45 * 8, 0.45 * 8);
      for (std::int64_t i = 0; i < m->num_points(); ++i) {
        double* p = m->points.data() + 3 * i;
        if (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) >= 40) continue;
        for (int a = 0; a < 3; ++a) p[a] += d(rng);
      }
      const std::string tangled = dir_->file(std::string(element) + "_tangled.vtu");
      ASSERT_TRUE(io::write_mesh(*m, tangled));
    }
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string tangled(const std::string& element) {
    return dir_->file(element + "_tangled.vtu");
  }
  static std::string clean(const std::string& element) { return dir_->file(element + ".vtu"); }
  static TempDir* dir_;
  static std::string phantom_;
};
TempDir* ImproveCli::dir_ = nullptr;
std::string ImproveCli::phantom_;

nlohmann::json check_json(const std::string& mesh, const std::string& json) {
  auto c = run_voxmesh({"check", mesh, "--json", json});
  EXPECT_TRUE(c.exit_code == 0 || c.exit_code == 4) << c.err;
  return nlohmann::json::parse(read_file(json));
}

TEST_F(ImproveCli, TangledMeshesAreUntangled) {
  TempDir t;
  for (const char* element_c : {"hex", "tet5"}) {
    const std::string element = element_c;
    // The input really is tangled.
    const auto before = check_json(tangled(element), t.file("before.json"));
    ASSERT_GT(before["quality"]["inverted"].get<std::int64_t>(), 0) << element;
    const std::string out = t.file(element + "_fixed.vtu");
    auto r = run_voxmesh(
        {"improve", tangled(element), "-o", out, "--fix-boundary", "--json", t.file("r.json")});
    EXPECT_EQ(r.exit_code, 0) << element << ": " << r.out << r.err;
    const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
    EXPECT_GT(j["before"]["inverted_cells"].get<std::int64_t>(), 0) << element;
    EXPECT_EQ(j["after"]["inverted_cells"], 0) << element;
    EXPECT_EQ(j["after"]["inverted_gauss_points"], 0) << element;
    // Read back by the referee: valid and conforming.
    auto c = run_voxmesh({"check", out});
    EXPECT_EQ(c.exit_code, 0) << element << ": " << c.out;
    if (testutil::meshcheck_available()) {
      auto mc = testutil::run_meshcheck(out);
      EXPECT_EQ(mc.exit_code, 0) << element << ": " << mc.out << mc.err;
    }
  }
}

// --no-laplacian-start: Ceres' untangling stage alone removes every fold (the targets may
// be missed: exit 0 or 4), and the report says which start was used.
TEST_F(ImproveCli, CeresAloneUntanglesWithoutTheLaplacianStart) {
  TempDir t;
  for (const char* element : {"hex", "tet5"}) {
    const std::string out = t.file(std::string(element) + "_ceres.vtu");
    auto r = run_voxmesh({"improve", tangled(element), "-o", out, "--no-laplacian-start",
                          "--max-iterations", "40", "--json", t.file("r.json")});
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 4) << element << ": " << r.out << r.err;
    const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
    EXPECT_EQ(j["laplacian_start"], false) << element;
    EXPECT_GT(j["before"]["inverted_cells"].get<std::int64_t>(), 0) << element;
    EXPECT_EQ(j["after"]["inverted_cells"], 0) << element;
    EXPECT_EQ(j["after"]["inverted_gauss_points"], 0) << element;
  }
}

// Positions change only; the clean mesh (nothing to improve) keeps the run short, the
// tangled one goes through .vtu in TangledMeshesAreUntangled.
TEST_F(ImproveCli, RoundTripsThroughEveryFormatKeepLabelsAndCells) {
  TempDir t;
  auto in = io::read_mesh(clean("hex"));
  ASSERT_TRUE(in);
  for (const char* ext_c : {".vtu", ".vtk", ".msh", ".inp", ".mesh", ".v"}) {
    const std::string ext = ext_c;
    const std::string src = t.file("in" + ext);
    ASSERT_TRUE(io::write_mesh(*in, src)) << ext;
    for (const std::string& out_ext : {ext, std::string(".vtu")}) {
      const std::string out = t.file("out" + out_ext);
      auto r = run_voxmesh({"improve", src, "-o", out});
      EXPECT_EQ(r.exit_code, 0) << ext << " -> " << out_ext << ": " << r.err;
      auto back = io::read_mesh(out);
      ASSERT_TRUE(back) << ext << " -> " << out_ext << ": " << back.status().message();
      auto src_back = io::read_mesh(src);
      ASSERT_TRUE(src_back);
      EXPECT_EQ(back->num_cells(), src_back->num_cells()) << ext;
      EXPECT_EQ(back->num_points(), src_back->num_points()) << ext;
      EXPECT_EQ(back->labels, src_back->labels) << ext << " -> " << out_ext;
      EXPECT_EQ(back->connectivity, src_back->connectivity) << ext << " -> " << out_ext;
      auto c = run_voxmesh({"check", out});
      EXPECT_EQ(c.exit_code, 0) << ext << " -> " << out_ext << ": " << c.out;
    }
  }
}

TEST_F(ImproveCli, KeepsNamesAndAttributes) {
  TempDir t;
  auto in = io::read_mesh(tangled("tet5"));
  ASSERT_TRUE(in);
  in->label_names = {{1, "brain"}, {4, "scalp"}};
  std::vector<double> ids(static_cast<std::size_t>(in->num_cells()));
  for (std::size_t c = 0; c < ids.size(); ++c) ids[c] = static_cast<double>(c);
  in->cell_data.set(mesh::Attribute::float64("cell_id", 1, ids));
  const std::string src = t.file("named.vtu");
  ASSERT_TRUE(io::write_mesh(*in, src));
  auto r = run_voxmesh({"improve", src, "-o", t.file("out.vtu")});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  auto back = io::read_mesh(t.file("out.vtu"));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->label_names, in->label_names);
  ASSERT_NE(back->cell_data.find("cell_id"), nullptr);
}

TEST_F(ImproveCli, MissedTargetExitsFourAndStillWritesAValidMesh) {
  TempDir t;
  // A tet5 staircase mesh cannot reach 60 degree dihedral angles with its boundary fixed.
  const std::string out = t.file("out.vtu");
  auto r = run_voxmesh(
      {"improve", clean("tet5"), "-o", out, "--target-dihedral", "60", "--json", t.file("r.json")});
  EXPECT_EQ(r.exit_code, 4) << r.out << r.err;
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  EXPECT_EQ(j["exit_code"], 4);
  EXPECT_EQ(j["after"]["inverted_cells"], 0);
  EXPECT_GE(j["after"]["min_dihedral_deg"].get<double>(),
            j["before"]["min_dihedral_deg"].get<double>() - 1e-9);
  auto c = run_voxmesh({"check", out});
  EXPECT_EQ(c.exit_code, 0) << c.out;
}

TEST_F(ImproveCli, JsonReportsBeforeAfterAndStages) {
  TempDir t;
  auto r =
      run_voxmesh({"improve", tangled("hex"), "-o", t.file("o.vtu"), "--json", t.file("r.json")});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  for (const char* key :
       {"input", "output", "outcome", "before", "after", "stages", "notes", "free_nodes", "roles",
        "node_classes", "targets", "region", "rings", "phase_seconds", "exit_code"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"inverted_cells", "inverted_corners", "inverted_gauss_points",
                          "scaled_jacobian", "surface_distance_mean_mm"}) {
    EXPECT_TRUE(j["before"].contains(key)) << key;
    EXPECT_TRUE(j["after"].contains(key)) << key;
  }
  EXPECT_GT(j["free_nodes"].get<std::int64_t>(), 0);
  EXPECT_FALSE(j["stages"].empty());
  EXPECT_EQ(j["roles"]["on_surface"], 0) << "boundary fixed by default";
  EXPECT_TRUE(improve_contains(r.out, "inverted elements"));
  EXPECT_TRUE(improve_contains(r.out, "hex scaled Jacobian min"));
}

TEST_F(ImproveCli, SurfaceFromTheImageHoldsNodesOnIt) {
  TempDir t;
  // Few iterations: the property tested is which nodes are held, not how well.
  auto r = run_voxmesh({"improve", clean("hex"), "-o", t.file("o.vtu"), "--surface", phantom_,
                        "--max-iterations", "5", "--json", t.file("r.json")});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const auto j = nlohmann::json::parse(read_file(t.file("r.json")));
  EXPECT_GT(j["roles"]["on_surface"].get<std::int64_t>(), 0);
  EXPECT_GT(j["after"]["held_nodes"].get<std::int64_t>(), 0);
  EXPECT_TRUE(j["after"].contains("surface_distance_mean_voxels"));
  EXPECT_EQ(j["after"]["inverted_cells"], 0);
  // IMAGE:LABEL: the outer boundary of label 4 only.
  r = run_voxmesh({"improve", clean("hex"), "-o", t.file("o4.vtu"), "--surface", phantom_ + ":4",
                   "--max-iterations", "5", "--json", t.file("r4.json")});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  const auto j4 = nlohmann::json::parse(read_file(t.file("r4.json")));
  EXPECT_EQ(j4["surface"]["label"], 4);
  EXPECT_GT(j4["roles"]["on_surface"].get<std::int64_t>(), 0);
  EXPECT_LT(j4["roles"]["on_surface"].get<std::int64_t>(),
            j["roles"]["on_surface"].get<std::int64_t>())
      << "interfaces are fixed with IMAGE:LABEL";
}

struct ImproveBadCase {
  std::vector<std::string> args;  // after "improve"
  int exit_code;
  std::string says;
};

TEST_F(ImproveCli, ErrorsAreOneLineAndWriteNothing) {
  TempDir t;
  const std::string out = t.file("out.vtu");
  // A surface mesh, and an image that does not contain the mesh (a 50 mm cube).
  ASSERT_EQ(run_voxmesh({"surface", clean("hex"), "-o", t.file("skin.vtu")}).exit_code, 0);
  const std::string small = t.file("small.nii.gz");
  ASSERT_EQ(run_voxmesh({"phantom", "sphere4", "-o", small, "--voxel", "5", "--extent", "50",
                         "--radii", "5,10,15,20"})
                .exit_code,
            0);
  const std::string m = clean("hex");
  const std::vector<ImproveBadCase> cases = {
      {{t.file("missing.vtu"), "-o", out}, 3, "missing.vtu"},
      {{phantom_, "-o", out}, 3, ""},
      {{t.file("skin.vtu"), "-o", out}, 3, "no volume cells"},
      {{m, "-o", out, "--fix-boundary", "--surface", phantom_}, 2, "--fix-boundary"},
      {{m, "-o", out, "--rings", "-1"}, 2, "--rings"},
      {{m, "-o", out, "--region", "some"}, 2, "--region"},
      {{m, "-o", t.file("out.stl")}, 2, ".stl"},
      {{m, "-o", t.file("out.xyz")}, 2, ""},
      {{m, "-o", m}, 2, ""},
      {{m, "-o", out, "--surface", phantom_ + ":9"}, 3, "label 9"},
      {{m, "-o", out, "--surface", t.file("none.nii.gz")}, 3, "none.nii.gz"},
      {{m, "-o", out, "--surface", small}, 3, "does not contain the mesh"},
      {{m, "-o", t.file("no/such/dir/out.vtu")}, 1, ""},
  };
  for (const ImproveBadCase& c : cases) {
    std::vector<std::string> args = {"improve"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    std::string cmd;
    for (const auto& a : c.args) cmd += a + " ";
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, c.exit_code) << cmd << r.err;
    EXPECT_EQ(lines(r.err), 1) << cmd << r.err;
    EXPECT_TRUE(improve_contains(r.err, "voxmesh: error: ")) << cmd << r.err;
    EXPECT_TRUE(improve_contains(r.err, c.says)) << cmd << r.err;
  }
  // Nothing written, no temporary left behind.
  const std::vector<std::string> expected = {"skin.vtu", "small.nii.gz"};
  EXPECT_EQ(t.listing(), expected);
}

TEST_F(ImproveCli, MeshImproveShiftBeyond03) {
  TempDir t;
  auto r = run_voxmesh({"mesh", phantom_, "-o", t.file("s.vtu"), "--shift", "0.45"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(improve_contains(r.err, "--improve")) << r.err;
  r = run_voxmesh({"mesh", phantom_, "-o", t.file("s.vtu"), "--smooth-surface"});
  EXPECT_EQ(r.exit_code, 2) << "--smooth-surface needs --improve";
  r = run_voxmesh({"mesh", phantom_, "-o", t.file("s.vtu"), "--shift", "0.45", "--improve",
                   "--json", t.file("s.json")});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(improve_contains(r.out, "optimiser:")) << r.out;
  const auto j = nlohmann::json::parse(read_file(t.file("s.json")));
  ASSERT_TRUE(j["improve"].is_object());
  EXPECT_TRUE(j["improve"].contains("stages"));
  EXPECT_TRUE(j["quality"]["all_valid"].get<bool>());
  auto c = run_voxmesh({"check", t.file("s.vtu")});
  EXPECT_EQ(c.exit_code, 0) << c.out;
}

}  // namespace
}  // namespace voxmesh
