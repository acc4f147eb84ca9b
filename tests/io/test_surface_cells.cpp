// Surface cells (triangles, quads) in every writer whose format has them: a closed surface
// mesh alone and a volume mesh with labelled faces. meshio reads each file (cells per type,
// per-label area or volume, and the volume the faces enclose, whose sign says that the
// winding survived); gmsh checks its own format and MEDIT, and its re-export shows the
// physical groups of dimension 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_support.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {
namespace {

using mesh::CellType;
using mesh::Mesh;
using testing::have_meshio;
using testing::run_python;
using testutil::TempDir;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// two_hexes() with faces: the bottom of each hex as a quad (label 7, wound outward, -z)
// and the top of each as two triangles (label 8, wound outward, +z).
Mesh hexes_with_faces() {
  Mesh m = testing::two_hexes();
  for (int i = 0; i < 2; ++i) {
    const Index* h = m.cell_nodes(i);
    const Index bottom[4] = {h[0], h[3], h[2], h[1]};
    const Index top1[3] = {h[4], h[5], h[6]};
    const Index top2[3] = {h[4], h[6], h[7]};
    const std::vector<Index> b(bottom, bottom + 4), t1(top1, top1 + 3), t2(top2, top2 + 3);
    m.add_cell(CellType::kQuad, b.data(), 7);
    m.add_cell(CellType::kTriangle, t1.data(), 8);
    m.add_cell(CellType::kTriangle, t2.data(), 8);
  }
  return m;
}

double det3(const double* a, const double* b, const double* c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

// What the meshio script prints, from the Mesh: points, cells per type, per label the
// dimension, count and measure (area or volume), and the volume enclosed by the 2-D cells
// (sum of p0 . (p1 x p2) / 6 over their triangles: positive for outward faces).
std::string summary(const Mesh& m) {
  std::ostringstream s;
  s << "points " << m.num_points() << "\n";
  std::map<std::string, int> per_type;
  std::map<int, std::pair<int, double>> per_label;
  std::map<int, int> dim_of;
  double enclosed = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const mesh::CellTypeInfo& info = mesh::cell_info(m.cell_type(c));
    ++per_type[info.name];
    const Index* n = m.cell_nodes(c);
    double measure = 0;
    for (int t = 0; t < info.num_tets; ++t) {
      const double* a = m.point(n[info.tets[t][0]]);
      const double* b = m.point(n[info.tets[t][1]]);
      const double* d = m.point(n[info.tets[t][2]]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double v[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
      if (info.dimension == 2) {
        const double x[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                             u[0] * v[1] - u[1] * v[0]};
        measure += 0.5 * std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        enclosed += det3(a, b, d) / 6.0;
      } else {
        const double* e = m.point(n[info.tets[t][3]]);
        const double w[3] = {e[0] - a[0], e[1] - a[1], e[2] - a[2]};
        measure += det3(u, v, w) / 6.0;
      }
    }
    auto& l = per_label[m.labels[c]];
    ++l.first;
    l.second += measure;
    dim_of[m.labels[c]] = info.dimension;
  }
  for (const auto& [type, n] : per_type) s << "cells " << type << " " << n << "\n";
  char line[128];
  for (const auto& [label, cm] : per_label) {
    std::snprintf(line, sizeof line, "label %d dim %d cells %d measure %.6f\n", label,
                  dim_of[label], cm.first, cm.second);
    s << line;
  }
  std::snprintf(line, sizeof line, "enclosed %.6f\n", enclosed);
  s << line;
  return s.str();
}

constexpr const char* kMeshioScript = R"PY(
import sys
import numpy as np
import meshio

TETS = {"tetra": [(0, 1, 2, 3)],
        "hexahedron": [(0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6),
                       (0, 5, 1, 6)]}
TRIS = {"triangle": [(0, 1, 2)], "quad": [(0, 1, 2), (0, 2, 3)]}

m = meshio.read(sys.argv[1])
p = np.asarray(m.points, dtype=float)
labels = None
for key in ("label", "gmsh:physical", "medit:ref"):
    if key in m.cell_data:
        labels = [np.asarray(a).astype(np.int64).ravel() for a in m.cell_data[key]]
        break
if labels is None:  # Abaqus: element sets LABEL_<n>
    labels = [np.full(len(b.data), -1, dtype=np.int64) for b in m.cells]
    for name, per_block in m.cell_sets.items():
        if name.upper().startswith("LABEL_"):
            for i, ids in enumerate(per_block):
                labels[i][np.asarray(ids, dtype=np.int64)] = int(name[6:])
print("points", len(p))
counts, per_label, dims, enclosed = {}, {}, {}, 0.0
for block, lab in zip(m.cells, labels):
    c = np.asarray(block.data)
    counts[block.type] = counts.get(block.type, 0) + len(c)
    measure = np.zeros(len(c))
    if block.type in TRIS:
        for t in TRIS[block.type]:
            a, b, d = p[c[:, t[0]]], p[c[:, t[1]]], p[c[:, t[2]]]
            measure += 0.5 * np.linalg.norm(np.cross(b - a, d - a), axis=1)
            enclosed += float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum()) / 6.0
        dim = 2
    else:
        for t in TETS[block.type]:
            a = p[c[:, t[0]]]
            measure += np.einsum("ij,ij->i", np.cross(p[c[:, t[1]]] - a, p[c[:, t[2]]] - a),
                                 p[c[:, t[3]]] - a) / 6.0
        dim = 3
    for l, v in zip(lab, measure):
        n, s = per_label.get(int(l), (0, 0.0))
        per_label[int(l)] = (n + 1, s + v)
        dims[int(l)] = dim
for t in sorted(counts):
    print("cells", t, counts[t])
for l in sorted(per_label):
    print("label %d dim %d cells %d measure %.6f" % (l, dims[l], per_label[l][0], per_label[l][1]))
print("enclosed %.6f" % enclosed)
)PY";

std::string summary_lines(const std::string& output) {
  std::istringstream in(output);
  std::string line, kept;
  while (std::getline(in, line)) {
    for (const char* key : {"points ", "cells ", "label ", "enclosed "}) {
      if (line.rfind(key, 0) == 0) {
        kept += line + "\n";
        break;
      }
    }
  }
  return kept;
}

struct SurfaceFormat {
  std::string name;
  std::string ext;
  MeshWriteOptions options;
};

std::vector<SurfaceFormat> surface_formats() {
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
          {"msh41_ascii", ".msh", v41_ascii},
          {"inp", ".inp", {}},
          {"medit", ".mesh", {}}};
}

