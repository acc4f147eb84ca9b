// Point and cell attributes in the formats that hold them: VTU and legacy VTK (point and
// cell data arrays, read back by read_mesh) and Gmsh ($NodeData / $ElementData views).
// The values are checked by readers that are not ours: meshio for every such file, and
// gmsh itself for the views (it re-saves each view, which is parsed here).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_support.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {
namespace {

namespace fs = std::filesystem;
using mesh::Attribute;
using mesh::AttributeType;
using mesh::CellType;
using mesh::Mesh;
using testing::g17;
using testing::have_meshio;
using testing::run_python;
using testutil::TempDir;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The two-cube lattice of two_hexes(): cube 0 a hexahedron (label 2), cube 1 six Kuhn
// tets with labels 1, 2, 1, 2, 1, 2, and a quad on cube 0's bottom (label 3). Grouping by
// (label, type) reorders these cells, which is what the Gmsh 4.1 element data must survive.
// Attributes: Float64 and Int32, 1, 2 and 3 components, values with long decimal forms.
// `tets_only`: cube 0 as six tets of label 2 too and no quad (one cell type).
Mesh attribute_mesh(bool tets_only = false) {
  Mesh m = testing::two_hexes();
  const std::vector<Index> hex(m.connectivity.begin(), m.connectivity.begin() + 8);
  const std::vector<Index> cube1(m.connectivity.begin() + 8, m.connectivity.end());
  constexpr int kKuhn[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                               {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  auto add_tets = [&](const std::vector<Index>& cube, bool alternate) {
    for (int t = 0; t < 6; ++t) {
      const Index tet[4] = {cube[kKuhn[t][0]], cube[kKuhn[t][1]], cube[kKuhn[t][2]],
                            cube[kKuhn[t][3]]};
      m.add_cell(CellType::kTetrahedron, tet, static_cast<Label>(alternate ? 1 + t % 2 : 2));
    }
  };
  m.set_uniform(tets_only ? CellType::kTetrahedron : CellType::kHexahedron);
  if (tets_only) {
    add_tets(hex, false);
  } else {
    m.add_cell(CellType::kHexahedron, hex.data(), 2);
  }
  add_tets(cube1, true);
  if (!tets_only) {
    const Index bottom[4] = {hex[0], hex[3], hex[2], hex[1]};  // normal -z: outward
    m.add_cell(CellType::kQuad, bottom, 3);
  }

  const std::int64_t np = m.num_points(), nc = m.num_cells();
  std::vector<double> temperature, displacement, stress;
  std::vector<std::int32_t> node_id, region, pair;
  for (std::int64_t p = 0; p < np; ++p) {
    temperature.push_back(0.1 * p + 1.0 / 3.0);
    for (int k = 0; k < 3; ++k) displacement.push_back(p * 0.5 - k / 7.0);
    node_id.push_back(static_cast<std::int32_t>(1000 - 100001 * p));
  }
  for (std::int64_t c = 0; c < nc; ++c) {
    stress.push_back(-1e-7 * c);
    stress.push_back(1e300 / (c + 3));
    region.push_back(static_cast<std::int32_t>(7 * c - 20));
    pair.push_back(static_cast<std::int32_t>(c));
    pair.push_back(std::int32_t{2147483647} - static_cast<std::int32_t>(c));
  }
  m.point_data.set(Attribute::float64("temperature", 1, temperature));
  m.point_data.set(Attribute::float64("displacement", 3, displacement));
  m.point_data.set(Attribute::int32("node_id", 1, node_id));
  m.cell_data.set(Attribute::float64("stress", 2, stress));
  m.cell_data.set(Attribute::int32("region", 1, region));
  m.cell_data.set(Attribute::int32("pair", 2, pair));
  return m;
}

double value(const Attribute& a, std::int64_t i) {
  return a.type == AttributeType::kFloat64 ? a.real[i] : a.integer[i];
}

// "n0,n1,..." of a cell's sorted node ids: a key that survives regrouping.
std::string node_key(const Index* nodes, int n) {
  std::vector<Index> v(nodes, nodes + n);
  std::sort(v.begin(), v.end());
  std::string out;
  for (Index x : v) out += (out.empty() ? "" : ",") + std::to_string(x);
  return out;
}

// Entity values keyed "point <name> <index>" / "cell <name> <sorted nodes>".
using Values = std::map<std::string, std::vector<double>>;

Values expected_values(const Mesh& m) {
  Values out;
  for (const Attribute& a : m.point_data) {
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      auto& v = out["point " + a.name + " " + std::to_string(p)];
      for (int k = 0; k < a.components; ++k) v.push_back(value(a, p * a.components + k));
    }
  }
  for (const Attribute& a : m.cell_data) {
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      auto& v = out["cell " + a.name + " " + node_key(m.cell_nodes(c), m.cell_size(c))];
      for (int k = 0; k < a.components; ++k) v.push_back(value(a, c * a.components + k));
    }
  }
  return out;
}

// Lines "<key words...> | v1 v2 ..." into Values; other lines ignored.
Values parse_values(const std::string& text) {
  Values out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t bar = line.find(" | ");
    if (bar == std::string::npos) continue;
    std::istringstream nums(line.substr(bar + 3));
    std::vector<double> v;
    for (double x; nums >> x;) v.push_back(x);
    out[line.substr(0, bar)] = v;
  }
  return out;
}

