// Real segmentations made by others (shared/data/real): the invariants hold on them too.
// Skipped cleanly where shared/ is absent.
#include <gtest/gtest.h>

#include <cmath>

#include "util/components.h"
#include "util/process.h"
#include "util/synthetic.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"

namespace voxmesh {
namespace {

using voxel::ElementType;

const char* kImages[] = {
    "head/colin27_mcx_labels.nii.gz",      "head/colin27_fieldtrip_3layer.nii.gz",
    "head/usc19.5_mcx_labels.nii.gz",      "head/ants40-44_brain2mesh_argmax_labels.nii.gz",
    "knee/pymskt_right_knee_labels.nrrd",  "knee/oai_9001104_bone_cartilage.nii.gz",
    "other/digimouse_0.8mm_labels.nii.gz",
};

pipeline::VoxelMeshOptions options(ElementType t, int e_min, double shift = 0) {
  pipeline::VoxelMeshOptions o;
  o.element = t;
  o.bricks.e_min = e_min;
  o.shift.surface_factor = o.shift.interface_factor = shift;
  return o;
}

void expect_faithful(const mesh::Mesh& mesh, const image::LabelImage& image, bool exact) {
  const auto conformity = validate::check_conformity(mesh);
  for (const auto& p : conformity.problems()) ADD_FAILURE() << p;
  if (!exact) return;
  for (const auto& [label, v] : validate::compare_label_volumes(mesh, image)) {
    EXPECT_NEAR(v.mesh, v.image, 1e-9 * v.image) << "label " << label;
  }
  const auto c = validate::check_centroid_labels(mesh, image);
  EXPECT_TRUE(c.ok()) << c.wrong_label << " wrong label, " << c.outside_image << " outside";
}

class RealImage : public testing::TestWithParam<const char*> {};

TEST_P(RealImage, HexAtFullResolution) {
  const std::string path = testutil::shared_real(GetParam());
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image) << image.status().message();
  auto r = pipeline::mesh_label_image(*image, options(ElementType::kHex, 1));
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->report.finish.quality.all_valid());
  EXPECT_GT(r->report.finish.quality.total.min_scaled_jacobian_corner, 0.999);
  expect_faithful(r->mesh, *image, true);
}

TEST_P(RealImage, ShiftedTetsAtEmin2) {
  const std::string path = testutil::shared_real(GetParam());
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image);
  for (ElementType t : {ElementType::kTet5, ElementType::kTet6}) {
    auto r = pipeline::mesh_label_image(*image, options(t, 2, 0.3));
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_TRUE(r->report.finish.quality.all_valid());
    expect_faithful(r->mesh, *image, false);
  }
}

// Graded meshes (e_max = 8 e_min) at full resolution: conforming, valid, exact volumes,
// within the transition bound (isotropic images whose size e_min divides), and fewer
// elements than the isotropic tet5 mesh.
TEST_P(RealImage, GradedTetAndHybridAtFullResolution) {
  const std::string path = testutil::shared_real(GetParam());
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image);
  auto flat = pipeline::mesh_label_image(*image, options(ElementType::kTet5, 1));
  ASSERT_TRUE(flat);
  for (ElementType t : {ElementType::kTet6, ElementType::kHex}) {
    pipeline::VoxelMeshOptions o = options(t, 1);
    o.octree.max_level = 3;
    auto r = pipeline::mesh_label_image(*image, o);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_TRUE(r->report.finish.quality.all_valid());
    EXPECT_LT(r->mesh.num_cells(), flat->mesh.num_cells());
    const auto& sp = image->geometry().spacing();
    if (sp.maxCoeff() == sp.minCoeff() && r->report.finish.quality.total.tets > 0) {
      EXPECT_GE(r->report.finish.quality.total.min_dihedral_deg, 30 - 1e-9);
    }
    expect_faithful(r->mesh, *image, true);
  }
}

