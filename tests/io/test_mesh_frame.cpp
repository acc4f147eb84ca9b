// The frame at the edges: meshes are LPS inside, MeshWriteOptions::frame chooses what a
// file holds, the file records it where it can, and read_mesh converts back. Raw file
// coordinates are checked by readers that are not ours: meshio for the meshio formats and
// the referee's own Vista decoder (meshcheck's read_vista_mesh) for .v.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "io_test_support.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {
namespace {

namespace fs = std::filesystem;
using image::Convention;
using mesh::Mesh;
using testing::g17;
using testing::have_meshio;
using testing::run_python;
using testutil::TempDir;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Every point as "x y z" per line, with x and y negated for RAS; `as_float` rounds to
// float32 first (Vista stores float32).
std::string points_text(const Mesh& m, Convention frame, bool as_float = false) {
  std::string out;
  const double flip = frame == Convention::kRas ? -1.0 : 1.0;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    double x[3] = {flip * m.point(p)[0], flip * m.point(p)[1], m.point(p)[2]};
    if (as_float) {
      for (double& v : x) v = static_cast<float>(v);
    }
    out += g17(x[0]) + " " + g17(x[1]) + " " + g17(x[2]) + "\n";
  }
  return out;
}

// meshio's points, or for .v those of the referee's decoder, as points_text prints them.
constexpr const char* kPointsScript = R"PY(
import sys, importlib.machinery, importlib.util
import meshio
path = sys.argv[1]
if path.endswith(".v"):
    loader = importlib.machinery.SourceFileLoader("meshcheck", sys.argv[2])
    spec = importlib.util.spec_from_loader("meshcheck", loader)
    meshcheck = importlib.util.module_from_spec(spec)
    loader.exec_module(meshcheck)
    m = meshcheck.read_vista_mesh(path)
else:
    m = meshio.read(path)
for p in m.points:
    print("P", " ".join("%.17g" % float(v) for v in p))
)PY";

// Only the "P ..." lines of the script (meshio may print notes of its own on stdout).
std::string point_lines(const std::string& output) {
  std::string out;
  std::size_t at = 0;
  while (at < output.size()) {
    std::size_t end = output.find('\n', at);
    if (end == std::string::npos) end = output.size();
    if (output.compare(at, 2, "P ") == 0) out += output.substr(at + 2, end - at - 2) + "\n";
    at = end + 1;
  }
  return out;
}

struct FrameFormat {
  std::string name;
  std::string ext;
  MeshWriteOptions options;
};

std::vector<FrameFormat> frame_formats() {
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
          {"medit", ".mesh", {}},
          {"vista", ".v", {}}};
}

class FrameEveryFormat : public ::testing::TestWithParam<std::tuple<int, Convention>> {
 protected:
  FrameFormat format() const {
    FrameFormat f = frame_formats()[std::get<0>(GetParam())];
    f.options.frame = std::get<1>(GetParam());
    return f;
  }
};

// The file holds the coordinates in the frame asked for, per meshio / the referee.
TEST_P(FrameEveryFormat, FileHoldsTheFramesCoordinates) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  const FrameFormat f = format();
  if (f.ext == ".v" && !testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck missing";
  TempDir dir;
  const Mesh m = testing::two_hexes();
  const std::string path = dir.file("m" + f.ext);
  const Status s = write_mesh(m, path, f.options);
  ASSERT_TRUE(s.is_ok()) << s.message();
  const std::string got =
      point_lines(run_python(dir, "points.py", kPointsScript, {path, VOXMESH_MESHCHECK}));
  EXPECT_EQ(got, points_text(m, f.options.frame, /*as_float=*/f.ext == ".v")) << f.name;
}

std::vector<FrameFormat> readable_frame_formats() {
  std::vector<FrameFormat> out;
  for (const FrameFormat& f : frame_formats()) {
    if (f.ext == ".vtu" || f.ext == ".vtk" || f.ext == ".v") out.push_back(f);
  }
  return out;
}

class FrameReadBack : public ::testing::TestWithParam<std::tuple<int, Convention>> {
 protected:
  FrameFormat format() const {
    FrameFormat f = readable_frame_formats()[std::get<0>(GetParam())];
    f.options.frame = std::get<1>(GetParam());
    return f;
  }
};

