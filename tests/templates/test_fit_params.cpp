// fit_params: the trilinear lookup's derivative, the distance map's zero level, recovery
// of known meniscus parameters from a voxelised meniscus, and the real pymskt menisci.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "util/synthetic.h"
#include "voxmesh/image/trilinear.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/itk/distance_map.h"
#include "voxmesh/templates/fit_params.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::templates {
namespace {

using image::TrilinearField;
using itk_bridge::signed_distance_map;

using Vec3 = Eigen::Vector3d;

image::ImageGeometry oblique_geometry(std::array<std::int64_t, 3> size, Vec3 spacing) {
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  return image::ImageGeometry::create(size, spacing, Vec3(-5, 3, 2), rotation).value();
}

TEST(Trilinear, JetDerivativeMatchesFiniteDifferences) {
  image::ScalarImage img(oblique_geometry({9, 8, 7}, Vec3(0.7, 0.5, 1.1)));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(-3, 3);
  for (std::int64_t q = 0; q < img.num_voxels(); ++q) img.data()[q] = value(rng);
  const TrilinearField field(img);
  std::uniform_real_distribution<double> index(0.3, 5.7);
  using Jet = ceres::Jet<double, 3>;
  for (int trial = 0; trial < 50; ++trial) {
    Vec3 c(index(rng), index(rng), index(rng));
    // Keep away from cell faces, where the trilinear gradient jumps.
    for (int a = 0; a < 3; ++a) {
      if (std::abs(c[a] - std::round(c[a])) < 0.05) c[a] += 0.1;
    }
    const Vec3 x = img.geometry().index_to_physical(c);
    const Jet xj[3] = {Jet(x[0], 0), Jet(x[1], 1), Jet(x[2], 2)};
    const Jet v = field(xj);
    EXPECT_NEAR(v.a, field.value(x), 1e-12);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
      Vec3 lo = x, hi = x;
      lo[a] -= h;
      hi[a] += h;
      const double fd = (field.value(hi) - field.value(lo)) / (2 * h);
      EXPECT_NEAR(v.v[a], fd, 1e-5) << "trial " << trial << " axis " << a;
    }
  }
}

TEST(Trilinear, ReproducesLinearFieldsAndClampsAtTheBorder) {
  image::ScalarImage img(oblique_geometry({6, 7, 5}, Vec3(1.0, 0.8, 1.3)));
  const Vec3 g(0.3, -0.7, 0.2);
  for (std::int64_t k = 0; k < 5; ++k) {
    for (std::int64_t j = 0; j < 7; ++j) {
      for (std::int64_t i = 0; i < 6; ++i) {
        img.at(i, j, k) = static_cast<float>(g.dot(img.geometry().index_to_physical(
            Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)))));
      }
    }
  }
  const TrilinearField field(img);
  using Jet = ceres::Jet<double, 3>;
  const Vec3 x = img.geometry().index_to_physical(Vec3(2.3, 4.6, 1.2));
  const Jet xj[3] = {Jet(x[0], 0), Jet(x[1], 1), Jet(x[2], 2)};
  const Jet v = field(xj);
  EXPECT_NEAR(v.a, g.dot(x), 1e-5);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.v[a], g[a], 1e-5);
  // Outside: the value of the nearest grid point, no derivative along the clamped axis.
  const Vec3 out = img.geometry().index_to_physical(Vec3(-3.0, 4.6, 1.2));
  const Vec3 edge = img.geometry().index_to_physical(Vec3(0.0, 4.6, 1.2));
  EXPECT_NEAR(field.value(out), g.dot(edge), 1e-5);
}