// `tolerance` 0: exact; else relative.
void expect_same_values(const Values& got, const Values& want, double tolerance,
                        const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (const auto& [key, v] : want) {
    auto it = got.find(key);
    ASSERT_NE(it, got.end()) << what << ": missing " << key;
    ASSERT_EQ(it->second.size(), v.size()) << what << ": " << key;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (tolerance == 0) {
        ASSERT_EQ(g17(it->second[i]), g17(v[i])) << what << ": " << key << "[" << i << "]";
      } else {
        ASSERT_NEAR(it->second[i], v[i], tolerance * std::max(1.0, std::abs(v[i])))
            << what << ": " << key << "[" << i << "]";
      }
    }
  }
}

// meshio's view of the data: every point and cell array except labels and Gmsh tags,
// cells keyed by their sorted node ids, and each array's numpy dtype.
constexpr const char* kMeshioScript = R"PY(
import sys
import numpy as np
import meshio
m = meshio.read(sys.argv[1])
skip = {"label", "gmsh:physical", "gmsh:geometrical", "gmsh:dim_tags", "medit:ref"}
for name, arr in m.point_data.items():
    if name in skip:
        continue
    a = np.asarray(arr).reshape(len(m.points), -1)
    print("dtype point", name, a.dtype.kind + str(a.dtype.itemsize))
    for i, row in enumerate(a):
        print("point %s %d | %s" % (name, i, " ".join("%.17g" % v for v in row)))
for name, blocks in m.cell_data.items():
    if name in skip:
        continue
    for block, arr in zip(m.cells, blocks):
        a = np.asarray(arr).reshape(len(block.data), -1)
        print("dtype cell", name, a.dtype.kind + str(a.dtype.itemsize))
        for nodes, row in zip(block.data, a):
            key = ",".join(str(int(n)) for n in sorted(nodes))
            print("cell %s %s | %s" % (name, key, " ".join("%.17g" % v for v in row)))
)PY";

std::set<std::string> dtypes(const std::string& text) {
  std::set<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("dtype ", 0) == 0) out.insert(line);
  }
  return out;
}

struct DataFormat {
  std::string name;
  std::string ext;
  MeshWriteOptions options;
};

std::vector<DataFormat> data_formats() {
  MeshWriteOptions ascii;
  ascii.binary = false;
  MeshWriteOptions v41;
  v41.gmsh_version = GmshVersion::k41;
  MeshWriteOptions v41_ascii = v41;
  v41_ascii.binary = false;
  return {{"vtu", ".vtu", {}},
          {"vtk_binary", ".vtk", {}},
          {"vtk_ascii", ".vtk", ascii},
          {"msh22_binary", ".msh", {}},
          {"msh22_ascii", ".msh", ascii},
          {"msh41_binary", ".msh", v41},
          {"msh41_ascii", ".msh", v41_ascii}};
}

class AttributesEveryFormat : public ::testing::TestWithParam<int> {
 protected:
  DataFormat format() const { return data_formats()[GetParam()]; }
};

