#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "registration_test_support.h"
#include "voxmesh/fit/registration.h"
#include "voxmesh/fit/registration_images.h"
#include "voxmesh/image/trilinear.h"

namespace voxmesh::fit {
namespace {

using regtest::blob;

const Eigen::AlignedBox3d kRegBlobBox(Eigen::Vector3d(-15, -10, -7), Eigen::Vector3d(15, 10, 9));

image::LabelImage reg_template_image() {
  return regtest::rasterise(
      blob, regtest::grid(Eigen::Vector3d(-17, -12, -9), Eigen::Vector3d(17, 12, 11), 1.0),
      Label(3));
}

// The patient: the blob moved by `forward` (inverse given), on an identity grid of spacing h
// covering forward(box) + 4 mm.
image::LabelImage reg_patient(const regtest::MapFn& inverse, const Eigen::AlignedBox3d& box,
                              double h = 1.0) {
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(4);
  return regtest::rasterise([&](const Eigen::Vector3d& q) { return blob(inverse(q)); },
                            regtest::grid(box.min() - pad, box.max() + pad, h), Label(7));
}

Eigen::AlignedBox3d reg_mapped_box(const regtest::MapFn& forward) {
  Eigen::AlignedBox3d out;
  for (int c = 0; c < 8; ++c)
    out.extend(forward(kRegBlobBox.corner(Eigen::AlignedBox3d::CornerType(c))));
  return out;
}

struct RegRigidCase {
  Eigen::Matrix3d r =
      Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Vector3d t = Eigen::Vector3d(5, -3, 2);
  Eigen::Vector3d forward(const Eigen::Vector3d& x) const { return r * x + t; }
  Eigen::Vector3d inverse(const Eigen::Vector3d& q) const { return r.transpose() * (q - t); }
};

Result<RegistrationResult> reg_run(const image::LabelImage& patient,
                                   const RegistrationOptions& options) {
  auto images = make_registration_images(reg_template_image(), 3, kRegBlobBox, patient, 7);
  if (!images) return images.status();
  return register_template(*images, options);
}

TEST(Registration, ImagesCoverNodesAndKeepTheSurfaceAtZero) {
  const image::LabelImage tmpl = reg_template_image();
  const Eigen::AlignedBox3d nodes(Eigen::Vector3d(-30, -10, -7), Eigen::Vector3d(15, 10, 9));
  auto images = make_registration_images(tmpl, 3, nodes, tmpl, 3);
  ASSERT_TRUE(images) << images.status().message();
  EXPECT_DOUBLE_EQ(images->spacing_mm, 1.0);
  EXPECT_GT(images->template_voxels, 0);
  EXPECT_EQ(images->template_voxels, images->patient_voxels);
  const image::ImageGeometry& g = images->fixed.geometry();
  EXPECT_TRUE(g.direction().isIdentity());
  // Every node corner + padding inside the fixed grid.
  const Eigen::Vector3d lo = g.index_to_physical(Eigen::Vector3d::Zero());
  EXPECT_LE(lo[0], -30 - 10 + 1e-9);
  // The zero level of the resampled map lies on the blob's surface (+-0.5 voxel).
  const image::TrilinearField fixed(images->fixed);
  for (const Eigen::Vector3d& p : regtest::blob_surface_points()) {
    EXPECT_NEAR(fixed.value(p), 0.0, 0.6) << p.transpose();
  }
  EXPECT_LT(fixed.value(Eigen::Vector3d::Zero()), -5);
}

TEST(Registration, RecoversAKnownRigidTransform) {
  const RegRigidCase c;
  const auto fwd = [&](const Eigen::Vector3d& x) { return c.forward(x); };
  const auto inv = [&](const Eigen::Vector3d& q) { return c.inverse(q); };
  RegistrationOptions options;
  options.bspline = false;
  auto result = reg_run(reg_patient(inv, reg_mapped_box(fwd)), options);
  ASSERT_TRUE(result) << result.status().message();
  double worst = 0;
  for (const Eigen::Vector3d& p : regtest::blob_surface_points()) {
    worst = std::max(worst, (result->transform->map(p) - c.forward(p)).norm());
  }
  for (const RegistrationStage& s : result->stages) {
    std::printf("  %-10s metric %.4f -> %.4f  dice %.4f  it %d  %.2f s\n", s.name.c_str(),
                s.metric_before, s.metric_after, s.dice_after, s.iterations, s.seconds);
  }
  std::printf("  rigid: worst surface error %.3f mm\n", worst);
  EXPECT_LT(worst, 0.5);  // half a voxel
  EXPECT_GT(result->stages.back().dice_after, 0.97);
  ASSERT_EQ(result->stages.size(), 4u);
  EXPECT_EQ(result->stages[0].name, "init");
  EXPECT_EQ(result->stages[3].name, "affine");
  const nlohmann::json j = result->to_json();
  EXPECT_EQ(j["stages"].size(), 4u);
  EXPECT_FALSE(j["bspline"].get<bool>());
}

// A smooth warp, |grad d| <= 0.25: the patient is blob(W^-1(q)).
Eigen::Vector3d reg_warp(const Eigen::Vector3d& x) {
  return Eigen::Vector3d(2.0 * std::sin(x[1] / 10), 1.5 * std::cos(x[0] / 12),
                         1.5 * std::sin(x[0] / 10) * std::cos(x[1] / 15));
}

TEST(Registration, RecoversAKnownSmoothNonlinearTransform) {
  const auto fwd = [](const Eigen::Vector3d& x) -> Eigen::Vector3d { return x + reg_warp(x); };
  const auto inv = [](const Eigen::Vector3d& q) { return regtest::invert_warp(reg_warp, q); };
  const image::LabelImage patient = reg_patient(inv, reg_mapped_box(fwd));
  RegistrationOptions options;
  options.bspline_grid_mm = 15;
  auto result = reg_run(patient, options);
  ASSERT_TRUE(result) << result.status().message();
  for (const RegistrationStage& s : result->stages) {
    std::printf("  %-10s metric %.4f -> %.4f  dice %.4f  it %d  %.2f s  %s\n", s.name.c_str(),
                s.metric_before, s.metric_after, s.dice_after, s.iterations, s.seconds,
                s.stop.c_str());
  }
  auto images = make_registration_images(reg_template_image(), 3, kRegBlobBox, patient, 7);
  ASSERT_TRUE(images);
  const image::TrilinearField moving(images->moving);
  double sum = 0, worst = 0, sum_surface = 0, worst_surface = 0, sum_affine = 0;
  const std::vector<Eigen::Vector3d> points = regtest::blob_surface_points();
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d y = result->transform->map(p);
    const double e = (y - fwd(p)).norm();
    sum += e;
    worst = std::max(worst, e);
    const double d = std::abs(moving.value(y));
    sum_surface += d;
    worst_surface = std::max(worst_surface, d);
    const Eigen::Vector3d ya =
        result->transform->linear_matrix() * p + result->transform->linear_offset();
    sum_affine += (ya - fwd(p)).norm();
  }
  const double n = double(points.size());
  std::printf(
      "  warp: error to truth mean %.3f max %.3f (affine only: mean %.3f); |d_patient| "
      "mean %.3f max %.3f mm\n",
      sum / n, worst, sum_affine / n, sum_surface / n, worst_surface);
  EXPECT_TRUE(result->transform->has_bspline());
  // On the surface (the distance maps constrain the normal direction; the tangential part
  // of the warp is only seen through the shape's curvature): within half a voxel everywhere.
  EXPECT_LT(sum_surface / n, 0.15);
  EXPECT_LT(worst_surface, 0.4);
  // Against the true map, better than the affine and within about a voxel.
  EXPECT_LT(sum / n, 0.85 * sum_affine / n);
  EXPECT_LT(worst, 1.5);
  EXPECT_GT(result->stages.back().dice_after, result->stages[3].dice_after);
}

TEST(Registration, MapsTemplateLandmarksOntoThePatientNotBack) {
  // x -> 1.15 x + (9, 0, 0): its inverse sends the landmark somewhere clearly else.
  const auto fwd = [](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    return 1.15 * x + Eigen::Vector3d(9, 0, 0);
  };
  const auto inv = [](const Eigen::Vector3d& q) -> Eigen::Vector3d {
    return (q - Eigen::Vector3d(9, 0, 0)) / 1.15;
  };
  RegistrationOptions options;
  options.bspline = false;
  auto result = reg_run(reg_patient(inv, reg_mapped_box(fwd)), options);
  ASSERT_TRUE(result) << result.status().message();
  const Eigen::Vector3d l = regtest::blob_landmark();
  const Eigen::Vector3d y = result->point_map()(l);
  EXPECT_LT((y - fwd(l)).norm(), 0.5) << y.transpose() << " vs " << fwd(l).transpose();
  EXPECT_GT((y - inv(l)).norm(), 10.0);
}

// The rigid case's patient, voxelised on a grid with direction `d` and spacing h, centred on
// forward(0).
image::LabelImage reg_framed_patient(const Eigen::Matrix3d& d, double h) {
  const RegRigidCase c;
  const std::array<std::int64_t, 3> n{48, 48, 48};
  const Eigen::Vector3d centre = c.forward(Eigen::Vector3d::Zero());
  const Eigen::Vector3d origin = centre - d * Eigen::Vector3d::Constant(h * 47 / 2.0);
  const image::ImageGeometry g =
      *image::ImageGeometry::create(n, Eigen::Vector3d::Constant(h), origin, d);
  return regtest::rasterise([&](const Eigen::Vector3d& q) { return blob(c.inverse(q)); }, g,
                            Label(7));
}

TEST(Registration, ObliqueAndMirroredFramesGiveTheSameMap) {
  RegistrationOptions options;
  options.bspline_grid_mm = 20;
  options.bspline_iterations = 15;
  auto identity = reg_run(reg_framed_patient(Eigen::Matrix3d::Identity(), 1.0), options);
  ASSERT_TRUE(identity) << identity.status().message();
  // Same physical voxels, x axis reversed (det -1).
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  auto mirrored = reg_run(reg_framed_patient(mirror, 1.0), options);
  ASSERT_TRUE(mirrored) << mirrored.status().message();
  const Eigen::Matrix3d oblique =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  auto rotated = reg_run(reg_framed_patient(oblique, 1.0), options);
  ASSERT_TRUE(rotated) << rotated.status().message();
  double worst_mirror = 0, worst_oblique = 0, worst_truth = 0;
  const RegRigidCase c;
  for (const Eigen::Vector3d& p : regtest::blob_surface_points()) {
    const Eigen::Vector3d y = identity->transform->map(p);
    worst_mirror = std::max(worst_mirror, (mirrored->transform->map(p) - y).norm());
    worst_oblique = std::max(worst_oblique, (rotated->transform->map(p) - y).norm());
    worst_truth = std::max(worst_truth, (rotated->transform->map(p) - c.forward(p)).norm());
  }
  std::printf("  frames: mirrored %.4f oblique %.4f mm from identity; oblique from truth %.3f\n",
              worst_mirror, worst_oblique, worst_truth);
  // Mirrored: the same physical voxels, so the same map. Oblique: another voxelisation of
  // the same solid (1 mm voxels), so each fit carries its own sub-voxel error (measured
  // 0.42-0.52 mm apart, both within 0.4 mm of the truth).
  EXPECT_LT(worst_mirror, 0.05);
  EXPECT_LT(worst_oblique, 0.75);
  EXPECT_LT(worst_truth, 0.75);
}

TEST(Registration, ErrorsAreClear) {
  const image::LabelImage tmpl = reg_template_image();
  // Empty labels.
  auto e1 = make_registration_images(tmpl, 4, kRegBlobBox, tmpl, 3);
  ASSERT_FALSE(e1);
  EXPECT_EQ(e1.status().code(), ErrorCode::kEmptyLabels);
  EXPECT_NE(e1.status().message().find("template label 4"), std::string::npos);
  auto e2 = make_registration_images(tmpl, 3, kRegBlobBox, tmpl, 9);
  ASSERT_FALSE(e2);
  EXPECT_EQ(e2.status().code(), ErrorCode::kEmptyLabels);
  EXPECT_NE(e2.status().message().find("patient label 9"), std::string::npos);
  // Bad options.
  RegistrationImageOptions io;
  io.padding_mm = -1;
  EXPECT_EQ(make_registration_images(tmpl, 3, kRegBlobBox, tmpl, 3, io).status().code(),
            ErrorCode::kInvalidArgument);
  io = {};
  io.spacing_mm = 0.01;
  EXPECT_EQ(io.validate().code(), ErrorCode::kInvalidArgument);
  io = {};
  io.max_voxels = 1000;
  EXPECT_EQ(make_registration_images(tmpl, 3, kRegBlobBox, tmpl, 3, io).status().code(),
            ErrorCode::kTooLarge);
  RegistrationOptions ro;
  ro.linear_smoothing_mm = {1.0};
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  ro = {};
  ro.sampling = 0;
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  ro = {};
  ro.min_initial_dice = 2;
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  ro = {};
  ro.rigid_candidates = 0;
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  ro = {};
  ro.centres = ro.principal_axes = false;  // no start left
  EXPECT_NE(ro.validate().message().find("no start"), std::string::npos);
  ro = {};
  ro.candidates.push_back({"mirror", Eigen::Vector3d(-1, 1, 1).asDiagonal(), {}});
  EXPECT_NE(ro.validate().message().find("positive determinant"), std::string::npos);
  ro = {};
  ro.ignore.push_back({Eigen::Vector3d::Zero(), 0});
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  ro = {};
  ro.max_volume_ratio = 1;
  EXPECT_EQ(ro.validate().code(), ErrorCode::kInvalidArgument);
  // A patient 1/8 the template's size: refused for its size, and with that check relaxed
  // for no overlap after initialisation (Dice of the centred masks ~ 2 / 513).
  const auto small = [](const Eigen::Vector3d& q) -> Eigen::Vector3d { return q * 8.0; };
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-2, -2, -1), Eigen::Vector3d(2, 2, 2));
  auto images = make_registration_images(tmpl, 3, kRegBlobBox, reg_patient(small, box, 0.5), 7);
  ASSERT_TRUE(images) << images.status().message();
  auto sized = register_template(*images);
  ASSERT_FALSE(sized);
  EXPECT_NE(sized.status().message().find("differ too much in size"), std::string::npos)
      << sized.status().message();
  ro = {};
  ro.max_volume_ratio = 1e4;
  auto r = register_template(*images, ro);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("do not overlap after initialisation"), std::string::npos)
      << r.status().message();
}