TEST(DistanceMap, ZeroAtTheVoxelFacesNegativeInside) {
  auto geometry = oblique_geometry({30, 30, 20}, Vec3(0.5, 0.5, 0.8));
  image::LabelImage seg(geometry);
  for (std::int64_t k = 5; k <= 12; ++k) {
    for (std::int64_t j = 8; j <= 20; ++j) {
      for (std::int64_t i = 10; i <= 17; ++i) seg.at(i, j, k) = 4;
    }
  }
  auto sdf = signed_distance_map(seg, 4);
  ASSERT_TRUE(sdf) << sdf.status().message();
  const TrilinearField field(sdf.value());
  // The face at i = 17.5, mid-face in j and k, and half a voxel on either side.
  const auto at = [&](double i) {
    return field.value(seg.geometry().index_to_physical(Vec3(i, 14, 8.5)));
  };
  EXPECT_NEAR(at(17.5), 0.0, 1e-5);
  EXPECT_NEAR(at(17.0), -0.25, 1e-5);
  EXPECT_NEAR(at(18.0), 0.25, 1e-5);
  EXPECT_NEAR(at(20.5), 1.5, 1e-5);
  EXPECT_LT(at(14.0), -1.5);
  EXPECT_EQ(signed_distance_map(seg, 5).status().code(), ErrorCode::kEmptyLabels);
}

// The meniscus voxelised by part A's voxelise (voxel centre inside, axis-aligned grid with
// a 2 mm margin), labelled `label`.
image::LabelImage voxelise_meniscus(const MeniscusParams& m, double voxel, Label label) {
  Template t;
  t.name = "truth";
  t.label = label;
  t.params = m;
  VoxeliseOptions options;
  options.voxel_mm = voxel;
  options.margin_mm = 2.0;
  auto v = voxelise({t}, options);
  EXPECT_TRUE(v) << v.status().message();
  return v ? std::move(v->image) : image::LabelImage();
}

MeniscusParams known_meniscus() {
  MeniscusParams m;
  m.angle_deg = 285;
  m.r_inner = {11.0, 0.9, -0.12};
  m.r_outer = {19.5, 1.2, -0.15};
  m.h_inner = {0.6, 0.1, -0.01};
  m.h_outer = {5.5, 0.6, -0.09};
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.3, Vec3(0.2, -0.4, 1).normalized()).toRotationMatrix();
  m.frame.origin = Vec3(-50, -4, -6);
  m.frame.u = r.col(0);
  m.frame.v = r.col(1);
  m.frame.w = r.col(2);
  return m;
}

double q_at(const std::array<double, 3>& c, double t) { return c[0] + c[1] * t + c[2] * t * t; }

