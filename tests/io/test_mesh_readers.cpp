// The readers of the formats voxmesh writes besides VTK and Vista: Gmsh .msh (2.2 and
// 4.1, ASCII and binary), Abaqus .inp and MEDIT .mesh. Write -> read round trips are
// exact for every cell type each format holds; files as other programs write them
// (hand-made per the format documents, meshio's, VTK 5.1 legacy) read; truncated and
// corrupted files end in one kCorruptFile line, never a crash or a hang.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "io_test_support.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"

namespace voxmesh::io {
namespace {

using mesh::CellType;
using mesh::Mesh;
using testutil::TempDir;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// One cell of every type (hex, tet, wedge, pyramid, triangle, quad), interleaved and of
// several labels, on points with coordinates no short decimal holds exactly. Every
// volume cell positive (so the cells are what a mesher writes).
Mesh every_type_mesh(bool surface_cells = true) {
  Mesh m;
  const double s = 0.1, o = 1.0 / 3.0;
  // A 2 x 1 x 1 brick lattice (nodes 0..11) and an apex above it (12).
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.points.insert(m.points.end(), {o + s * i, -o + s * j, s * k});
  m.points.insert(m.points.end(), {o + 0.5 * s, -o + 0.5 * s, 2 * s});  // 12: apex on cell 0's top
  m.points.insert(m.points.end(), {o + 1.5 * s, -o + 0.5 * s, 2 * s});  // 13: apex on cell 1's top
  auto n = [](int i, int j, int k) { return static_cast<Index>(i + 3 * (j + 2 * k)); };
  const Index hex[8] = {n(0, 0, 0), n(1, 0, 0), n(1, 1, 0), n(0, 1, 0),
                        n(0, 0, 1), n(1, 0, 1), n(1, 1, 1), n(0, 1, 1)};
  m.add_cell(CellType::kHexahedron, hex, 3);
  // Second brick as a wedge (0 1 2 / 3 4 5 with VTK's winding) and a tet.
  const Index wedge[6] = {n(1, 0, 0), n(1, 1, 0), n(2, 0, 0), n(1, 0, 1), n(1, 1, 1), n(2, 0, 1)};
  m.add_cell(CellType::kWedge, wedge, 7);
  const Index tet[4] = {n(2, 0, 0), n(2, 1, 0), n(1, 1, 0), n(2, 1, 1)};
  m.add_cell(CellType::kTetrahedron, tet, 3);
  const Index pyramid[5] = {n(0, 0, 1), n(1, 0, 1), n(1, 1, 1), n(0, 1, 1), 12};
  m.add_cell(CellType::kPyramid, pyramid, 2);
  if (surface_cells) {
    const Index tri[3] = {n(1, 0, 1), n(2, 0, 1), 13};
    m.add_cell(CellType::kTriangle, tri, 9);
    const Index quad[4] = {n(0, 0, 0), n(0, 1, 0), n(1, 1, 0), n(1, 0, 0)};
    m.add_cell(CellType::kQuad, quad, 9);
  }
  return m;
}

// (label, type, nodes) of every cell, sorted: what formats that regroup cells keep.
std::vector<std::tuple<int, int, std::vector<Index>>> cell_multiset(const Mesh& m) {
  std::vector<std::tuple<int, int, std::vector<Index>>> out;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    out.emplace_back(m.labels[c], static_cast<int>(m.cell_type(c)),
                     std::vector<Index>(m.cell_nodes(c), m.cell_nodes(c) + m.cell_size(c)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::tuple<int, int, std::vector<Index>>> cell_list(const Mesh& m) {
  auto out = cell_multiset(m);
  out.clear();
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    out.emplace_back(m.labels[c], static_cast<int>(m.cell_type(c)),
                     std::vector<Index>(m.cell_nodes(c), m.cell_nodes(c) + m.cell_size(c)));
  }
  return out;
}

struct Format {
  std::string name;
  std::string ext;
  bool binary;
  GmshVersion version;
  bool keeps_cell_order;  // element ids = cell index + 1
};

class RoundTrip : public ::testing::TestWithParam<Format> {};

TEST_P(RoundTrip, EveryCellTypeComesBackExactly) {
  const Format& f = GetParam();
  TempDir dir;
  for (const bool surfaces : {true, false}) {
    const Mesh m = every_type_mesh(surfaces);
    MeshWriteOptions options;
    options.binary = f.binary;
    options.gmsh_version = f.version;
    const std::string path = dir.file(std::string(surfaces ? "s" : "v") + f.ext);
    ASSERT_TRUE(write_mesh(m, path, options).is_ok());
    Result<ReadMeshResult> back = read_mesh_with_frame(path);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    ASSERT_TRUE(back->mesh.check_invariants().is_ok());
    EXPECT_EQ(back->mesh.points, m.points) << path;  // bit for bit
    if (f.keeps_cell_order) {
      EXPECT_EQ(cell_list(back->mesh), cell_list(m)) << path;
    } else {
      EXPECT_EQ(cell_multiset(back->mesh), cell_multiset(m)) << path;
    }
    EXPECT_TRUE(back->warnings.empty());
    EXPECT_TRUE(back->skipped_cells.empty());
    EXPECT_FALSE(back->recorded_frame.has_value());
  }
}

INSTANTIATE_TEST_SUITE_P(
    Formats, RoundTrip,
    ::testing::Values(Format{"msh22_binary", ".msh", true, GmshVersion::k22, true},
                      Format{"msh22_ascii", ".msh", false, GmshVersion::k22, true},
                      Format{"msh41_binary", ".msh", true, GmshVersion::k41, false},
                      Format{"msh41_ascii", ".msh", false, GmshVersion::k41, false},
                      Format{"abaqus", ".inp", false, GmshVersion::k22, true},
                      Format{"medit", ".mesh", false, GmshVersion::k22, false}),
    [](const ::testing::TestParamInfo<Format>& i) { return i.param.name; });

// A uniform mesh comes back uniform (the compact storage).
TEST(MeshReaders, UniformMeshStaysUniform) {
  TempDir dir;
  Mesh m;
  m.points = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  const Index a[4] = {0, 1, 2, 3};
  const Index b[4] = {1, 2, 3, 4};
  m.add_cell(CellType::kTetrahedron, a, 1);
  m.add_cell(CellType::kTetrahedron, b, 2);
  for (const char* ext : {".msh", ".inp", ".mesh"}) {
    ASSERT_TRUE(write_mesh(m, dir.file(std::string("u") + ext)).is_ok());
    Result<Mesh> back = read_mesh(dir.file(std::string("u") + ext));
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    ASSERT_TRUE(back->uniform_type.has_value()) << ext;
    EXPECT_EQ(*back->uniform_type, CellType::kTetrahedron);
    EXPECT_EQ(back->connectivity, m.connectivity) << ext;
    EXPECT_EQ(back->labels, m.labels) << ext;
  }
}

// ---- files as other programs write them ---------------------------------------------------

// Gmsh 4.1 as Gmsh exports a meshed box: a point and lines beside the volume, node tags
// not 1..N, a physical group on the volume only (entity 1 -> physical 42), and an entity
// without a physical group (its tag is the label).
constexpr const char* kGmsh41Export = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
1 1 1 2
7 0 0 0 0
3 0 0 0 1 1 1 0 2 7 -7
5 0 0 0 1 1 1 0 0
1 0 0 0 1 1 1 1 42 0
2 0 0 0 1 1 1 0 0
$EndEntities
$Nodes
2 5 10 50
0 7 0 1
10
0 0 0
3 1 0 4
20
30
40
50
1 0 0
0 1 0
0 0 1
1 1 1
$EndNodes
$Elements
5 7 1 7
0 7 15 1
1 10
1 3 1 2
6 10 20
7 20 30
2 5 2 1
2 10 20 30
3 1 4 2
3 10 20 30 40
4 20 30 40 50
3 2 4 1
5 10 30 20 40
$EndElements
)";

TEST(MeshReaders, GmshExportWithPointsAndLines) {
  TempDir dir;
  write_bytes(dir.file("g.msh"), kGmsh41Export);
  // Plain read: the vertex cell is not a cell voxmesh meshes with.
  Result<Mesh> plain = read_mesh(dir.file("g.msh"));
  ASSERT_FALSE(plain.is_ok());
  EXPECT_EQ(plain.status().code(), ErrorCode::kUnsupportedFormat);
  EXPECT_NE(plain.status().message().find("vertex"), std::string::npos);
  ReadMeshOptions skip;
  skip.skip_foreign_cells = true;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("g.msh"), skip);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const Mesh& m = r->mesh;
  ASSERT_EQ(m.num_points(), 5);
  ASSERT_EQ(m.num_cells(), 4);  // triangle + 3 tets
  EXPECT_EQ(m.cell_type(0), CellType::kTriangle);
  EXPECT_EQ(m.labels[0], 5);  // surface entity 5 has no physical group
  EXPECT_EQ(m.labels[1], 42);
  EXPECT_EQ(m.labels[3], 2);
  const Index* t = m.cell_nodes(1);
  EXPECT_EQ(std::vector<Index>(t, t + 4), (std::vector<Index>{0, 1, 2, 3}));
  EXPECT_EQ(m.point(4)[0], 1.0);
  ASSERT_EQ(r->skipped_cells.size(), 2u);
  EXPECT_EQ(r->skipped_cells.at("vertex"), 1);
  EXPECT_EQ(r->skipped_cells.at("line"), 2);
}

TEST(MeshReaders, Gmsh22AsciiWithLinesAndNoTags) {
  TempDir dir;
  write_bytes(dir.file("g.msh"),
              "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 4 \"bone\"\n"
              "$EndPhysicalNames\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n"
              "$Elements\n3\n1 1 2 0 1 1 2\n2 8 0 1 2 3\n3 4 3 4 9 2 1 2 3 4\n$EndElements\n"
              "$NodeData\n1\n\"x\"\n1\n0\n3\n0\n1\n4\n1 0\n2 0\n3 0\n4 0\n$EndNodeData\n");
  ReadMeshOptions skip;
  skip.skip_foreign_cells = true;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("g.msh"), skip);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r->mesh.num_cells(), 1);
  EXPECT_EQ(r->mesh.labels[0], 4);  // first tag = physical
  EXPECT_EQ(r->skipped_cells.at("line"), 1);
  EXPECT_EQ(r->skipped_cells.at("line3"), 1);
}