INSTANTIATE_TEST_SUITE_P(Shared, RealImage, testing::ValuesIn(kImages),
                         [](const testing::TestParamInfo<const char*>& i) {
                           std::string n = i.param;
                           n = n.substr(n.find('/') + 1);
                           n = n.substr(0, n.find('.'));
                           for (auto& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

// The oblique, mirrored knee: every element type at full resolution, exact volumes and
// centroids back in their own voxels. (The shared referee on the hex mesh took 160 s of
// CI; it is run by hand and reported in notes; the CLI suite runs it on oblique and
// mirrored frames.) One test per element type, so that CTest runs them side by side.
class RealKnee : public testing::TestWithParam<ElementType> {};

TEST_P(RealKnee, ElementTypeAndVolumes) {
  const std::string path = testutil::shared_real("knee/pymskt_right_knee_labels.nrrd");
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image);
  EXPECT_TRUE(image->geometry().is_mirrored() || !image->geometry().direction().isIdentity());
  const ElementType t = GetParam();
  auto r = pipeline::mesh_label_image(*image, options(t, 1));
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->report.finish.quality.all_valid());
  expect_faithful(r->mesh, *image, true);
}

INSTANTIATE_TEST_SUITE_P(EveryType, RealKnee,
                         testing::Values(ElementType::kHex, ElementType::kTet5, ElementType::kTet6),
                         [](const testing::TestParamInfo<ElementType>& i) {
                           return std::string(voxel::element_type_name(i.param));
                         });

TEST(RealHead, RefereeOnShiftedTets) {
  const std::string path = testutil::shared_real("head/colin27_mcx_labels.nii.gz");
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck unavailable";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image);
  testutil::TempDir dir;
  auto r = pipeline::mesh_label_image(*image, options(ElementType::kTet5, 2, 0.3));
  ASSERT_TRUE(r);
  const std::string out = dir.file("colin_tet5.msh");
  ASSERT_TRUE(io::write_mesh(r->mesh, out).is_ok());
  auto mc = testutil::run_meshcheck(out);
  EXPECT_EQ(mc.exit_code, 0) << mc.out << mc.err;
}

// Marching tetrahedra with the default sliver repair (relocation, flips, collapses) on
// the 21-organ mouse (its smallest organ 696 voxels): every connected component of every
// organ is in the mesh, the mesh conforms, every tet is positive, and the repair leaves
// fewer than 1 % of the tets below 10 degrees that marching made (measured: 9,741 -> 5).
TEST(RealMarching, MouseKeepsEveryOrganWithSliverRepair) {
  const std::string path = testutil::shared_real("other/digimouse_0.8mm_labels.nii.gz");
  if (path.empty()) GTEST_SKIP() << "shared data absent";
  auto image = io::read_label_image(path);
  ASSERT_TRUE(image);
  pipeline::VoxelMeshOptions o;
  o.element = ElementType::kTet6;
  o.marching = pipeline::MarchingSettings{};
  o.sliver_repair = boundary::SliverRepairOptions{};
  auto r = pipeline::mesh_label_image(*image, o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->report.finish.quality.all_valid());
  const auto conformity = validate::check_conformity(r->mesh);
  for (const auto& p : conformity.problems()) ADD_FAILURE() << p;
  EXPECT_EQ(testutil::lost_components(r->mesh, *image), 0);
  EXPECT_EQ(validate::compare_label_volumes(r->mesh, *image).size(), 21u);
  ASSERT_TRUE(r->report.sliver_repair);
  const auto& sr = *r->report.sliver_repair;
  EXPECT_GT(sr.bad_before, 1000);
  EXPECT_LT(sr.bad_after * 100, sr.bad_before);
  EXPECT_GT(sr.flips_2_3 + sr.edge_removals, 0);
  EXPECT_GT(sr.collapses, 0);
  EXPECT_GT(sr.min_dihedral_after_deg, sr.min_dihedral_before_deg);
}

}  // namespace
}  // namespace voxmesh