// Formats we read: the recorded frame comes back and the points are LPS again.
TEST_P(FrameReadBack, ReadMeshConvertsBackToLps) {
  const FrameFormat f = format();
  TempDir dir;
  const Mesh m = testing::two_hexes();
  const std::string path = dir.file("m" + f.ext);
  ASSERT_TRUE(write_mesh(m, path, f.options).is_ok());
  Result<ReadMeshResult> back = read_mesh_with_frame(path);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  ASSERT_TRUE(back->recorded_frame.has_value());
  EXPECT_EQ(*back->recorded_frame, f.options.frame);
  EXPECT_EQ(back->frame, f.options.frame);
  EXPECT_EQ(points_text(back->mesh, Convention::kLps),
            points_text(m, Convention::kLps, /*as_float=*/f.ext == ".v"));
  EXPECT_EQ(back->mesh.connectivity, m.connectivity);
  EXPECT_EQ(back->mesh.labels, m.labels);
  // read_mesh is the same without the frame facts.
  Result<Mesh> plain = read_mesh(path);
  ASSERT_TRUE(plain.is_ok()) << plain.status().message();
  EXPECT_EQ(plain->points, back->mesh.points);
}

std::string frame_param_name(const ::testing::TestParamInfo<std::tuple<int, Convention>>& info) {
  return frame_formats()[std::get<0>(info.param)].name + "_" +
         image::convention_name(std::get<1>(info.param));
}

INSTANTIATE_TEST_SUITE_P(
    Formats, FrameEveryFormat,
    ::testing::Combine(::testing::Range(0, static_cast<int>(frame_formats().size())),
                       ::testing::Values(Convention::kLps, Convention::kRas)),
    frame_param_name);

INSTANTIATE_TEST_SUITE_P(
    Formats, FrameReadBack,
    ::testing::Combine(::testing::Range(0, static_cast<int>(readable_frame_formats().size())),
                       ::testing::Values(Convention::kLps, Convention::kRas)),
    [](const ::testing::TestParamInfo<std::tuple<int, Convention>>& info) {
      return readable_frame_formats()[std::get<0>(info.param)].name + "_" +
             image::convention_name(std::get<1>(info.param));
    });

// The record itself, as other programs see it.
TEST(FrameRecord, VtuFieldDataPerMeshio) {
  if (!have_meshio()) GTEST_SKIP() << "python3 with meshio not installed";
  TempDir dir;
  MeshWriteOptions ras;
  ras.frame = Convention::kRas;
  ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("m.vtu"), ras).is_ok());
  const std::string got =
      run_python(dir, "field.py",
                 "import sys, meshio\nm = meshio.read(sys.argv[1])\n"
                 "print(bytes(int(c) for c in m.field_data['voxmesh_frame']).decode())\n",
                 {dir.file("m.vtu")});
  EXPECT_EQ(got, "RAS\n");
}

TEST(FrameRecord, LegacyVtkFieldDataPerVtkPython) {
  if (!testing::have_python("vtk")) GTEST_SKIP() << "python3-vtk not installed";
  TempDir dir;
  for (bool binary : {true, false}) {
    MeshWriteOptions ras;
    ras.frame = Convention::kRas;
    ras.binary = binary;
    ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("m.vtk"), ras).is_ok());
    const std::string got =
        run_python(dir, "field.py",
                   "import sys, vtk\nr = vtk.vtkUnstructuredGridReader()\n"
                   "r.SetFileName(sys.argv[1])\nr.Update()\n"
                   "a = r.GetOutput().GetFieldData().GetArray('voxmesh_frame')\n"
                   "print(''.join(chr(int(a.GetTuple1(i))) for i in "
                   "range(a.GetNumberOfTuples())))\n",
                   {dir.file("m.vtk")});
    EXPECT_EQ(got, "RAS\n") << (binary ? "binary" : "ascii");
  }
}