TEST(MeshReaders, AbaqusAsOtherProgramsWriteIt) {
  TempDir dir;
  // Lower-case keywords, spaces, comments, a continuation line, node ids not 1..N,
  // elements out of id order, a named set of a "** voxmesh label" line, a set of
  // another program, other keywords with data lines.
  write_bytes(dir.file("a.inp"),
              "*Heading\n made elsewhere\n** a comment\n*Node, nset=all\n"
              "  10, 0., 0., 0.\n 20, 1.0, 0, 0\n30, 0, 1.0e0, 0\n40, 0, 0, 1\n50, 1, 1, 1\n"
              "** voxmesh label 17 SKULL\n"
              "*element, type=c3d4, elset=Skull\n 7, 10, 20,\n 30, 40\n"
              "*Element, Type=C3D4, ELSET=cartilage\n 3, 20, 30, 40, 50\n"
              "*ELEMENT,TYPE=C3D4H,ELSET=LABEL_1\n5, 10, 30, 20, 50\n"
              "*Nset, nset=fixed\n 10, 20\n*Material, name=bone\n*Elastic\n 1000., 0.3\n");
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("a.inp"));
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const Mesh& m = r->mesh;
  ASSERT_EQ(m.num_cells(), 3);
  // Sorted by element id: 3 (cartilage), 5 (LABEL_1), 7 (SKULL).
  EXPECT_EQ(m.labels, (std::vector<Label>{2, 1, 17}));  // cartilage: first free label, 2
  EXPECT_EQ(std::vector<Index>(m.cell_nodes(2), m.cell_nodes(2) + 4),
            (std::vector<Index>{0, 1, 2, 3}));
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("CARTILAGE -> 2"), std::string::npos) << r->warnings[0];
  EXPECT_EQ(r->warnings[0].find('\n'), std::string::npos);
}

