// The two surface-only formats. Binary STL: meshio reads the triangles back (float32
// coordinates, quads as the table's two triangles), and a numpy decoder of the raw records
// checks the header, the count, the attribute words and that every stored normal is the
// unit normal of its triangle. OBJ: meshio reads the points exactly, the faces with their
// winding, and one group per label in label order.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_support.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {
namespace {

using image::Convention;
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

// box_surface() moved off the origin and scaled by awkward factors, so that float32 and
// shortest round-trip printing both matter.
Mesh offset_box() {
  Mesh m = testing::box_surface();
  for (std::size_t i = 0; i < m.points.size(); i += 3) {
    m.points[i] = m.points[i] * 0.1 + 100.3;
    m.points[i + 1] = m.points[i + 1] / 3.0 - 7.0;
    m.points[i + 2] = m.points[i + 2] * 2.2 + 1e-3;
  }
  return m;
}

std::string vertex_text(const double* p, Convention frame, bool as_float) {
  const double flip = frame == Convention::kRas ? -1.0 : 1.0;
  double x[3] = {flip * p[0], flip * p[1], p[2]};
  if (as_float) {
    for (double& v : x) v = static_cast<float>(v);
  }
  return "(" + g17(x[0]) + " " + g17(x[1]) + " " + g17(x[2]) + ")";
}

// A triangle as its vertices in order, rotated so that the smallest comes first: the
// winding is kept, the starting vertex is not.
std::string triangle_text(std::vector<std::string> v) {
  std::rotate(v.begin(), std::min_element(v.begin(), v.end()), v.end());
  return v[0] + " " + v[1] + " " + v[2];
}

// Every triangle of the mesh (quads split as the cell table says), sorted.
std::vector<std::string> triangles(const Mesh& m, Convention frame) {
  std::vector<std::string> out;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const mesh::CellTypeInfo& info = mesh::cell_info(m.cell_type(c));
    for (int t = 0; t < info.num_tets; ++t) {
      std::vector<std::string> v;
      for (int k = 0; k < 3; ++k) {
        v.push_back(vertex_text(m.point(m.cell_nodes(c)[info.tets[t][k]]), frame, true));
      }
      out.push_back(triangle_text(v));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> lines_with(const std::string& text, const std::string& prefix) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) out.push_back(line.substr(prefix.size()));
  }
  return out;
}

// meshio's triangles as "T (x y z) (x y z) (x y z)" (vertices in stored order), and the raw
// records decoded by numpy.
constexpr const char* kStlScript = R"PY(
import sys
import numpy as np
import meshio
path = sys.argv[1]
m = meshio.read(path)
for block in m.cells:
    assert block.type == "triangle", block.type
    for t in block.data:
        print("T " + " ".join("(" + " ".join("%.17g" % float(x) for x in m.points[i]) + ")"
                              for i in t))
raw = open(path, "rb").read()
print("H", raw[:80].rstrip(b"\0").decode())
n = int(np.frombuffer(raw, "<u4", 1, 80)[0])
print("N", n, len(raw) == 84 + 50 * n)
rec = np.frombuffer(raw, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), n, 84)
v = rec["v"].astype(np.float64)
cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
unit = cross / np.linalg.norm(cross, axis=1)[:, None]
print("normal_error %.1e" % np.abs(rec["n"] - unit).max())
print("normal_length_error %.1e" % np.abs(np.linalg.norm(rec["n"], axis=1) - 1).max())
print("attributes", int(rec["a"].max()))
)PY";

std::string script_value(const std::string& out, const std::string& key) {
  const auto v = lines_with(out, key + " ");
  return v.empty() ? "" : v.front();
}

TEST(StlWriter, MeshioAndRawRecordsSeeTheTriangles) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  for (Convention frame : {Convention::kLps, Convention::kRas}) {
    SCOPED_TRACE(image::convention_name(frame));
    TempDir dir;
    const Mesh m = offset_box();
    MeshWriteOptions options;
    options.frame = frame;
    const Status s = write_mesh(m, dir.file("m.stl"), options);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"m.stl"});
    const std::string out = run_python(dir, "stl.py", kStlScript, {dir.file("m.stl")});
    std::vector<std::string> got;
    for (const std::string& t : lines_with(out, "T ")) {
      std::istringstream in(t);
      std::vector<std::string> v(3);
      for (std::string& x : v) {
        std::string a, b, c;
        in >> a >> b >> c;
        x = a + " " + b + " " + c;
      }
      got.push_back(triangle_text(v));
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, triangles(m, frame));
    EXPECT_EQ(got.size(), 20u);  // 8 triangles + 6 quads x 2
    EXPECT_EQ(script_value(out, "H"),
              std::string("voxmesh binary STL, mm, frame ") + image::convention_name(frame));
    EXPECT_EQ(script_value(out, "N"), "20 True");
    // float32 normals of float32 vertices: equal to about 1e-7.
    EXPECT_LE(std::stod(script_value(out, "normal_error")), 1e-6) << out;
    EXPECT_LE(std::stod(script_value(out, "normal_length_error")), 1e-6) << out;
    EXPECT_EQ(script_value(out, "attributes"), "0");
  }
}