TEST_P(AttributesEveryFormat, MeshioReadsTheValues) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  const DataFormat f = format();
  TempDir dir;
  // meshio 5.0's MSH 2.2 reader splits $ElementData at wrong offsets when the file has more
  // than one block of cell types (cell_data_from_raw counts the (type, cells) tuples' length,
  // 2); MSH 2.2 is checked on one cell type here and on the mixed mesh by gmsh below.
  const bool meshio_msh22 = f.ext == ".msh" && f.options.gmsh_version == GmshVersion::k22;
  const Mesh m = attribute_mesh(/*tets_only=*/meshio_msh22);
  const std::string path = dir.file("m" + f.ext);
  const Status s = write_mesh(m, path, f.options);
  ASSERT_TRUE(s.is_ok()) << s.message();
  const std::string out = run_python(dir, "values.py", kMeshioScript, {path});
  // VTK's legacy ASCII writer prints doubles with fewer digits than a round trip needs.
  const double tolerance = f.name == "vtk_ascii" ? 1e-9 : 0.0;
  expect_same_values(parse_values(out), expected_values(m), tolerance, f.name);
  // VTK files keep the value types; Gmsh data are doubles.
  const bool vtk = f.ext != ".msh";
  std::set<std::string> want;
  for (const Attribute& a : m.point_data) {
    want.insert("dtype point " + a.name + " " +
                (vtk && a.type == AttributeType::kInt32 ? "i4" : "f8"));
  }
  for (const Attribute& a : m.cell_data) {
    want.insert("dtype cell " + a.name + " " +
                (vtk && a.type == AttributeType::kInt32 ? "i4" : "f8"));
  }
  EXPECT_EQ(dtypes(out), want) << f.name;
}

// The formats read_mesh reads: attributes come back as they were.
TEST(ReadMeshAttributes, VtkFilesRoundTrip) {
  for (const DataFormat& f : data_formats()) {
    if (f.ext == ".msh") continue;  // write-only: read by meshio and gmsh
    SCOPED_TRACE(f.name);
    TempDir dir;
    const Mesh m = attribute_mesh();
    const std::string path = dir.file("m" + f.ext);
    ASSERT_TRUE(write_mesh(m, path, f.options).is_ok());
    Result<Mesh> back = read_mesh(path);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    // Same names in the same order, types and component counts kept; neither the label
    // array nor the frame record comes back as an attribute.
    for (const auto* sets : {&m.point_data, &m.cell_data}) {
      const mesh::AttributeSet& want = *sets;
      const mesh::AttributeSet& got = sets == &m.point_data ? back->point_data : back->cell_data;
      ASSERT_EQ(got.size(), want.size());
      for (std::size_t i = 0; i < want.size(); ++i) {
        const Attribute& a = want.items()[i];
        const Attribute& b = got.items()[i];
        EXPECT_EQ(b.name, a.name);
        EXPECT_EQ(b.type, a.type) << a.name;
        EXPECT_EQ(b.components, a.components) << a.name;
        EXPECT_EQ(b.integer, a.integer) << a.name;
        ASSERT_EQ(b.real.size(), a.real.size()) << a.name;
        for (std::size_t j = 0; j < a.real.size(); ++j) {
          if (f.name == "vtk_ascii") {
            ASSERT_NEAR(b.real[j], a.real[j], 1e-9 * std::max(1.0, std::abs(a.real[j])));
          } else {
            ASSERT_EQ(b.real[j], a.real[j]) << a.name << " " << j;
          }
        }
      }
    }
    EXPECT_TRUE(back->check_invariants().is_ok()) << back->check_invariants().message();
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, AttributesEveryFormat,
                         ::testing::Range(0, static_cast<int>(data_formats().size())),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return data_formats()[info.param].name;
                         });

// ---- gmsh's own reading of the views --------------------------------------------------------

struct GmshView {
  std::string name;
  bool node_data = true;
  int components = 0;
  std::map<long, std::vector<double>> values;  // by node or element tag
};

struct GmshDump {
  std::map<long, std::string> nodes;           // tag -> "x y z"
  std::map<long, std::vector<long>> elements;  // tag -> node tags
  std::vector<GmshView> views;
};

int gmsh_type_nodes(int type) {
  static const std::map<int, int> kNodes = {{1, 2}, {2, 3}, {3, 4}, {4, 4},
                                            {5, 8}, {6, 6}, {7, 5}, {15, 1}};
  auto it = kNodes.find(type);
  return it == kNodes.end() ? -1 : it->second;
}