TEST(MeshReaders, AbaqusForeignTypesAndInclude) {
  TempDir dir;
  write_bytes(dir.file("b.inp"),
              "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n"
              "*ELEMENT, TYPE=B31, ELSET=BEAM\n1, 1, 2\n2, 2, 3\n"
              "*ELEMENT, TYPE=C3D4, ELSET=LABEL_3\n3, 1, 2, 3, 4\n");
  Result<Mesh> plain = read_mesh(dir.file("b.inp"));
  EXPECT_EQ(plain.status().code(), ErrorCode::kUnsupportedFormat);
  EXPECT_NE(plain.status().message().find("line 6: element type B31"), std::string::npos)
      << plain.status().message();
  ReadMeshOptions skip;
  skip.skip_foreign_cells = true;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("b.inp"), skip);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->mesh.num_cells(), 1);
  EXPECT_EQ(r->mesh.labels[0], 3);
  EXPECT_EQ(r->skipped_cells.at("B31"), 2);
  write_bytes(dir.file("c.inp"), "*INCLUDE, INPUT=mesh.inp\n");
  EXPECT_EQ(read_mesh(dir.file("c.inp")).status().code(), ErrorCode::kUnsupportedFormat);
}

TEST(MeshReaders, MeditAsMmgWritesIt) {
  TempDir dir;
  write_bytes(dir.file("m.mesh"),
              "MeshVersionFormatted 1\n# comment\nDimension\n3\nVertices\n4\n0 0 0 1\n1 0 0 1\n"
              "0 1 0 1\n0 0 1 1\nCorners\n1\n1\nEdges\n1\n1 2 5\nTetrahedra\n1\n1 2 3 4 8\n"
              "RequiredVertices\n1\n2\nEnd\n");
  Result<Mesh> plain = read_mesh(dir.file("m.mesh"));
  EXPECT_EQ(plain.status().code(), ErrorCode::kUnsupportedFormat);
  ReadMeshOptions skip;
  skip.skip_foreign_cells = true;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("m.mesh"), skip);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->mesh.num_cells(), 1);
  EXPECT_EQ(r->mesh.labels[0], 8);
  EXPECT_EQ(r->skipped_cells.at("line"), 1);
}