struct SurfaceCase {
  std::string name;
  Mesh mesh;
};

std::vector<SurfaceCase> surface_meshes() {
  return {{"box_surface", testing::box_surface()}, {"hexes_with_faces", hexes_with_faces()}};
}

TEST(SurfaceMeshes, AreWhatTheTestsSay) {
  EXPECT_EQ(summary(testing::box_surface()),
            "points 12\ncells quad 6\ncells triangle 8\nlabel 1 dim 2 cells 4 measure 4.000000\n"
            "label 2 dim 2 cells 8 measure 4.000000\nlabel 3 dim 2 cells 2 measure 2.000000\n"
            "enclosed 2.000000\n");
  EXPECT_EQ(testing::box_surface().dimension(), 2);
  EXPECT_EQ(hexes_with_faces().dimension(), 3);
}

class SurfaceEveryFormat : public ::testing::TestWithParam<std::tuple<int, int>> {
 protected:
  SurfaceFormat format() const { return surface_formats()[std::get<0>(GetParam())]; }
  SurfaceCase mesh_case() const { return surface_meshes()[std::get<1>(GetParam())]; }
};

TEST_P(SurfaceEveryFormat, MeshioSeesTheCells) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  const SurfaceFormat f = format();
  const SurfaceCase c = mesh_case();
  TempDir dir;
  const std::string path = dir.file("m" + f.ext);
  const Status s = write_mesh(c.mesh, path, f.options);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"m" + f.ext});
  const std::string got = summary_lines(run_python(dir, "surface.py", kMeshioScript, {path}));
  EXPECT_EQ(got, summary(c.mesh)) << f.name;
}