// Parses the MSH 2.2 ASCII files gmsh saves a view into: elements and the data section.
bool parse_view_file(const std::string& path, GmshDump& dump) {
  std::ifstream in(path);
  std::string token;
  while (in >> token) {
    if (token == "$Nodes") {
      long n;
      in >> n;
      for (long i = 0; i < n; ++i) {
        long id;
        double x, y, z;
        in >> id >> x >> y >> z;
        dump.nodes[id] = g17(x) + " " + g17(y) + " " + g17(z);
      }
    } else if (token == "$Elements") {
      long n;
      in >> n;
      for (long e = 0; e < n; ++e) {
        long id;
        int type, ntags;
        in >> id >> type >> ntags;
        for (int t = 0; t < ntags; ++t) in >> token;
        const int k = gmsh_type_nodes(type);
        if (k < 0) return false;
        std::vector<long> nodes(static_cast<std::size_t>(k));
        for (long& v : nodes) in >> v;
        dump.elements[id] = nodes;
      }
    } else if (token == "$NodeData" || token == "$ElementData") {
      GmshView view;
      view.node_data = token == "$NodeData";
      int nstrings, nreals, nints;
      in >> nstrings;
      for (int i = 0; i < nstrings; ++i) {
        in >> token;
        if (i == 0) view.name = token.substr(1, token.size() - 2);  // unquote
      }
      in >> nreals;
      for (int i = 0; i < nreals; ++i) in >> token;
      in >> nints;
      std::vector<long> ints(static_cast<std::size_t>(nints));
      for (long& v : ints) in >> v;
      if (nints < 3) return false;
      view.components = static_cast<int>(ints[1]);
      for (long i = 0; i < ints[2]; ++i) {
        long tag;
        in >> tag;
        std::vector<double> v(static_cast<std::size_t>(view.components));
        for (double& x : v) in >> x;
        view.values[tag] = v;
      }
      dump.views.push_back(view);
    }
  }
  return in.eof();
}

TEST(GmshViews, GmshReadsEveryAttribute) {
  if (!testutil::program_available("gmsh")) GTEST_SKIP() << "gmsh not installed";
  const Mesh m = attribute_mesh();
  // gmsh may renumber nodes and elements: match nodes by coordinates, cells by nodes.
  std::map<std::string, Index> point_by_xyz;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    point_by_xyz[g17(m.point(p)[0]) + " " + g17(m.point(p)[1]) + " " + g17(m.point(p)[2])] =
        static_cast<Index>(p);
  }
  std::map<std::string, std::int64_t> cell_by_key;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    cell_by_key[node_key(m.cell_nodes(c), m.cell_size(c))] = c;
  }
  for (const DataFormat& f : data_formats()) {
    if (f.ext != ".msh") continue;
    TempDir dir;
    const std::string path = dir.file("m.msh");
    ASSERT_TRUE(write_mesh(m, path, f.options).is_ok());
    // gmsh merges the file and saves each view it made as MSH 2.2 ASCII.
    std::ofstream(dir.file("dump.geo"))
        << "Mesh.MshFileVersion = 2.2;\nMerge \"" << path << "\";\n"
        << "For i In {0:PostProcessing.NbViews-1}\n  Save View[i] Sprintf(\"" << dir.path()
        << "/view%g.msh\", i);\nEndFor\n";
    const auto r = testutil::run_process({"gmsh", dir.file("dump.geo"), "-parse_and_exit"});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    ASSERT_EQ((r.out + r.err).find("Error"), std::string::npos) << r.out << r.err;
    GmshDump dump;
    const std::size_t num_views = m.point_data.size() + m.cell_data.size();
    for (std::size_t i = 0; i < num_views; ++i) {
      ASSERT_TRUE(parse_view_file(dir.file("view" + std::to_string(i) + ".msh"), dump))
          << f.name << " view " << i;
    }
    ASSERT_EQ(dump.views.size(), num_views) << f.name;
    for (const GmshView& view : dump.views) {
      const Attribute* a =
          view.node_data ? m.point_data.find(view.name) : m.cell_data.find(view.name);
      ASSERT_NE(a, nullptr) << f.name << ": unexpected view " << view.name;
      ASSERT_EQ(view.components, a->components) << view.name;
      ASSERT_EQ(static_cast<std::int64_t>(view.values.size()), a->count()) << view.name;
      for (const auto& [tag, v] : view.values) {
        auto point_of = [&](long node_tag) { return point_by_xyz.at(dump.nodes.at(node_tag)); };
        std::int64_t entity;
        if (view.node_data) {
          entity = point_of(tag);
        } else {
          std::vector<Index> nodes;
          for (long n : dump.elements.at(tag)) nodes.push_back(point_of(n));
          auto it = cell_by_key.find(node_key(nodes.data(), static_cast<int>(nodes.size())));
          ASSERT_NE(it, cell_by_key.end()) << f.name << ": element " << tag;
          entity = it->second;
        }
        for (int k = 0; k < a->components; ++k) {
          const double want = value(*a, entity * a->components + k);
          // gmsh prints 16 significant digits.
          EXPECT_NEAR(v[k], want, 1e-14 * std::max(1.0, std::abs(want)))
              << f.name << " " << view.name << " tag " << tag;
        }
      }
    }
  }
}

