// What solver users need around the mesh: tissue names in every format, separated parts
// with both sides of each interface as *SURFACE, box and outer node sets, surface
// triangles in .msh; and CalculiX running a tied deck on our .inp unedited.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "util/process.h"
#include "util/synthetic.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/operations.h"

namespace voxmesh {
namespace {

using testutil::read_file;
using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

// nx x ny x nz voxels of 1 mm; label 1 below z = nz/2, label 2 above, filling the image.
std::string write_bar(const TempDir& dir, int nx = 4, int ny = 4, int nz = 8,
                      const Eigen::Matrix3d& direction = Eigen::Matrix3d::Identity()) {
  auto im =
      testutil::blank(nx, ny, nz, Eigen::Vector3d::Ones(), direction, Eigen::Vector3d(3, -2, 1));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) im.at(i, j, k) = 2 * k < nz ? 1 : 2;
  const std::string path = dir.file("bar.nii.gz");
  EXPECT_TRUE(io::write_label_image(im, path).is_ok());
  return path;
}

// The parts of an .inp a test looks at: node coordinates and every *NSET / *ELSET /
// *SURFACE by name, with the lines of each block.
struct Deck {
  std::map<long, std::array<double, 3>> nodes;
  std::map<std::string, std::vector<long>> nsets;
  std::map<std::string, std::vector<std::string>> surfaces;
  std::map<std::string, long> elset_elements;
  std::vector<std::string> label_comments;
};

std::string option_value(const std::string& line, const std::string& key) {
  const auto at = line.find(key + "=");
  if (at == std::string::npos) return "";
  const auto begin = at + key.size() + 1;
  return line.substr(begin, line.find(',', begin) - begin);
}

Deck parse_deck(const std::string& path) {
  Deck d;
  std::istringstream in(read_file(path));
  std::string line, block, name;
  while (std::getline(in, line)) {
    if (line.rfind("** voxmesh label", 0) == 0) {
      d.label_comments.push_back(line);
      continue;
    }
    if (line.rfind("*", 0) == 0) {
      block = line.substr(0, line.find(','));
      name = block == "*NSET"      ? option_value(line, "NSET")
             : block == "*SURFACE" ? option_value(line, "NAME")
             : block == "*ELEMENT" ? option_value(line, "ELSET")
                                   : "";
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    if (block == "*NODE") {
      long id;
      std::array<double, 3> x;
      fields >> id >> x[0] >> x[1] >> x[2];
      d.nodes[id] = x;
    } else if (block == "*NSET") {
      long id;
      while (fields >> id) d.nsets[name].push_back(id);
    } else if (block == "*SURFACE") {
      d.surfaces[name].push_back(line);
    } else if (block == "*ELEMENT") {
      ++d.elset_elements[name];
    }
  }
  return d;
}

// ---- CalculiX acceptance ---------------------------------------------------------------

// Uniaxial tension of the two-material bar: rollers on XMIN / YMIN / ZMIN, ZMAX pulled by
// u = 0.08 mm. Poisson's ratio 0, so the exact solution is linear (every element type
// reproduces it) and the total force on ZMAX is u A / (L1 / E1 + L2 / E2) = 0.08 * 16 /
// (4 / 1000 + 4 / 500) = 106.667 N.
std::string master_deck(const std::string& include, const std::string& interaction,
                        double displacement = 0.08) {
  return "*INCLUDE, INPUT=" + include +
         "\n"
         "*MATERIAL, NAME=STIFF\n*ELASTIC\n1000., 0.\n"
         "*MATERIAL, NAME=SOFT\n*ELASTIC\n500., 0.\n"
         "*SOLID SECTION, ELSET=BONE, MATERIAL=STIFF\n"
         "*SOLID SECTION, ELSET=CARTILAGE, MATERIAL=SOFT\n" +
         interaction +
         "*BOUNDARY\nZMIN, 3, 3, 0.\nXMIN, 1, 1, 0.\nYMIN, 2, 2, 0.\n"
         "*STEP\n*STATIC\n*BOUNDARY\nZMAX, 3, 3, " +
         std::to_string(displacement) +
         "\n"
         "*NODE PRINT, NSET=ZMAX, TOTALS=ONLY\nRF\n*END STEP\n";
}

constexpr double kExactForce = 0.08 * 16 / (4.0 / 1000 + 4.0 / 500);

// Runs ccx on `job`.inp in `dir`; the total z force on ZMAX from the .dat file.
double run_ccx(const TempDir& dir, const std::string& job) {
  auto r = run_process({"sh", "-c", "cd '" + dir.path() + "' && ccx " + job}, 120);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string dat = read_file(dir.file(job + ".dat"));
  const auto at = dat.find("total force");
  EXPECT_NE(at, std::string::npos) << dat << r.out;
  if (at == std::string::npos) return NAN;
  std::istringstream values(dat.substr(dat.find('\n', at)));
  double fx = 0, fy = 0, fz = NAN;
  values >> fx >> fy >> fz;
  return fz;
}

class CalculixTie : public testing::TestWithParam<std::string> {};

TEST_P(CalculixTie, TiedSeparatedPartsCarryTheExactLoadUntiedOnesNone) {
  if (!testutil::program_available("ccx")) GTEST_SKIP() << "ccx (calculix-ccx) not installed";
  TempDir t;
  const std::string bar = write_bar(t);
  const std::vector<std::string> common = {"--element", GetParam(), "--names",
                                           "1=bone,2=cartilage"};
  auto mesh = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"mesh", bar, "-o", t.file(out)};
    args.insert(args.end(), common.begin(), common.end());
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = run_voxmesh(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  };
  mesh("glued.inp", {});
  mesh("parts.inp", {"--separate", "2:1", "--renumber", "rcm"});  // sets follow renumbering

  const Deck parts = parse_deck(t.file("parts.inp"));
  ASSERT_TRUE(parts.surfaces.count("S_BONE_CARTILAGE") && parts.surfaces.count("S_CARTILAGE_BONE"));
  EXPECT_EQ(parts.surfaces.at("S_BONE_CARTILAGE").size(),
            parts.surfaces.at("S_CARTILAGE_BONE").size());
  EXPECT_EQ(parts.nsets.at("N_BONE_CARTILAGE").size(), 25u);  // 5 x 5 interface nodes ...
  EXPECT_EQ(parts.nsets.at("N_CARTILAGE_BONE").size(), 25u);  // ... each side its own copy
  EXPECT_EQ(parts.nodes.size(), parse_deck(t.file("glued.inp")).nodes.size() + 25);

  write_file(t.file("glued_job.inp"), master_deck("glued.inp", ""));
  write_file(t.file("tied_job.inp"),
             master_deck("parts.inp", "*TIE, NAME=BOND\nS_CARTILAGE_BONE, S_BONE_CARTILAGE\n"));
  write_file(t.file("loose_job.inp"), master_deck("parts.inp", ""));
  const double glued = run_ccx(t, "glued_job");
  const double tied = run_ccx(t, "tied_job");
  const double loose = run_ccx(t, "loose_job");
  EXPECT_NEAR(glued, kExactForce, 1e-6 * kExactForce);
  EXPECT_NEAR(tied, kExactForce, 1e-6 * kExactForce);
  EXPECT_NEAR(tied, glued, 1e-6 * kExactForce);
  // Untied, the upper part only follows ZMAX: no force goes through the interface.
  EXPECT_LT(std::abs(loose), 1e-6 * kExactForce);
}

// The same parts in hard-ish contact (linear penalty, surface to surface): pressed
// together they carry the exact force (within the penalty's give), pulled apart nothing.
TEST_P(CalculixTie, ContactPairTransmitsCompressionOnly) {
  if (!testutil::program_available("ccx")) GTEST_SKIP() << "ccx (calculix-ccx) not installed";
  TempDir t;
  const std::string bar = write_bar(t);
  auto r = run_voxmesh({"mesh", bar, "-o", t.file("parts.inp"), "--element", GetParam(), "--names",
                        "1=bone,2=cartilage", "--separate-all"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string contact =
      "*SURFACE INTERACTION, NAME=TOUCH\n*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n1.e7\n"
      "*CONTACT PAIR, INTERACTION=TOUCH, TYPE=SURFACE TO SURFACE\n"
      "S_CARTILAGE_BONE, S_BONE_CARTILAGE\n";
  write_file(t.file("press.inp"), master_deck("parts.inp", contact, -0.08));
  write_file(t.file("pull.inp"), master_deck("parts.inp", contact, 0.08));
  EXPECT_NEAR(run_ccx(t, "press"), -kExactForce, 1e-3 * kExactForce);
  EXPECT_LT(std::abs(run_ccx(t, "pull")), 1e-6 * kExactForce);
}

INSTANTIATE_TEST_SUITE_P(Elements, CalculixTie, testing::Values("hex", "tet5", "tet6"));

// ---- sets in the .inp ------------------------------------------------------------------

TEST(SolverSets, BoxNodeSetsAreTheIndexBoxFacesAlsoWhenOblique) {
  TempDir t;
  const Eigen::Matrix3d rotation = testutil::oblique_rotation();
  const std::string bar = write_bar(t, 3, 4, 6, rotation);
  auto r = run_voxmesh({"mesh", bar, "-o", t.file("bar.inp"), "--shift", "0.3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Deck d = parse_deck(t.file("bar.inp"));
  auto image = io::read_label_image(bar);
  ASSERT_TRUE(image.is_ok());
  const auto& g = image->geometry();
  const int size[3] = {3, 4, 6};
  const char* names[3][2] = {{"XMIN", "XMAX"}, {"YMIN", "YMAX"}, {"ZMIN", "ZMAX"}};
  for (int a = 0; a < 3; ++a) {
    for (int s = 0; s < 2; ++s) {
      ASSERT_TRUE(d.nsets.count(names[a][s])) << names[a][s];
      const std::set<long> set(d.nsets.at(names[a][s]).begin(), d.nsets.at(names[a][s]).end());
      const double plane = s == 0 ? -0.5 : size[a] - 0.5;
      long on_plane = 0;
      for (const auto& [id, x] : d.nodes) {
        const Eigen::Vector3d index = g.physical_to_index(Eigen::Vector3d(x[0], x[1], x[2]));
        const bool on = std::abs(index[a] - plane) < 1e-6;
        on_plane += on;
        EXPECT_EQ(on, set.count(id) == 1) << names[a][s] << " node " << id;
      }
      // The bar fills the image: every lattice node of that face.
      const int n1 = size[(a + 1) % 3] + 1, n2 = size[(a + 2) % 3] + 1;
      EXPECT_EQ(on_plane, n1 * n2) << names[a][s];
    }
  }
  // Outer surfaces per label, no interface in them.
  EXPECT_EQ(d.surfaces.at("S_LABEL_1_OUTER").size(), 3u * 4 + 2 * (3 + 4) * 3);
  EXPECT_EQ(d.label_comments,
            (std::vector<std::string>{"** voxmesh label 1 LABEL_1", "** voxmesh label 2 LABEL_2"}));
}

// ---- tissue names in every format ------------------------------------------------------

class TissueNames : public testing::TestWithParam<std::string> {};

TEST_P(TissueNames, NameElementSetsPhysicalGroupsAndFieldData) {
  TempDir t;
  const std::string bar = write_bar(t);
  std::string names = "1=White Matter,2=scalp";  // a list, or the same as a table file:
  if (GetParam() == "itksnap") {
    names = t.file("labels.txt");
    write_file(names,
               "################################################\n"
               "# ITK-SnAP Label Description File\n"
               "# IDX   -R-  -G-  -B-  -A--  VIS MSH  LABEL\n"
               "    0     0    0    0        0  0  0    \"Clear Label\"\n"
               "    1   255    0    0        1  1  1    \"White Matter\"\n"
               "    2     0  255    0        1  1  1    \"scalp\"\n"
               "    9     0    0  255        1  1  1    \"not in the image\"\n");
  } else if (GetParam() == "json") {
    names = t.file("labels.json");
    write_file(names, "{\"1\": \"White Matter\", \"2\": \"scalp\", \"9\": \"absent\"}");
  }
  for (const std::string out : {"bar.inp", "bar.msh", "bar41.msh", "bar.vtu", "bar.vtk"}) {
    std::vector<std::string> args = {"mesh", bar, "-o", t.file(out), "--names", names};
    if (out == "bar41.msh") args.insert(args.end(), {"--msh-version", "4.1"});
    auto r = run_voxmesh(args);
    ASSERT_EQ(r.exit_code, 0) << out << ": " << r.err;
  }
  const Deck d = parse_deck(t.file("bar.inp"));
  EXPECT_EQ(d.elset_elements.at("WHITE_MATTER"), 64);
  EXPECT_EQ(d.elset_elements.at("SCALP"), 64);
  EXPECT_EQ(d.label_comments, (std::vector<std::string>{"** voxmesh label 1 WHITE_MATTER",
                                                        "** voxmesh label 2 SCALP"}));
  for (const std::string out : {"bar.vtu", "bar.vtk"}) {
    auto m = io::read_mesh(t.file(out));
    ASSERT_TRUE(m.is_ok()) << m.status().message();
    EXPECT_EQ(m->label_names, (mesh::LabelNames{{1, "White Matter"}, {2, "scalp"}})) << out;
  }
  if (run_process({"/usr/bin/python3", "-c", "import meshio"}).exit_code != 0) {
    GTEST_SKIP() << "python3-meshio missing";
  }
  const char* script = R"(
import sys, meshio
for f in sys.argv[1:]:
    m = meshio.read(f)
    names = sorted((k, int(v[0]), int(v[1])) for k, v in m.field_data.items())
    print(names)
)";
  auto r = run_process({"/usr/bin/python3", "-c", script, t.file("bar.msh"), t.file("bar41.msh")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // meshio prints blank lines of its own: keep the printed lists only.
  std::string lists;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("[", 0) == 0) lists += line + "\n";
  }
  EXPECT_EQ(lists,
            "[('White Matter', 1, 3), ('scalp', 2, 3)]\n"
            "[('White Matter', 1, 3), ('scalp', 2, 3)]\n");
}

INSTANTIATE_TEST_SUITE_P(Sources, TissueNames, testing::Values("list", "itksnap", "json"));

TEST(TissueNames, BadNamesAndPairsAreOneLineUsageErrors) {
  TempDir t;
  const std::string bar = write_bar(t);
  const std::vector<std::vector<std::string>> cases = {
      {"--names", "1=scalp,x=skull"},
      {"--names", "0=background"},
      {"--names", "1=scalp,1=skin"},
      {"--names", "1=has\"quote"},
      {"--names", t.file("missing.txt")},
      {"--separate", "1:1"},
      {"--separate", "0:2"},
      {"--separate", "1-2"},
  };
  for (const auto& extra : cases) {
    std::vector<std::string> args = {"mesh", bar, "-o", t.file("out.inp")};
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, 2) << extra[1] << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("voxmesh: error: ", 0), 0u) << r.err;
  }
  // CLI11 refuses the combination (its own "Run with --help" line follows).
  auto both =
      run_voxmesh({"mesh", bar, "-o", t.file("out.inp"), "--separate", "1:2", "--separate-all"});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_EQ(both.err.rfind("voxmesh: error: --separate-all excludes --separate", 0), 0u)
      << both.err;
  // Names that become the same Abaqus label are refused, not merged.
  auto r =
      run_voxmesh({"mesh", bar, "-o", t.file("out.inp"), "--names", "1=grey matter,2=Grey-Matter"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("GREY_MATTER"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(t.file("out.inp")).good());
  // A broken table names its line.
  write_file(t.file("bad.txt"), "# ITK-SnAP\n 1 255 0 0 1 1 1 \"scalp\"\n 2 0 0 \"skull\"\n");
  r = run_voxmesh({"mesh", bar, "-o", t.file("out.inp"), "--names", t.file("bad.txt")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 3"), std::string::npos) << r.err;
}

// ---- surface triangles in .msh -----------------------------------------------------------

TEST(MshSurfaces, TaggedThousandPlusLabelAndCountedByMeshio) {
  if (run_process({"/usr/bin/python3", "-c", "import meshio"}).exit_code != 0) {
    GTEST_SKIP() << "python3-meshio missing";
  }
  TempDir t;
  const std::string bar = write_bar(t);
  const char* script = R"(
import sys, collections, meshio
m = meshio.read(sys.argv[1])
count = collections.Counter()
for block, tags in zip(m.cells, m.cell_data["gmsh:physical"]):
    for tag in tags:
        count[(block.type, int(tag))] += 1
print(sorted(count.items()))
)";
  // tet5: 2 triangles per square. Bone (1): bottom 16 + sides 64 squares + the 16 of the
  // interface (1 < 2); cartilage (2): top 16 + sides 64.
  const std::map<std::string, std::string> expected = {
      {"tet5",
       "[(('tetra', 1), 320), (('tetra', 2), 320), (('triangle', 1001), 192), "
       "(('triangle', 1002), 160)]\n"},
      {"hex",
       "[(('hexahedron', 1), 64), (('hexahedron', 2), 64), (('quad', 1001), 96), "
       "(('quad', 1002), 80)]\n"}};
  for (const auto& [element, counts] : expected) {
    for (const std::string version : {"2.2", "4.1"}) {
      const std::string out = t.file(element + version + ".msh");
      auto r = run_voxmesh({"mesh", bar, "-o", out, "--element", element, "--msh-surfaces",
                            "--msh-version", version, "--names", "1=wm,2=scalp"});
      ASSERT_EQ(r.exit_code, 0) << r.err;
      auto p = run_process({"/usr/bin/python3", "-c", script, out});
      ASSERT_EQ(p.exit_code, 0) << p.err;
      // (meshio prints a blank line of its own first)
      EXPECT_EQ(p.out.substr(p.out.find('[')), counts) << element << " " << version;
    }
  }
  auto r = run_voxmesh({"mesh", bar, "-o", t.file("x.vtu"), "--msh-surfaces"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.err.find("warning: --msh-surfaces"), std::string::npos) << r.err;
}

// ---- the referee on separated meshes ------------------------------------------------------

TEST(SeparatedParts, RefereeSeesOnlyTheExpectedDuplicatesAndVolumesAreKept) {
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck missing";
  TempDir t;
  const std::string bar = write_bar(t);
  for (const std::string element : {"hex", "tet5"}) {
    const std::string out = t.file(element + ".vtu");
    // --check checks each separated label on its own: ok.
    auto r = run_voxmesh({"mesh", bar, "-o", out, "--element", element, "--separate-all", "--check",
                          "--json", t.file("r.json")});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(nlohmann::json::parse(read_file(t.file("r.json")))["separate"]["nodes_copied"], 25);
    EXPECT_NE(r.out.find("conformity: ok"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("separated parts: "), std::string::npos) << r.out;
    auto m = io::read_mesh(out);
    ASSERT_TRUE(m.is_ok());
    // Each label of the separated mesh alone passes the referee: closed, conforming.
    for (Label l : {1, 2}) {
      auto part = mesh::extract_labels(*m, {l});
      ASSERT_TRUE(part.is_ok());
      ASSERT_TRUE(io::write_mesh(part->mesh, t.file("part.vtu")).is_ok());
      auto check = testutil::run_meshcheck(t.file("part.vtu"));
      EXPECT_EQ(check.exit_code, 0) << element << " label " << l << ": " << check.out;
    }
    // The whole separated mesh: the referee reports exactly the 25 interface nodes as
    // duplicates by position, and the interface faces as "inside the mesh": expected.
    auto check = testutil::run_meshcheck(out);
    EXPECT_NE(check.out.find("25 nodes share their position"), std::string::npos) << check.out;
    EXPECT_NE(check.out.find("volume_by_label: {'1': 64.0, '2': 64.0}"), std::string::npos)
        << check.out;
  }
}

}  // namespace
}  // namespace voxmesh