// Parameters recovered from a meniscus voxelised at 0.25 mm, started from a perturbed
// guess in a moved pose. The quadratics are compared at several angles, not as raw
// coefficients: over [0, Theta] a, b and c are strongly correlated (a change of c is
// nearly absorbed by b and a), so only the curves are determined by the voxels, and the
// curves are what the acceptance (radii and heights within 0.2 mm) is about.
TEST(FitParams, RecoversKnownMeniscusParameters) {
  const MeniscusParams truth = known_meniscus();
  const Label label = 10;
  const image::LabelImage seg = voxelise_meniscus(truth, 0.25, label);
  Template start;
  start.name = "medial_meniscus";
  start.label = label;
  MeniscusParams guess = truth;
  guess.angle_deg = 260;
  guess.r_inner = {12.5, 0.0, 0.0};
  guess.r_outer = {21.0, 0.0, 0.0};
  guess.h_inner = {1.0, 0, 0};
  guess.h_outer = {6.5, 0, 0};
  const Eigen::Matrix3d move =
      Eigen::AngleAxisd(0.15, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  guess.frame.origin += Vec3(2.0, -1.5, 1.0);
  guess.frame.u = move * truth.frame.u;
  guess.frame.v = move * truth.frame.v;
  guess.frame.w = move * truth.frame.w;
  start.params = guess;

  auto fit = fit_template_parameters(start, seg, label);
  ASSERT_TRUE(fit) << fit.status().message();
  const auto& m = std::get<MeniscusParams>(fit->fitted.params);
  std::cout << "recovery: Dice " << fit->dice << " RMS " << fit->distance.rms << " mm, "
            << fit->iterations << " iterations, " << fit->termination << ", " << fit->candidate
            << ", " << fit->seconds << " s\n";
  EXPECT_GT(fit->dice, 0.97);
  EXPECT_NEAR(m.angle_deg, truth.angle_deg, 2.0);
  EXPECT_LT((m.frame.origin - truth.frame.origin).norm(), 0.3);
  EXPECT_GT(m.frame.w.dot(truth.frame.w), std::cos(1.0 * M_PI / 180));
  double worst = 0;
  for (int i = 0; i <= 8; ++i) {
    const double t = truth.angle_rad() * (0.05 + 0.9 * i / 8.0);
    const std::pair<const std::array<double, 3>*, const std::array<double, 3>*> pairs[4] = {
        {&m.r_inner, &truth.r_inner},
        {&m.r_outer, &truth.r_outer},
        {&m.h_inner, &truth.h_inner},
        {&m.h_outer, &truth.h_outer}};
    for (const auto& [fitted, known] : pairs) {
      const double e = std::abs(q_at(*fitted, t) - q_at(*known, t));
      worst = std::max(worst, e);
      EXPECT_LT(e, 0.2) << "at t = " << t;
    }
  }
  std::cout << "recovery: worst radius/height error " << worst << " mm, Theta error "
            << m.angle_deg - truth.angle_deg << " deg\n";
}

// A similarity pose: the start is the truth scaled by 1.15 about a moved origin; the
// fitted scale is folded into the lengths (the file has no scale key).
TEST(FitParams, SimilarityPoseFoldsTheScaleIntoTheLengths) {
  const MeniscusParams truth = known_meniscus();
  const Label label = 9;
  const image::LabelImage seg = voxelise_meniscus(truth, 0.5, label);
  MeniscusParams guess = truth;
  for (auto* q : {&guess.r_inner, &guess.r_outer, &guess.h_inner, &guess.h_outer}) {
    for (double& c : *q) c *= 1.15;
  }
  guess.frame.origin += Vec3(1.0, 1.0, -0.5);
  Template start;
  start.name = "lateral_meniscus";
  start.label = label;
  start.params = guess;
  FitParamsOptions options;
  options.pose = FitParamsOptions::Pose::kSimilarity;
  auto fit = fit_template_parameters(start, seg, label, options);
  ASSERT_TRUE(fit) << fit.status().message();
  const auto& m = std::get<MeniscusParams>(fit->fitted.params);
  std::cout << "similarity: Dice " << fit->dice << ", scale " << fit->scale << "\n";
  EXPECT_GT(fit->dice, 0.95);
  // r_outer's a is held during the solve (the gauge): the scale stays off its bounds.
  EXPECT_GT(fit->scale, 0.55);
  EXPECT_LT(fit->scale, 1.9);
  for (int i = 0; i <= 4; ++i) {
    const double t = truth.angle_rad() * (0.1 + 0.8 * i / 4.0);
    EXPECT_NEAR(q_at(m.r_outer, t), q_at(truth.r_outer, t), 0.4);
    EXPECT_NEAR(q_at(m.h_outer, t), q_at(truth.h_outer, t), 0.4);
  }
}

// A mirrored frame (a left knee's template): the candidates keep the handedness.
TEST(FitParams, MirroredFrame) {
  MeniscusParams truth = known_meniscus();
  truth.frame.v = -truth.frame.v;
  ASSERT_TRUE(truth.frame.mirrored());
  const image::LabelImage seg = voxelise_meniscus(truth, 0.5, 10);
  MeniscusParams guess = truth;
  guess.angle_deg = 250;
  guess.r_outer[0] += 1.5;
  guess.frame.origin += Vec3(-1.5, 1.0, 0.5);
  Template start;
  start.name = "left_medial_meniscus";
  start.label = 10;
  start.params = guess;
  auto fit = fit_template_parameters(start, seg, 10);
  ASSERT_TRUE(fit) << fit.status().message();
  const auto& m = std::get<MeniscusParams>(fit->fitted.params);
  EXPECT_TRUE(m.frame.mirrored());
  EXPECT_GT(fit->dice, 0.97);
  EXPECT_NEAR(m.angle_deg, truth.angle_deg, 3.0);
}

// The generic path (numeric derivatives through shape_parameters/transformed/make_shape,
// what bones and cartilage take), run on a meniscus: from a start 1 mm off in pose and
// radii it gets close to the truth.
TEST(FitParams, GenericPathOnAMeniscus) {
  const MeniscusParams truth = known_meniscus();
  const image::LabelImage seg = voxelise_meniscus(truth, 0.5, 10);
  MeniscusParams guess = truth;
  guess.angle_deg = 275;
  guess.r_outer[0] += 1.0;
  guess.h_outer[0] -= 0.7;
  guess.frame.origin += Vec3(0.8, -0.6, 0.4);
  Template start;
  start.name = "m";
  start.label = 10;
  start.params = guess;
  FitParamsOptions options;
  options.generic = true;
  options.boundary_points = 1500;
  options.max_iterations = 50;
  auto fit = fit_template_parameters(start, seg, 10, options);
  ASSERT_TRUE(fit) << fit.status().message();
  std::cout << "generic: Dice " << fit->dice << " (start " << fit->initial_dice << "), RMS "
            << fit->distance.rms << " mm, " << fit->iterations << " iterations, "
            << fit->termination << ", " << fit->seconds << " s\n";
  EXPECT_GT(fit->dice, 0.95);
  EXPECT_GT(fit->dice, fit->initial_dice);
}

TEST(FitParams, ErrorsForMissingLabelAndBadOptions) {
  const MeniscusParams truth = known_meniscus();
  const image::LabelImage seg = voxelise_meniscus(truth, 1.0, 9);
  Template start;
  start.name = "m";
  start.label = 9;
  start.params = truth;
  EXPECT_EQ(fit_template_parameters(start, seg, 10).status().code(), ErrorCode::kEmptyLabels);
  FitParamsOptions bad;
  bad.max_iterations = 0;
  EXPECT_EQ(fit_template_parameters(start, seg, 9, bad).status().code(),
            ErrorCode::kInvalidArgument);
  bad = FitParamsOptions{};
  bad.loss_scale_mm = -1;
  EXPECT_FALSE(bad.validate());
  bad = FitParamsOptions{};
  bad.threads = 0;
  EXPECT_FALSE(bad.validate());
}

}  // namespace
}  // namespace voxmesh::templates