// ---- file layout, conversions and refusals --------------------------------------------------

TEST(GmshViews, FileLayout) {
  TempDir dir;
  Mesh m = testing::two_hexes();
  std::vector<double> t;
  for (std::int64_t p = 0; p < m.num_points(); ++p) t.push_back(0.1 * p);
  m.point_data.set(Attribute::float64("t", 1, t));
  m.cell_data.set(Attribute::int32("id", 1, {5, -6}));
  MeshWriteOptions ascii;
  ascii.binary = false;
  ASSERT_TRUE(write_mesh(m, dir.file("m.msh"), ascii).is_ok());
  const std::string text = read_bytes(dir.file("m.msh"));
  EXPECT_NE(text.find("$NodeData\n1\n\"t\"\n1\n0\n3\n0\n1\n12\n1 0\n2 0.1\n3 0.2\n"
                      "4 0.30000000000000004\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("$ElementData\n1\n\"id\"\n1\n0\n3\n0\n1\n2\n1 5\n2 -6\n$EndElementData\n"),
            std::string::npos)
      << text;
}

// In 4.1 the element tags run 1..N in the order of the entity blocks.
TEST(GmshViews, Msh41ElementTagsFollowTheFile) {
  TempDir dir;
  MeshWriteOptions v41;
  v41.gmsh_version = GmshVersion::k41;
  v41.binary = false;
  const Mesh m = attribute_mesh();
  ASSERT_TRUE(write_mesh(m, dir.file("m.msh"), v41).is_ok());
  std::istringstream in(read_bytes(dir.file("m.msh")));
  std::string line;
  while (std::getline(in, line) && line != "$Elements") {
  }
  long blocks, total, lo, hi;
  in >> blocks >> total >> lo >> hi;
  EXPECT_EQ(total, m.num_cells());
  EXPECT_EQ(lo, 1);
  EXPECT_EQ(hi, m.num_cells());
  long next = 1;
  std::vector<int> block_dims;
  for (long b = 0; b < blocks; ++b) {
    int dim, tag, type;
    long n;
    in >> dim >> tag >> type >> n;
    block_dims.push_back(dim);
    std::getline(in, line);
    for (long e = 0; e < n; ++e) {
      std::getline(in, line);
      EXPECT_EQ(std::stol(line), next++);
    }
  }
  EXPECT_EQ(next, m.num_cells() + 1);
  // label 1 tets, label 2 hex and tets (volumes), label 3 quad (a surface).
  EXPECT_EQ(block_dims, (std::vector<int>{3, 3, 3, 2}));
}