INSTANTIATE_TEST_SUITE_P(
    Formats, SurfaceEveryFormat,
    ::testing::Combine(::testing::Range(0, static_cast<int>(surface_formats().size())),
                       ::testing::Range(0, static_cast<int>(surface_meshes().size()))),
    [](const ::testing::TestParamInfo<std::tuple<int, int>>& info) {
      return surface_formats()[std::get<0>(info.param)].name + "_" +
             surface_meshes()[std::get<1>(info.param)].name;
    });

// gmsh's coherence check (no warnings, no errors) on its own format and on MEDIT.
TEST(GmshSurfaces, GmshCheckIsClean) {
  if (!testutil::program_available("gmsh")) GTEST_SKIP() << "gmsh not installed";
  for (const SurfaceFormat& f : surface_formats()) {
    if (f.ext != ".msh" && f.ext != ".mesh") continue;  // the formats gmsh reads
    for (const SurfaceCase& c : surface_meshes()) {
      SCOPED_TRACE(f.name + " " + c.name);
      TempDir dir;
      const std::string path = dir.file("m" + f.ext);
      ASSERT_TRUE(write_mesh(c.mesh, path, f.options).is_ok());
      const auto r = testutil::run_process({"gmsh", "-check", path});
      EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
      EXPECT_EQ((r.out + r.err).find("Warning"), std::string::npos) << r.out << r.err;
      EXPECT_EQ((r.out + r.err).find("Error"), std::string::npos) << r.out << r.err;
    }
  }
}

// gmsh's re-export of our Gmsh files as MSH 2.2 ASCII: every physical group has the
// dimension of its cells, and every element sits in the group of its label.
struct GmshGroups {
  std::map<std::pair<int, int>, std::string> names;  // (dim, tag) -> name
  std::map<std::string, int> elements;               // "type <t> physical <p>" -> count
};

GmshGroups gmsh_groups(const std::string& path) {
  GmshGroups g;
  std::ifstream in(path);
  std::string token;
  while (in >> token) {
    if (token == "$PhysicalNames") {
      int n;
      in >> n;
      for (int i = 0; i < n; ++i) {
        int dim, tag;
        std::string name;
        in >> dim >> tag >> name;
        g.names[{dim, tag}] = name;
      }
    } else if (token == "$Elements") {
      long n;
      in >> n;
      std::string line;
      std::getline(in, line);
      for (long e = 0; e < n; ++e) {
        std::getline(in, line);
        std::istringstream fields(line);
        long id;
        int type, ntags, physical;
        fields >> id >> type >> ntags >> physical;
        ++g.elements["type " + std::to_string(type) + " physical " + std::to_string(physical)];
      }
    }
  }
  return g;
}

TEST(GmshSurfaces, PhysicalGroupsHaveTheCellsDimension) {
  if (!testutil::program_available("gmsh")) GTEST_SKIP() << "gmsh not installed";
  // Label 1 on both a hex and faces: one volume group and one surface group of tag 1.
  Mesh m = hexes_with_faces();
  for (std::int64_t c = 2; c < m.num_cells(); ++c) m.labels[c] = c < 5 ? 1 : 8;
  for (const SurfaceFormat& f : surface_formats()) {
    if (f.ext != ".msh") continue;
    SCOPED_TRACE(f.name);
    TempDir dir;
    ASSERT_TRUE(write_mesh(m, dir.file("m.msh"), f.options).is_ok());
    const auto r = testutil::run_process(
        {"gmsh", dir.file("m.msh"), "-0", "-format", "msh22", "-o", dir.file("re.msh")});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const GmshGroups g = gmsh_groups(dir.file("re.msh"));
    const std::map<std::pair<int, int>, std::string> names = {{{2, 1}, "\"label_1\""},
                                                              {{2, 8}, "\"label_8\""},
                                                              {{3, 1}, "\"label_1\""},
                                                              {{3, 2}, "\"label_2\""}};
    EXPECT_EQ(g.names, names);
    // Hexes (5) in volumes 1 and 2; hex 0's quad and first triangle pair in surface 1,
    // the rest in surface 8.
    const std::map<std::string, int> elements = {
        {"type 5 physical 1", 1}, {"type 5 physical 2", 1}, {"type 3 physical 1", 1},
        {"type 2 physical 1", 2}, {"type 3 physical 8", 1}, {"type 2 physical 8", 2}};
    EXPECT_EQ(g.elements, elements);
  }
}