namespace voxmesh::templates {
namespace {

// The real pymskt right knee: labels 9 (lateral) and 10 (medial) meniscus, started from a
// generic meniscus (no knowledge of the knee but the ring axis' rough direction, superior),
// so the initialisation from the segmentation is exercised too.
TEST(FitParamsReal, PymsktMenisciDiceAtLeast08) {
  const std::string path = testutil::shared_real("knee/pymskt_right_knee_labels.nrrd");
  if (path.empty()) GTEST_SKIP() << "real data absent";
  auto seg = io::read_label_image(path);
  ASSERT_TRUE(seg) << seg.status().message();
  for (const Label label : {Label{9}, Label{10}}) {
    Template start;
    start.name = label == 9 ? "lateral_meniscus" : "medial_meniscus";
    start.label = label;
    MeniscusParams m;
    m.side = label == 9 ? MeniscusParams::Side::kLateral : MeniscusParams::Side::kMedial;
    start.params = m;
    auto fit = fit_template_parameters(start, seg.value(), label);
    ASSERT_TRUE(fit) << fit.status().message();
    std::cout << "label " << label << ": Dice " << fit->dice << " (start " << fit->initial_dice
              << ", " << fit->candidate << "), surface distance mean " << fit->distance.mean
              << " RMS " << fit->distance.rms << " max " << fit->distance.max << " mm, "
              << fit->iterations << " iterations, " << fit->termination << ", " << fit->seconds
              << " s\n";
    EXPECT_GE(fit->dice, 0.8) << start.name;
  }
}

}  // namespace
}  // namespace voxmesh::templates