// Integer arrays that fit become Int32, others and floating arrays Float64; the array
// meshio names "label" is the labels, not an attribute.
TEST(ReadMeshAttributes, TypesOfOtherProgramsArrays) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  TempDir dir;
  run_python(dir, "make.py", R"PY(
import sys
import numpy as np
import meshio
pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
meshio.write_points_cells(sys.argv[1], pts, [("tetra", np.array([[0, 1, 2, 3]]))],
    point_data={"i64": np.array([1, -2, 3, 2**31 - 1], dtype=np.int64),
                "u8": np.array([[0, 255], [1, 2], [3, 4], [5, 6]], dtype=np.uint8),
                "f32": np.array([0.5, 0.25, 0.125, 1.5], dtype=np.float32),
                "big": np.array([2**40, 0, 0, 0], dtype=np.int64)},
    cell_data={"label": [np.array([4], dtype=np.int32)],
               "c16": [np.array([-300], dtype=np.int16)]})
)PY",
             {dir.file("other.vtu")});
  Result<Mesh> m = read_mesh(dir.file("other.vtu"));
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  EXPECT_EQ(m->labels, std::vector<Label>{4});
  const Attribute* i64 = m->point_data.find("i64");
  const Attribute* u8 = m->point_data.find("u8");
  const Attribute* f32 = m->point_data.find("f32");
  const Attribute* big = m->point_data.find("big");
  const Attribute* c16 = m->cell_data.find("c16");
  ASSERT_TRUE(i64 && u8 && f32 && big && c16);
  EXPECT_EQ(i64->type, AttributeType::kInt32);
  EXPECT_EQ(i64->integer, (std::vector<std::int32_t>{1, -2, 3, 2147483647}));
  EXPECT_EQ(u8->type, AttributeType::kInt32);
  EXPECT_EQ(u8->components, 2);
  EXPECT_EQ(u8->integer, (std::vector<std::int32_t>{0, 255, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(f32->type, AttributeType::kFloat64);
  EXPECT_EQ(f32->real, (std::vector<double>{0.5, 0.25, 0.125, 1.5}));
  EXPECT_EQ(big->type, AttributeType::kFloat64);
  EXPECT_EQ(big->real[0], 1099511627776.0);
  EXPECT_EQ(c16->type, AttributeType::kInt32);
  EXPECT_EQ(c16->integer, std::vector<std::int32_t>{-300});
  EXPECT_EQ(m->cell_data.find("label"), nullptr);
  EXPECT_EQ(m->cell_data.size(), 1u);
}

TEST(WriteMeshAttributes, CellAttributeNamedLabelIsRefusedByVtk) {
  TempDir dir;
  Mesh m = testing::two_hexes();
  m.cell_data.set(Attribute::int32("label", 1, {1, 2}));
  for (const char* name : {"m.vtu", "m.vtk"}) {
    const Status s = write_mesh(m, dir.file(name));
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << name;
    EXPECT_NE(s.message().find("'label'"), std::string::npos) << s.message();
  }
  EXPECT_TRUE(dir.listing().empty());
  // A point attribute of that name is a different array in VTK.
  Mesh p = testing::two_hexes();
  p.point_data.set(Attribute::int32("label", 1, std::vector<std::int32_t>(12, 1)));
  EXPECT_TRUE(write_mesh(p, dir.file("p.vtu")).is_ok());
}

TEST(WriteMeshAttributes, GmshViewNameWithQuoteIsRefused) {
  TempDir dir;
  Mesh m = testing::two_hexes();
  m.cell_data.set(Attribute::float64("say \"hi\"", 1, {1.0, 2.0}));
  const Status s = write_mesh(m, dir.file("m.msh"));
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << s.message();
  EXPECT_TRUE(dir.listing().empty());
}

// Formats without a place for attributes write the mesh as if it had none.
TEST(WriteMeshAttributes, OtherFormatsDropThem) {
  TempDir dir;
  const Mesh with = attribute_mesh();
  Mesh without = with;
  without.point_data.clear();
  without.cell_data.clear();
  for (const char* ext : {".inp", ".mesh"}) {
    ASSERT_TRUE(write_mesh(with, dir.file(std::string("a") + ext)).is_ok()) << ext;
    ASSERT_TRUE(write_mesh(without, dir.file(std::string("b") + ext)).is_ok()) << ext;
    EXPECT_TRUE(read_bytes(dir.file(std::string("a") + ext)) ==
                read_bytes(dir.file(std::string("b") + ext)))
        << ext;
  }
  // Vista (tets and hexes only): the two-hex mesh.
  Mesh v = testing::two_hexes();
  ASSERT_TRUE(write_mesh(v, dir.file("b.v")).is_ok());
  v.point_data.set(Attribute::float64("t", 1, std::vector<double>(12, 1.0)));
  ASSERT_TRUE(write_mesh(v, dir.file("a.v")).is_ok());
  EXPECT_TRUE(read_bytes(dir.file("a.v")) == read_bytes(dir.file("b.v")));
}

}  // namespace
}  // namespace voxmesh::io