// VTK legacy 5.1 (OFFSETS / CONNECTIVITY): as VTK 9 writes it by default and as meshio 5
// writes it.
TEST(MeshReaders, VtkLegacy51FromVtkAndMeshio) {
  TempDir dir;
  const Mesh m = every_type_mesh(false);
  write_bytes(dir.file("v51.vtk"),
              "# vtk DataFile Version 5.1\nvtk output\nASCII\nDATASET UNSTRUCTURED_GRID\n"
              "POINTS 5 double\n0 0 0 1 0 0 0 1 0 0 0 1 1 1 1\n"
              "CELLS 3 8\nOFFSETS vtktypeint64\n0 4 8\nCONNECTIVITY vtktypeint64\n"
              "0 1 2 3 1 2 3 4\nCELL_TYPES 2\n10\n10\n"
              "CELL_DATA 2\nFIELD FieldData 1\nlabel 1 2 unsigned_short\n4 5\n");
  Result<Mesh> v = read_mesh(dir.file("v51.vtk"));
  ASSERT_TRUE(v.is_ok()) << v.status().message();
  EXPECT_EQ(v->num_cells(), 2);
  EXPECT_EQ(v->labels, (std::vector<Label>{4, 5}));
  ASSERT_TRUE(write_mesh(m, dir.file("m.vtu")).is_ok());
  // VTK 9's own legacy writer (its default version is 5.1), through VTK's Python module.
  if (testing::have_python("vtk")) {
    const std::string vtk_script =
        "import sys, vtk\n"
        "r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()\n"
        "w = vtk.vtkUnstructuredGridWriter(); w.SetInputData(r.GetOutput())\n"
        "w.SetFileName(sys.argv[2])\n"
        "w.SetFileTypeToBinary() if sys.argv[3] == '1' else w.SetFileTypeToASCII()\n"
        "w.Write()\n";
    for (const char* binary : {"0", "1"}) {
      const std::string out = dir.file(std::string("vtk9_") + binary + ".vtk");
      testing::run_python(dir, "vtk9.py", vtk_script, {dir.file("m.vtu"), out, binary});
      EXPECT_EQ(read_bytes(out).rfind("# vtk DataFile Version 5.1", 0), 0u);
      Result<Mesh> back = read_mesh(out);
      ASSERT_TRUE(back.is_ok()) << back.status().message();
      ASSERT_EQ(back->points.size(), m.points.size());
      for (std::size_t i = 0; i < m.points.size(); ++i) {
        if (binary[0] == '1') {
          EXPECT_EQ(back->points[i], m.points[i]);
        } else {  // VTK's ASCII writer prints fewer digits than a double holds
          EXPECT_NEAR(back->points[i], m.points[i], 1e-9);
        }
      }
      EXPECT_EQ(cell_list(*back), cell_list(m)) << out;
    }
  }
  if (!testing::have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  const std::string script =
      "import sys, meshio\n"
      "m = meshio.read(sys.argv[1])\n"
      "m.cell_data = {'label': [d.astype('int32') for d in m.cell_data['label']]}\n"
      "meshio.write(sys.argv[2], m, binary=(sys.argv[3] == '1'))\n";
  for (const char* binary : {"0", "1"}) {
    const std::string out = dir.file(std::string("meshio") + binary + ".vtk");
    testing::run_python(dir, "convert.py", script, {dir.file("m.vtu"), out, binary});
    EXPECT_EQ(read_bytes(out).rfind("# vtk DataFile Version 5.1", 0), 0u);
    Result<Mesh> back = read_mesh(out);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    EXPECT_EQ(back->points, m.points);
    EXPECT_EQ(cell_multiset(*back), cell_multiset(m)) << out;
  }
}

// A .vtu holding vertex and line cells beside the volume (as meshio converts a Gmsh
// export): refused by default, skipped and counted on request.
TEST(MeshReaders, VtuWithVertexAndLineCells) {
  if (!testing::have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  TempDir dir;
  const std::string script =
      "import sys, meshio, numpy as np\n"
      "p = np.array([[0,0,0],[1,0,0],[0,1,0],[0,0,1]], dtype=float)\n"
      "cells = [('vertex', [[0]]), ('line', [[0,1],[1,2]]), ('triangle', [[0,2,1]]),"
      " ('tetra', [[0,1,2,3]])]\n"
      "meshio.write(sys.argv[1], meshio.Mesh(p, cells, cell_data={'label': "
      "[np.array([1],dtype='int32'), np.array([1,1],dtype='int32'), np.array([2],dtype='int32'),"
      " np.array([3],dtype='int32')]}))\n";
  testing::run_python(dir, "mixed.py", script, {dir.file("x.vtu")});
  EXPECT_EQ(read_mesh(dir.file("x.vtu")).status().code(), ErrorCode::kUnsupportedFormat);
  ReadMeshOptions skip;
  skip.skip_foreign_cells = true;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("x.vtu"), skip);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r->mesh.num_cells(), 2);
  EXPECT_EQ(r->mesh.labels, (std::vector<Label>{2, 3}));
  EXPECT_EQ(r->skipped_cells.at("vertex"), 1);
  EXPECT_EQ(r->skipped_cells.at("line"), 2);
}