TEST(StlWriter, NormalsPointOutOfTheBox) {
  TempDir dir;
  ASSERT_TRUE(write_mesh(testing::box_surface(), dir.file("m.stl")).is_ok());
  const std::string bytes = read_bytes(dir.file("m.stl"));
  ASSERT_EQ(bytes.size(), 84u + 50u * 20u);
  EXPECT_NE(bytes.compare(0, 5, "solid"), 0);
  for (std::size_t t = 0; t < 20; ++t) {
    float f[12];
    std::memcpy(f, bytes.data() + 84 + 50 * t, sizeof f);  // little-endian host
    // Axis-aligned faces: the normal is the outward axis, +-1 exactly.
    const double centre[3] = {(f[3] + f[6] + f[9]) / 3.0, (f[4] + f[7] + f[10]) / 3.0,
                              (f[5] + f[8] + f[11]) / 3.0};
    const double out[3] = {centre[0] - 1.0, centre[1] - 0.5, centre[2] - 0.5};
    EXPECT_EQ(std::abs(f[0]) + std::abs(f[1]) + std::abs(f[2]), 1.0f) << t;
    EXPECT_GT(f[0] * out[0] + f[1] * out[1] + f[2] * out[2], 0.0) << t;
  }
}

TEST(StlObjWriters, VolumeCellsAreRefused) {
  TempDir dir;
  Mesh m = testing::box_surface();
  const Mesh hexes = testing::two_hexes();
  m.add_cell(CellType::kHexahedron, hexes.cell_nodes(0), 9);
  for (const char* name : {"m.stl", "m.obj"}) {
    const Status s = write_mesh(m, dir.file(name));
    EXPECT_EQ(s.code(), ErrorCode::kUnsupportedFormat) << name;
    EXPECT_NE(s.message().find("cell 14 is a hexahedron (a volume cell)"), std::string::npos)
        << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos);
    // A caller that will write volume cells hears it before any work.
    const Status early = check_mesh_output_path(dir.file(name), 3);
    EXPECT_EQ(early.code(), ErrorCode::kUnsupportedFormat) << name;
    EXPECT_NE(early.message().find("holds surfaces only"), std::string::npos) << early.message();
    EXPECT_TRUE(check_mesh_output_path(dir.file(name)).is_ok()) << name;
  }
  EXPECT_TRUE(dir.listing().empty());
}

// meshio's faces and groups: "F <group> <type> (x y z) ..." with the vertices in stored
// order, and every point exactly.
constexpr const char* kObjScript = R"PY(
import sys
import meshio
m = meshio.read(sys.argv[1])
for p in m.points:
    print("P", " ".join("%.17g" % float(x) for x in p))
for block, gid in zip(m.cells, m.cell_data["obj:group_ids"]):
    for face, g in zip(block.data, gid):
        print("F", int(g), block.type,
              " ".join("(" + " ".join("%.17g" % float(x) for x in m.points[i]) + ")" for i in face))
)PY";

TEST(ObjWriter, MeshioSeesFacesAndGroups) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  for (Convention frame : {Convention::kLps, Convention::kRas}) {
    SCOPED_TRACE(image::convention_name(frame));
    TempDir dir;
    const Mesh m = offset_box();
    MeshWriteOptions options;
    options.frame = frame;
    ASSERT_TRUE(write_mesh(m, dir.file("m.obj"), options).is_ok());
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"m.obj"});
    const std::string out = run_python(dir, "obj.py", kObjScript, {dir.file("m.obj")});
    std::vector<std::string> points;
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      const std::string v = vertex_text(m.point(p), frame, false);
      points.push_back(v.substr(1, v.size() - 2));
    }
    EXPECT_EQ(lines_with(out, "P "), points);
    // Group k is the k-th label in ascending order (1, 2, 3 -> 0, 1, 2); a face keeps its
    // nodes in order (starting vertex included).
    std::vector<std::string> want;
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      std::string face =
          std::to_string(m.labels[c] - 1) + " " + mesh::cell_type_name(m.cell_type(c));
      for (int k = 0; k < m.cell_size(c); ++k) {
        face += " " + vertex_text(m.point(m.cell_nodes(c)[k]), frame, false);
      }
      want.push_back(face);
    }
    std::vector<std::string> got = lines_with(out, "F ");
    std::sort(want.begin(), want.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want);
  }
}

TEST(ObjWriter, FileLayout) {
  TempDir dir;
  Mesh m = testing::box_surface();
  m.points[0] = 0.1;
  ASSERT_TRUE(write_mesh(m, dir.file("m.obj")).is_ok());
  const std::string text = read_bytes(dir.file("m.obj"));
  EXPECT_EQ(text.rfind("# voxmesh: 12 vertices, 14 faces", 0), 0u) << text;
  EXPECT_NE(text.find("frame LPS\n"), std::string::npos);
  EXPECT_NE(text.find("\nv 0.1 0 0\nv 1 0 0\n"), std::string::npos) << text;
  EXPECT_EQ(lines_with(text, "g "), (std::vector<std::string>{"label_1", "label_2", "label_3"}));
  // The first face of label 1 is the first bottom quad, 1-based.
  EXPECT_NE(text.find("g label_1\nf 1 4 5 2\n"), std::string::npos) << text;
  EXPECT_EQ(lines_with(text, "f ").size(), 14u);
}

// A write that fails midway (RLIMIT_FSIZE, as a full disk) leaves nothing behind.
TEST(StlObjWriters, FailedWriteLeavesNoFile) {
  for (const char* name : {"m.stl", "m.obj"}) {
    TempDir dir;
    rlimit old_limit{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
    auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old_limit;
    small.rlim_cur = 200;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    const Status s = write_mesh(testing::box_surface(), dir.file(name));
    ::setrlimit(RLIMIT_FSIZE, &old_limit);
    std::signal(SIGXFSZ, old_handler);
    EXPECT_EQ(s.code(), ErrorCode::kIoError) << name << ": " << s.message();
    EXPECT_TRUE(dir.listing().empty()) << name;
  }
}

}  // namespace
}  // namespace voxmesh::io
