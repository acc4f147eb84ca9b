// The coordinate convention checked by readers we did not write: nibabel reads the
// image's NIfTI affine (RAS), meshio reads our mesh, and every element centroid must fall
// in a voxel of its own label. Real oblique knee NIfTI (qform) from shared/.
#include <gtest/gtest.h>

#include <fstream>

#include "util/process.h"
#include "util/synthetic.h"

namespace voxmesh {
namespace {

constexpr const char* kScript = R"(
import sys, numpy as np, nibabel, meshio
image, mesh, convention = sys.argv[1], sys.argv[2], sys.argv[3]
img = nibabel.load(image)
data = np.asarray(img.dataobj)
m = meshio.read(mesh)
pts = m.points.astype(np.float64)
if convention == "LPS":  # our default frame: x and y negated against NIfTI's RAS
    pts = pts * np.array([-1.0, -1.0, 1.0])
inv = np.linalg.inv(img.affine)
bad = total = 0
for block, labels in zip(m.cells, m.cell_data["label"]):
    c = pts[block.data].mean(axis=1)
    ijk = np.rint(c @ inv[:3, :3].T + inv[:3, 3]).astype(np.int64)
    inside = ((ijk >= 0) & (ijk < np.array(data.shape[:3]))).all(axis=1)
    got = np.zeros(len(ijk), dtype=np.int64)
    got[inside] = data[ijk[inside, 0], ijk[inside, 1], ijk[inside, 2]]
    bad += int((~inside).sum() + (got[inside] != labels[inside]).sum())
    total += len(ijk)
print(f"{total} cells, {bad} outside their label's voxel")
sys.exit(0 if bad == 0 and total > 0 else 1)
)";

TEST(Coordinates, CentroidsLandInTheirVoxelsPerNibabel) {
  const std::string image = testutil::shared_real("knee/oai_9001104_bone_cartilage.nii.gz");
  if (image.empty()) GTEST_SKIP() << "shared data absent";
  if (testutil::run_process({"/usr/bin/python3", "-c", "import nibabel, meshio"}).exit_code != 0) {
    GTEST_SKIP() << "python3-nibabel / python3-meshio missing";
  }
  testutil::TempDir dir;
  std::ofstream(dir.file("check.py")) << kScript;
  for (const char* convention : {"LPS", "RAS"}) {
    for (const char* element : {"hex", "tet5"}) {
      const std::string out = dir.file(std::string(convention) + element + ".vtu");
      // Patella and its cartilage: small, and on an oblique, mirrored frame.
      std::vector<std::string> args = {VOXMESH_CLI, "mesh", image,       "-o",   out,
                                       "--labels",  "5,6",  "--element", element};
      if (std::string(convention) == "RAS") args.push_back("--ras");
      auto r = testutil::run_process(args);
      ASSERT_EQ(r.exit_code, 0) << r.err;
      auto c =
          testutil::run_process({"/usr/bin/python3", dir.file("check.py"), image, out, convention});
      EXPECT_EQ(c.exit_code, 0) << convention << " " << element << ": " << c.out << c.err;
    }
  }
}

}  // namespace
}  // namespace voxmesh