// ---- corrupt files --------------------------------------------------------------------------

bool one_line_corrupt(const Status& s) {
  return (s.code() == ErrorCode::kCorruptFile || s.code() == ErrorCode::kUnsupportedFormat ||
          s.code() == ErrorCode::kTooLarge) &&
         s.message().find('\n') == std::string::npos && !s.message().empty();
}

// Every file truncated at many lengths, and with bytes flipped: an error of one line or,
// for a flip that leaves a valid file, a mesh that passes its own invariants.
TEST(MeshReaders, TruncatedAndFlippedFilesFailCleanly) {
  TempDir dir;
  const Mesh m = every_type_mesh(true);
  const std::vector<Format> formats = {
      {"a", ".msh", true, GmshVersion::k22, true},  {"b", ".msh", false, GmshVersion::k22, true},
      {"c", ".msh", true, GmshVersion::k41, false}, {"d", ".msh", false, GmshVersion::k41, false},
      {"e", ".inp", false, GmshVersion::k22, true}, {"f", ".mesh", false, GmshVersion::k22, false}};
  std::uint32_t seed = 12345;
  auto next = [&seed] {
    seed = seed * 1664525u + 1013904223u;
    return seed >> 8;
  };
  int cases = 0;
  for (const Format& f : formats) {
    MeshWriteOptions options;
    options.binary = f.binary;
    options.gmsh_version = f.version;
    const std::string good = dir.file(f.name + "_good" + f.ext);
    ASSERT_TRUE(write_mesh(m, good, options).is_ok());
    const std::string bytes = read_bytes(good);
    const std::string bad = dir.file(f.name + "_bad" + f.ext);
    // Truncations: every length up to 200 bytes, then every 7th.
    for (std::size_t len = 0; len + 1 < bytes.size(); len += len < 200 ? 1 : 11) {
      write_bytes(bad, bytes.substr(0, len));
      Result<Mesh> r = read_mesh(bad);
      ++cases;
      if (r.is_ok()) {
        // Only a cut in the trailing newline can leave a whole file.
        EXPECT_TRUE(r->check_invariants().is_ok());
        continue;
      }
      EXPECT_TRUE(one_line_corrupt(r.status()))
          << f.name << " cut at " << len << ": " << r.status().message();
    }
    for (int flip = 0; flip < 250; ++flip) {
      std::string changed = bytes;
      for (int k = 0; k < 3; ++k) {
        const std::size_t at = next() % changed.size();
        changed[at] = static_cast<char>(next() & 0xff);
      }
      write_bytes(bad, changed);
      Result<Mesh> r = read_mesh(bad);
      ++cases;
      if (r.is_ok()) {
        EXPECT_TRUE(r->check_invariants().is_ok());
      } else {
        EXPECT_TRUE(one_line_corrupt(r.status())) << f.name << ": " << r.status().message();
      }
    }
  }
  EXPECT_GT(cases, 2500);
}