TEST(GmshSurfaces, Msh41SurfaceOnlyEntities) {
  TempDir dir;
  MeshWriteOptions v41;
  v41.gmsh_version = GmshVersion::k41;
  v41.binary = false;
  ASSERT_TRUE(write_mesh(testing::box_surface(), dir.file("m.msh"), v41).is_ok());
  const std::string text = read_bytes(dir.file("m.msh"));
  EXPECT_NE(text.find("$PhysicalNames\n3\n2 1 \"label_1\"\n2 2 \"label_2\"\n2 3 \"label_3\"\n"),
            std::string::npos)
      << text;
  // No points, curves or volumes; three surfaces with their boxes and physical tag.
  EXPECT_NE(text.find("$Entities\n0 0 3 0\n1 0 0 0 2 1 1 1 1 0\n2 0 0 0 2 1 1 1 2 0\n"
                      "3 0 0 0 2 1 1 1 3 0\n$EndEntities\n"),
            std::string::npos)
      << text;
  // The node block lies on surface 1; element blocks are of dimension 2.
  EXPECT_NE(text.find("$Nodes\n1 12 1 12\n2 1 0 12\n"), std::string::npos) << text;
  EXPECT_NE(text.find("$Elements\n3 14 1 14\n2 1 3 4\n"), std::string::npos) << text;
}

TEST(MeditSurfaces, Sections) {
  TempDir dir;
  ASSERT_TRUE(write_mesh(testing::box_surface(), dir.file("m.mesh")).is_ok());
  const std::string text = read_bytes(dir.file("m.mesh"));
  EXPECT_NE(text.find("\nTriangles\n8\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nQuadrilaterals\n6\n"), std::string::npos) << text;
}

TEST(AbaqusSurfaces, ShellElementTypes) {
  TempDir dir;
  ASSERT_TRUE(write_mesh(testing::box_surface(), dir.file("m.inp")).is_ok());
  const std::string text = read_bytes(dir.file("m.inp"));
  EXPECT_NE(text.find("*ELEMENT, TYPE=S4, ELSET=LABEL_1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("*ELEMENT, TYPE=S3, ELSET=LABEL_2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("*ELEMENT, TYPE=S4, ELSET=LABEL_3\n"), std::string::npos) << text;
}

// VTK files of surface cells come back through read_mesh as they were.
TEST(ReadMeshSurfaces, VtkRoundTrip) {
  TempDir dir;
  for (const Mesh& m : {testing::box_surface(), hexes_with_faces()}) {
    for (const char* name : {"m.vtu", "m.vtk"}) {
      ASSERT_TRUE(write_mesh(m, dir.file(name)).is_ok());
      Result<Mesh> back = read_mesh(dir.file(name));
      ASSERT_TRUE(back.is_ok()) << back.status().message();
      EXPECT_EQ(back->points, m.points);
      EXPECT_EQ(back->connectivity, m.connectivity);
      EXPECT_EQ(back->labels, m.labels);
      EXPECT_EQ(back->cell_types, m.cell_types);
      EXPECT_EQ(back->offsets, m.offsets);
    }
  }
}

}  // namespace
}  // namespace voxmesh::io
