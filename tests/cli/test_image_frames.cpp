// The CLI on NIfTI files written by nibabel, checked with nibabel and meshio: a mesh lands
// where nibabel places the image (sform before qform), --frame qform gives the qform's
// placement, the disagreement is a warning on stderr, NIfTI-2 meshes like its NIfTI-1
// twin, and sheared grids are refused alike by info, mesh and check in every format.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "util/process.h"

namespace voxmesh {
namespace {

// Writes the test images into argv[1].
constexpr const char* kMakeImages = R"(
import sys, numpy as np, nibabel as nib
out = sys.argv[1]
d = np.zeros((12, 12, 12), np.uint8)
d[3:9, 3:9, 3:9] = 1
d[4:6, 4:7, 5:8] = 2
# The issue's example: qform diag(2,2,2) (code 1), sform the same shifted 50 mm in x (code 2).
A = np.diag([2.0, 2.0, 2.0, 1.0])
img = nib.Nifti1Image(d, None)
img.set_qform(A, code=1)
S = A.copy(); S[0, 3] = 50
img.set_sform(S, code=2)
nib.save(img, out + "/qs.nii.gz")
# NIfTI-1 and NIfTI-2 twins on an oblique, anisotropic frame.
c, s = np.cos(0.3), np.sin(0.3)
B = np.array([[c, -s, 0, 10], [s, c, 0, -20], [0, 0, 1, 5], [0, 0, 0, 1]]) @ np.diag([0.8, 1.1, 1.5, 1])
for cls, name in ((nib.Nifti1Image, "twin1.nii"), (nib.Nifti2Image, "twin2.nii")):
    im = cls(d, B)
    im.set_qform(B, code=1)
    im.set_sform(B, code=1)
    nib.save(im, out + "/" + name)
# A sheared sform (axis 1 leaning 30 degrees towards axis 0) beside a valid qform.
H = A.copy(); H[0, 1] = 1.0; H[1, 1] = 2 * np.cos(np.pi / 6); H[0, 1] = 2 * np.sin(np.pi / 6)
sh = nib.Nifti1Image(d, None)
sh.set_qform(A, code=1)
sh.set_sform(H, code=2)
nib.save(sh, out + "/sheared.nii.gz")
raw = d.tobytes(order="F")
open(out + "/sheared.nrrd", "wb").write(
    b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 12 12 12\nspace: left-posterior-superior\n"
    b"space directions: (2,0,0) (1,1.7320508,0) (0,0,2)\nencoding: raw\n\n" + raw)
open(out + "/sheared.mha", "wb").write(
    b"ObjectType = Image\nNDims = 3\nDimSize = 12 12 12\nElementType = MET_UCHAR\n"
    b"ElementSpacing = 2 2 2\nTransformMatrix = 1 0 0 0.5 0.8660254 0 0 0 1\n"
    b"ElementDataFile = LOCAL\n" + raw)
# NaN/Inf in header matrices (ITK's NIfTI path used to abort inside VNL on these).
import struct
b = bytearray(open(out + "/twin1.nii", "rb").read())
b[292:296] = struct.pack("<f", float("nan"))  # srow_x[3]
open(out + "/nan_sform.nii", "wb").write(b)
b = bytearray(open(out + "/twin1.nii", "rb").read())
b[256:260] = struct.pack("<f", float("inf"))  # quatern_b
b[254:256] = struct.pack("<h", 0)  # sform_code 0: the qform places it
open(out + "/inf_quatern.nii", "wb").write(b)
open(out + "/nan.nrrd", "wb").write(
    b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 12 12 12\nspace: left-posterior-superior\n"
    b"space directions: (2,0,0) (0,nan,0) (0,0,2)\nencoding: raw\n\n" + raw)
open(out + "/nan.mha", "wb").write(
    b"ObjectType = Image\nNDims = 3\nDimSize = 12 12 12\nElementType = MET_UCHAR\n"
    b"TransformMatrix = 1 0 0 0 1 0 0 0 nan\nElementDataFile = LOCAL\n" + raw)
)";

// Prints the bounding box of a mesh's points: xmin xmax ymin ymax zmin zmax.
constexpr const char* kBox = R"(
import sys, meshio
p = meshio.read(sys.argv[1]).points
print(" ".join("%.6f %.6f" % (p[:, a].min(), p[:, a].max()) for a in range(3)))
)";

// Exit 0 when two meshes have the same cells and points within 1e-5 mm (NIfTI-1 stores
// its transforms in float32, NIfTI-2 in float64).
constexpr const char* kSame = R"(
import sys, numpy as np, meshio
a, b = meshio.read(sys.argv[1]), meshio.read(sys.argv[2])
ok = a.points.shape == b.points.shape and np.allclose(a.points, b.points, atol=1e-5, rtol=0)
ok = ok and len(a.cells) == len(b.cells) and all(
    x.type == y.type and np.array_equal(x.data, y.data) for x, y in zip(a.cells, b.cells))
d = np.abs(a.points - b.points).max() if a.points.shape == b.points.shape else -1
print(len(a.points), "points; max difference", d, "mm;", "same" if ok else "DIFFERENT")
sys.exit(0 if ok else 1)
)";

class ImageFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testutil::run_process({"/usr/bin/python3", "-c", "import nibabel, meshio"}).exit_code !=
        0) {
      GTEST_SKIP() << "python3-nibabel / python3-meshio missing";
    }
    std::ofstream(dir_.file("make.py")) << kMakeImages;
    std::ofstream(dir_.file("box.py")) << kBox;
    std::ofstream(dir_.file("same.py")) << kSame;
    auto r = testutil::run_process({"/usr/bin/python3", dir_.file("make.py"), dir_.path()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  testutil::ProcessResult cli(std::vector<std::string> args) {
    args.insert(args.begin(), VOXMESH_CLI);
    return testutil::run_process(args);
  }
  std::string box(const std::string& mesh) {
    auto r = testutil::run_process({"/usr/bin/python3", dir_.file("box.py"), mesh});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out;
  }
  std::string f(const std::string& name) const { return dir_.file(name); }
  testutil::TempDir dir_;
};

TEST_F(ImageFrames, MeshLandsWhereNibabelPlacesTheImage) {
  // nibabel's affine is the sform: label 1 spans voxels 3..8, faces at 2.5 and 8.5, so
  // RAS x in [55, 67], y and z in [5, 17]; LPS negates x and y.
  auto r = cli({"mesh", f("qs.nii.gz"), "-o", f("s.vtu"), "--json", f("s.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(box(f("s.vtu")), "-67.000000 -55.000000 -17.000000 -5.000000 5.000000 17.000000\n");
  EXPECT_NE(r.out.find("image placed by its sform"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("voxmesh: warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("disagree by up to 50 mm and 0 degrees"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(f("s.json")))["image_placed_by"], "sform");

  // --frame qform: where the qform (and voxmesh before) put it, 50 mm away.
  r = cli({"mesh", f("qs.nii.gz"), "-o", f("q.vtu"), "--frame", "qform"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(box(f("q.vtu")), "-17.000000 -5.000000 -17.000000 -5.000000 5.000000 17.000000\n");
  EXPECT_NE(r.out.find("image placed by its qform"), std::string::npos) << r.out;

  // info says the same; check --image follows --frame (centroids in their voxels only in
  // the frame the mesh was made in).
  r = cli({"info", f("qs.nii.gz"), "--json", f("info.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("placed by  sform"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("origin     -50 0 0 mm"), std::string::npos) << r.out;
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(f("info.json")))["placed_by"], "sform");
  r = cli({"check", f("s.vtu"), "--image", f("qs.nii.gz"), "--centroids"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  r = cli({"check", f("s.vtu"), "--image", f("qs.nii.gz"), "--frame", "qform", "--centroids"});
  EXPECT_EQ(r.exit_code, 4) << r.out << r.err;
  r = cli({"check", f("q.vtu"), "--image", f("qs.nii.gz"), "--frame", "qform", "--centroids"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
}

TEST_F(ImageFrames, Nifti2MeshesLikeItsNifti1Twin) {
  for (const char* name : {"twin1", "twin2"}) {
    auto r = cli({"mesh", f(std::string(name) + ".nii"), "-o", f(std::string(name) + ".vtu")});
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_EQ(r.err, "") << name;  // sform = qform: no warning
  }
  auto same =
      testutil::run_process({"/usr/bin/python3", f("same.py"), f("twin1.vtu"), f("twin2.vtu")});
  EXPECT_EQ(same.exit_code, 0) << same.out << same.err;
  auto r = cli({"check", f("twin2.vtu"), "--image", f("twin2.nii"), "--centroids"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
}

TEST_F(ImageFrames, ShearedGridsAreRefusedByInfoMeshAndCheck) {
  ASSERT_EQ(cli({"mesh", f("twin1.nii"), "-o", f("m.vtu")}).exit_code, 0);
  for (const char* name : {"sheared.nii.gz", "sheared.nrrd", "sheared.mha"}) {
    const std::vector<std::vector<std::string>> runs = {{"info", f(name)},
                                                        {"mesh", f(name), "-o", f("out.vtu")},
                                                        {"check", f("m.vtu"), "--image", f(name)}};
    for (const auto& args : runs) {
      auto r = cli(args);
      EXPECT_EQ(r.exit_code, 3) << name << " " << args[0] << ": " << r.err;
      EXPECT_EQ(r.err.rfind("voxmesh: error: ", 0), 0u) << r.err;
      EXPECT_NE(r.err.find("sheared: image axes 0 and 1 are 60"), std::string::npos) << r.err;
      EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
    }
    std::ifstream out(f("out.vtu"));
    EXPECT_FALSE(out.good()) << "no output for " << name;
  }
  // The sheared NIfTI's qform is orthogonal: --frame qform meshes it.
  auto r = cli({"mesh", f("sheared.nii.gz"), "-o", f("q.vtu"), "--frame", "qform"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST_F(ImageFrames, NonFiniteHeaderMatricesGiveOneErrorLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"nan_sform.nii", "srow_x[3] is nan"},
      {"inf_quatern.nii", "quatern_b is inf"},
      {"nan.nrrd", "\"space directions\" holds nan"},
      {"nan.mha", "\"TransformMatrix\" holds nan"}};
  for (const auto& [name, message] : cases) {
    for (const char* cmd : {"info", "mesh"}) {
      std::vector<std::string> args = {cmd, f(name)};
      if (std::string(cmd) == "mesh") args.insert(args.end(), {"-o", f("out.vtu")});
      auto r = cli(args);
      EXPECT_EQ(r.exit_code, 3) << name << " " << cmd << ": " << r.err;
      EXPECT_EQ(r.err.rfind("voxmesh: error: ", 0), 0u) << r.err;
      EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
      EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
    }
  }
  EXPECT_FALSE(std::ifstream(f("out.vtu")).good());
}

}  // namespace
}  // namespace voxmesh