TEST(FrameRecord, VistaAttributeAndRefereeStillReadsIt) {
  TempDir dir;
  MeshWriteOptions ras;
  ras.frame = Convention::kRas;
  ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("m.v"), ras).is_ok());
  const std::string bytes = read_bytes(dir.file("m.v"));
  const std::string header = bytes.substr(0, bytes.find("\f\n"));
  // In the vertex graph (the first graph), after its other attributes.
  EXPECT_NE(header.find("\t\tframe: RAS\n\t}\n\tgraph: graph {"), std::string::npos) << header;
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck missing";
  const auto r = testutil::run_meshcheck(dir.file("m.v"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
}

TEST(FrameRecord, TextFormatsNameTheFrame) {
  TempDir dir;
  MeshWriteOptions ras;
  ras.frame = Convention::kRas;
  ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("m.inp"), ras).is_ok());
  const std::string inp = read_bytes(dir.file("m.inp"));
  EXPECT_NE(inp.substr(0, inp.find("*NODE")).find("frame RAS"), std::string::npos) << inp;
  ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("d.inp")).is_ok());
  EXPECT_NE(read_bytes(dir.file("d.inp")).find("frame LPS"), std::string::npos);
}

// options.frame overrides a record and provides one where the file has none.
TEST(ReadMeshFrame, OptionOverridesTheRecord) {
  TempDir dir;
  const Mesh m = testing::two_hexes();
  MeshWriteOptions ras;
  ras.frame = Convention::kRas;
  ASSERT_TRUE(write_mesh(m, dir.file("m.vtu"), ras).is_ok());
  ReadMeshOptions as_lps;
  as_lps.frame = Convention::kLps;
  Result<ReadMeshResult> r = read_mesh_with_frame(dir.file("m.vtu"), as_lps);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->recorded_frame, std::optional<Convention>(Convention::kRas));
  EXPECT_EQ(r->frame, Convention::kLps);
  // Taken as LPS: the file's RAS coordinates come back unconverted.
  EXPECT_EQ(points_text(r->mesh, Convention::kLps), points_text(m, Convention::kRas));
}

TEST(ReadMeshFrame, FilesWithoutRecordAreLpsUnlessTold) {
  TempDir dir;
  // A legacy file as other programs write it: no voxmesh_frame.
  std::ofstream(dir.file("plain.vtk"))
      << "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n"
         "1 2 3 2 2 3 1 3 3 1 2 4\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nCELL_DATA 1\n"
         "SCALARS label unsigned_short 1\nLOOKUP_TABLE default\n1\n";
  Result<ReadMeshResult> lps = read_mesh_with_frame(dir.file("plain.vtk"));
  ASSERT_TRUE(lps.is_ok()) << lps.status().message();
  EXPECT_FALSE(lps->recorded_frame.has_value());
  EXPECT_EQ(lps->frame, Convention::kLps);
  EXPECT_EQ(lps->mesh.points, (std::vector<double>{1, 2, 3, 2, 2, 3, 1, 3, 3, 1, 2, 4}));
  ReadMeshOptions ras;
  ras.frame = Convention::kRas;
  Result<Mesh> converted = read_mesh(dir.file("plain.vtk"), ras);
  ASSERT_TRUE(converted.is_ok()) << converted.status().message();
  EXPECT_EQ(converted->points, (std::vector<double>{-1, -2, 3, -2, -2, 3, -1, -3, 3, -1, -2, 4}));
}

TEST(ReadMeshFrame, UnknownRecordIsCorrupt) {
  TempDir dir;
  std::ofstream(dir.file("bad.vtk"))
      << "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nFIELD FieldData 1\n"
         "voxmesh_frame 1 3 char\n88 89 90\nPOINTS 4 double\n"
         "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\nCELL_DATA 1\n"
         "SCALARS label unsigned_short 1\nLOOKUP_TABLE default\n1\n";
  Result<Mesh> vtk = read_mesh(dir.file("bad.vtk"));
  EXPECT_EQ(vtk.status().code(), ErrorCode::kCorruptFile) << vtk.status().message();
  EXPECT_NE(vtk.status().message().find("'XYZ'"), std::string::npos) << vtk.status().message();

  ASSERT_TRUE(write_mesh(testing::two_hexes(), dir.file("m.v")).is_ok());
  std::string bytes = read_bytes(dir.file("m.v"));
  const std::size_t at = bytes.find("frame: LPS");
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, 10, "frame: XYZ");
  std::ofstream(dir.file("bad.v"), std::ios::binary) << bytes;
  Result<Mesh> vista = read_mesh(dir.file("bad.v"));
  EXPECT_EQ(vista.status().code(), ErrorCode::kCorruptFile) << vista.status().message();
}

}  // namespace
}  // namespace voxmesh::io