// The caller's start is scored with the others, and the start kept is named.
TEST(Registration, CallersCandidateIsTriedAndNamed) {
  const image::LabelImage tmpl = reg_template_image();
  // The patient: the blob turned by 100 degrees about z and moved, so that neither the
  // centres (no rotation) nor every principal-axes sign is right.
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(100 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d shift(3, -2, 1);
  const auto inverse = [&](const Eigen::Vector3d& q) -> Eigen::Vector3d {
    return rot.transpose() * (q - shift);
  };
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-25, -25, -12), Eigen::Vector3d(25, 25, 14));
  auto images = make_registration_images(tmpl, 3, kRegBlobBox, reg_patient(inverse, box, 0.5), 7);
  ASSERT_TRUE(images) << images.status().message();
  RegistrationOptions ro;
  ro.bspline = false;
  ro.centres = ro.principal_axes = false;
  ro.candidates.push_back({"the truth", rot, shift});
  auto r = register_template(*images, ro);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->initial_candidate, "the truth");
  EXPECT_NE(r->stages[0].stop.find("the truth"), std::string::npos);
  EXPECT_GT(r->stages.back().dice_after, 0.95);
  const Eigen::Vector3d x(5, 3, 2);
  EXPECT_LT((r->transform->map(x) - (rot * x + shift)).norm(), 0.5);
}

}  // namespace
}  // namespace voxmesh::fit