TEST(MeshReaders, ErrorsNameTheLine) {
  TempDir dir;
  write_bytes(dir.file("a.inp"), "*NODE\n1, 0, 0, 0\n2, x, 0, 0\n");
  Result<Mesh> a = read_mesh(dir.file("a.inp"));
  EXPECT_EQ(a.status().code(), ErrorCode::kCorruptFile);
  EXPECT_NE(a.status().message().find("line 3: bad coordinate 'x'"), std::string::npos)
      << a.status().message();
  write_bytes(dir.file("b.inp"),
              "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 2\n");
  EXPECT_NE(read_mesh(dir.file("b.inp")).status().message().find("line 4: C3D4 element needs"),
            std::string::npos);
  write_bytes(dir.file("c.inp"),
              "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D4, ELSET=LABEL_1\n1, 1, 1, 1, 9\n");
  EXPECT_NE(read_mesh(dir.file("c.inp")).status().message().find("refers to node 9"),
            std::string::npos);
  write_bytes(dir.file("d.mesh"), "MeshVersionFormatted 2\nDimension 3\nVertices\n2\n0 0 0 0\n");
  Result<Mesh> d = read_mesh(dir.file("d.mesh"));
  EXPECT_NE(d.status().message().find("bad or missing vertex 2 of 2"), std::string::npos)
      << d.status().message();
  write_bytes(dir.file("e.msh"), "$MeshFormat\n3.0 0 8\n$EndMeshFormat\n");
  EXPECT_EQ(read_mesh(dir.file("e.msh")).status().code(), ErrorCode::kUnsupportedFormat);
  write_bytes(dir.file("f.msh"), "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n");
  Result<Mesh> f = read_mesh(dir.file("f.msh"));
  EXPECT_EQ(f.status().code(), ErrorCode::kCorruptFile);
  EXPECT_NE(f.status().message().find("$EndNodes"), std::string::npos) << f.status().message();
}

// The shared referee reads what these readers read: the same number of cells of each
// type (meshio's abaqus reader knows no C3D5, so the .inp case has no pyramid).
TEST(MeshReaders, RefereeReadsTheSameFiles) {
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck not available";
  TempDir dir;
  for (const char* ext : {".msh", ".inp", ".mesh"}) {
    Mesh m = every_type_mesh(false);
    if (std::string(ext) == ".inp") {  // drop the pyramid (cell 3)
      m.cell_types.pop_back();
      m.offsets.pop_back();
      m.labels.pop_back();
      m.connectivity.resize(static_cast<std::size_t>(m.offsets.back()));
    }
    const std::string path = dir.file(std::string("r") + ext);
    ASSERT_TRUE(write_mesh(m, path).is_ok());
    const testutil::ProcessResult r = testutil::run_meshcheck(path, {"--json"});
    Result<Mesh> ours = read_mesh(path);
    ASSERT_TRUE(ours.is_ok());
    const std::size_t json_end = r.out.rfind('}');
    ASSERT_NE(json_end, std::string::npos) << ext << ": " << r.out << r.err;
    const auto j = nlohmann::json::parse(r.out.substr(0, json_end + 1));
    std::int64_t cells = 0;
    for (const auto& [type, count] : j["elements"].items()) {
      cells += count.get<std::int64_t>();
      bool found = false;
      for (const mesh::CellTypeInfo& info : mesh::kCellTypes) {
        if (type == info.name) {
          EXPECT_EQ(ours->count_cells(info.type), count.get<std::int64_t>()) << ext << " " << type;
          found = true;
        }
      }
      EXPECT_TRUE(found) << type;
    }
    EXPECT_EQ(cells, ours->num_cells()) << ext;
    EXPECT_EQ(j["nodes"].get<std::int64_t>(), ours->num_points()) << ext;
  }
}

}  // namespace
}  // namespace voxmesh::io
