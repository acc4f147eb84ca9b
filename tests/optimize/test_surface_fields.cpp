// Surface fields (surface_field.h): values and exact gradients against finite
// differences; fields of a label image's pairs (label_surfaces.h) against the true
// spheres of the phantom.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>

#include "util/synthetic.h"
#include "voxmesh/optimize/label_surfaces.h"
#include "voxmesh/optimize/surface_field.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::optimize {
namespace {

// Central differences of `field` at x against its gradient there.
void expect_gradient(const SurfaceField& field, const Eigen::Vector3d& x, double step,
                     double tolerance) {
  double g[3];
  const double v = field.value(x.data(), g);
  EXPECT_DOUBLE_EQ(v, field.value(x.data(), nullptr));
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d lo = x, hi = x;
    lo[a] -= step;
    hi[a] += step;
    const double fd =
        (field.value(hi.data(), nullptr) - field.value(lo.data(), nullptr)) / (2 * step);
    EXPECT_NEAR(g[a], fd, tolerance) << "axis " << a << " at " << x.transpose();
  }
}

TEST(SurfaceFields, Sphere) {
  const Eigen::Vector3d centre(1, -2, 3);
  const auto f = sphere_field(centre, 5);
  const Eigen::Vector3d on = centre + Eigen::Vector3d(3, 0, 4);
  EXPECT_NEAR(f->value(on.data(), nullptr), 0, 1e-12);
  const Eigen::Vector3d out = centre + Eigen::Vector3d(0, 7, 0);
  double g[3];
  EXPECT_NEAR(f->value(out.data(), g), 2, 1e-12);
  EXPECT_NEAR(g[1], 1, 1e-12);
  EXPECT_NEAR(f->value(centre.data(), g), -5, 1e-12);
  EXPECT_EQ(g[0], 1);  // the documented direction at the centre
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-8, 8);
  for (int t = 0; t < 20; ++t) {
    expect_gradient(*f, centre + Eigen::Vector3d(u(rng), u(rng), u(rng)), 1e-6, 1e-6);
  }
  EXPECT_NE(f->description().find("r=5"), std::string::npos);
}

TEST(SurfaceFields, PlaneNormalisesItsNormal) {
  const auto f = plane_field(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 2));
  const Eigen::Vector3d x(5, 6, 4);
  double g[3];
  EXPECT_NEAR(f->value(x.data(), g), 3, 1e-12);
  EXPECT_NEAR(g[2], 1, 1e-12);
  expect_gradient(*f, Eigen::Vector3d(0.3, -1, 2), 1e-6, 1e-8);
}

// A smooth function sampled on an oblique, anisotropic grid: trilinear values match it
// at voxel centres, gradients match central differences inside cells, clamped outside.
TEST(SurfaceFields, ImageFieldGradientIsExactPerCell) {
  auto geometry = testutil::blank(9, 8, 7, Eigen::Vector3d(1.0, 1.5, 2.0),
                                  testutil::oblique_rotation(), Eigen::Vector3d(3, -4, 5))
                      .geometry();
  std::vector<float> values(static_cast<std::size_t>(9 * 8 * 7));
  const auto truth = [](const Eigen::Vector3d& p) {
    return std::sin(0.2 * p[0]) + 0.1 * p[1] * p[2] - 0.05 * p[2];
  };
  std::size_t q = 0;
  for (int k = 0; k < 7; ++k) {
    for (int j = 0; j < 8; ++j) {
      for (int i = 0; i < 9; ++i, ++q) {
        values[q] = static_cast<float>(truth(geometry.index_to_physical(Eigen::Vector3d(i, j, k))));
      }
    }
  }
  auto image = image::ScalarImage::create(geometry, values);
  ASSERT_TRUE(image.is_ok());
  const auto f =
      image_field(std::make_shared<const image::ScalarImage>(std::move(image).value()), "test");
  EXPECT_EQ(f->description(), "test");
  const Eigen::Vector3d centre = geometry.index_to_physical(Eigen::Vector3d(4, 3, 2));
  EXPECT_NEAR(f->value(centre.data(), nullptr), truth(centre), 1e-5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  for (int t = 0; t < 30; ++t) {
    // Well inside a cell, so the central difference does not straddle a cell face.
    const Eigen::Vector3d c(1 + (t % 6) + u(rng), 1 + (t % 5) + u(rng), 1 + (t % 4) + u(rng));
    expect_gradient(*f, geometry.index_to_physical(c), 1e-5, 1e-5);
  }
  // Beyond the grid along the first index axis: constant along it.
  const Eigen::Vector3d beyond = geometry.index_to_physical(Eigen::Vector3d(12.0, 3.3, 2.6));
  double g[3];
  f->value(beyond.data(), g);
  const Eigen::Vector3d axis0 = geometry.index_to_physical_matrix().col(0).normalized();
  EXPECT_NEAR(Eigen::Vector3d(g[0], g[1], g[2]).dot(axis0), 0, 1e-9);
  expect_gradient(*f, beyond, 1e-5, 1e-5);
}

struct SphereFit {
  double mean = 0, max = 0;  // |phi| in voxels on the true sphere
};

// |phi| (voxels) at points of the sphere of radius `radius` about the origin.
SphereFit on_sphere(const SurfaceField& f, double radius, double voxel) {
  SphereFit fit;
  int count = 0;
  const int n_theta = 24, n_phi = 48;
  for (int i = 0; i < n_theta; ++i) {
    const double theta = M_PI * (i + 0.5) / n_theta;
    for (int j = 0; j < n_phi; ++j) {
      const double phi = 2 * M_PI * (j + 0.37) / n_phi;
      const Eigen::Vector3d x =
          radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                   std::cos(theta));
      const double v = std::abs(f.value(x.data(), nullptr)) / voxel;
      fit.mean += v;
      fit.max = std::max(fit.max, v);
      ++count;
    }
  }
  fit.mean /= count;
  return fit;
}

const std::vector<LabelPair> kPhantomPairs = {{1, 2}, {2, 3}, {3, 4}, {0, 4}};
const std::vector<Label> kPhantomLabels = {1, 2, 3, 4};

// The radius pair i of kPhantomPairs sits at: r_a for (a, a + 1), the outer one for (0, 4).
double pair_radius(const validate::SpherePhantomOptions& po, std::size_t i) {
  return i < 3 ? po.radii[i] : po.radii.back();
}

TEST(LabelSurfaces, PairFieldsVanishOnTheTrueSpheres) {
  // A 4 mm phantom with a thicker inner shell (the default's 2 mm shell is half a voxel):
  // radii 70, 78, 86, 92.
  validate::SpherePhantomOptions po;
  po.voxel_mm = 4;
  po.radii = {70, 78, 86, 92};
  auto phantom = validate::make_sphere_phantom(po);
  ASSERT_TRUE(phantom.is_ok());
  auto fields = label_pair_fields(phantom.value(), kPhantomLabels, kPhantomPairs);
  ASSERT_TRUE(fields.is_ok()) << fields.status().message();
  ASSERT_EQ(fields->size(), kPhantomPairs.size());
  for (std::size_t i = 0; i < kPhantomPairs.size(); ++i) {
    const SphereFit fit = on_sphere(*(*fields)[i], pair_radius(po, i), po.voxel_mm);
    // Measured (label_surfaces.h) at the default smoothing: within these bounds.
    EXPECT_LT(fit.mean, 0.15) << "pair " << i;
    EXPECT_LT(fit.max, 0.45) << "pair " << i;
    // Negative on a's side (inside for a > 0, outside for the outside 0|4) beyond the
    // staircase (points on an axis are its worst case: 0.5 voxel), and distance-like
    // across: slope 0.5 at least (where one side is a shell two voxels thick, its
    // distance is flat and only the other side's counts), 1 at most.
    const double r = pair_radius(po, i), sign = kPhantomPairs[i][0] == 0 ? -1 : 1;
    for (const double t : {-3.0, -1.5, 1.5, 3.0}) {
      const Eigen::Vector3d x(r + t, 0.3, -0.2);
      double g[3];
      const double v = (*fields)[i]->value(x.data(), g);
      if (std::abs(t) > 2) {
        EXPECT_GT(sign * t * v, 0) << "pair " << i << " at " << t;
      }
      if (std::abs(t) < 2) {
        EXPECT_GT(sign * g[0], 0.45) << "pair " << i << " at " << t;
        EXPECT_LT(sign * g[0], 1.05) << "pair " << i << " at " << t;
      }
    }
  }
  // The stored band's gradient is exact per cell too.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < 20; ++t) {
    Eigen::Vector3d x(u(rng), u(rng), u(rng));
    x = (po.radii[1] + 3 * u(rng)) * x.normalized();
    expect_gradient(*(*fields)[1], x, 1e-6, 1e-4);
  }
  auto boundary = label_boundary_field(phantom.value(), 1);
  ASSERT_TRUE(boundary.is_ok()) << boundary.status().message();
  EXPECT_LT(on_sphere(*boundary.value(), po.radii[0], po.voxel_mm).mean, 0.15);
}

TEST(LabelSurfaces, Errors) {
  validate::SpherePhantomOptions po;
  po.voxel_mm = 8;
  auto phantom = validate::make_sphere_phantom(po);
  ASSERT_TRUE(phantom.is_ok());
  EXPECT_EQ(label_pair_fields(phantom.value(), kPhantomLabels, {{1, 7}}).status().code(),
            ErrorCode::kEmptyLabels);
  EXPECT_EQ(label_pair_fields(phantom.value(), kPhantomLabels, {{2, 1}}).status().code(),
            ErrorCode::kInvalidArgument);
  LabelSurfaceOptions bad;
  bad.smoothing_voxels = -1;
  EXPECT_EQ(label_pair_fields(phantom.value(), kPhantomLabels, {{1, 2}}, bad).status().code(),
            ErrorCode::kInvalidArgument);
  bad = {};
  bad.margin_mm = std::nan("");
  EXPECT_EQ(label_boundary_field(phantom.value(), 1, bad).status().code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(label_boundary_field(phantom.value(), 9).status().code(), ErrorCode::kEmptyLabels);
  // Every voxel a mesh label: nothing is outside.
  std::vector<Label> all = kPhantomLabels;
  all.push_back(0);
  EXPECT_EQ(label_pair_fields(phantom.value(), all, {{0, 4}}).status().code(),
            ErrorCode::kEmptyLabels);
}

// The measurement behind LabelSurfaceOptions' default (label_surfaces.h): run with
//   test_optimize --gtest_also_run_disabled_tests --gtest_filter='*MeasureSmoothing*'
TEST(LabelSurfaces, DISABLED_MeasureSmoothing) {
  for (const double voxel : {2.0, 4.0}) {
    validate::SpherePhantomOptions po;
    po.voxel_mm = voxel;
    auto phantom = validate::make_sphere_phantom(po);
    ASSERT_TRUE(phantom.is_ok());
    for (const auto method : {LabelSurfaceMethod::kDistance, LabelSurfaceMethod::kAntiAlias}) {
      for (const double s : {0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0}) {
        if (method == LabelSurfaceMethod::kAntiAlias && (s == 0.25 || s == 0.75)) continue;
        LabelSurfaceOptions options;
        options.method = method;
        options.smoothing_voxels = s;
        auto fields = label_pair_fields(phantom.value(), kPhantomLabels, kPhantomPairs, options);
        ASSERT_TRUE(fields.is_ok()) << fields.status().message();
        std::printf("voxel %.0f %-9s s %.2f:", voxel,
                    method == LabelSurfaceMethod::kDistance ? "distance" : "antialias", s);
        double all_mean = 0, all_max = 0;
        for (std::size_t i = 0; i < kPhantomPairs.size(); ++i) {
          const SphereFit fit = on_sphere(*(*fields)[i], pair_radius(po, i), voxel);
          std::printf("  %d|%d %.3f/%.3f", kPhantomPairs[i][0], kPhantomPairs[i][1], fit.mean,
                      fit.max);
          all_mean += fit.mean / kPhantomPairs.size();
          all_max = std::max(all_max, fit.max);
        }
        std::printf("  | mean %.3f max %.3f\n", all_mean, all_max);
      }
    }
  }
}

// Time and memory of the default fields of a 200^3 phantom (1 mm), the size of a head:
//   test_optimize --gtest_also_run_disabled_tests --gtest_filter='*MeasureCost*'
TEST(LabelSurfaces, DISABLED_MeasureCost) {
  validate::SpherePhantomOptions po;
  po.voxel_mm = 1;
  auto phantom = validate::make_sphere_phantom(po);
  ASSERT_TRUE(phantom.is_ok());
  const auto peak_mb = [] {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<double>(usage.ru_maxrss) / 1024.0;
  };
  const double before = peak_mb();
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  auto fields = label_pair_fields(phantom.value(), kPhantomLabels, kPhantomPairs);
  ASSERT_TRUE(fields.is_ok());
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // What stays: the resident set now (malloc may keep some freed temporaries).
  double resident_mb = 0;
  if (std::FILE* status = std::fopen("/proc/self/statm", "r")) {
    long pages_total = 0, pages_resident = 0;
    if (std::fscanf(status, "%ld %ld", &pages_total, &pages_resident) == 2) {
      resident_mb = static_cast<double>(pages_resident) * 4096.0 / (1024.0 * 1024.0);
    }
    std::fclose(status);
  }
  std::printf(
      "1 mm phantom (%lld voxels), 4 pairs: %.1f s (%.1f s of CPU), peak RSS %.0f MB "
      "before, %.0f MB after, resident after %.0f MB\n",
      static_cast<long long>(phantom->num_voxels()), seconds, cpu, before, peak_mb(), resident_mb);
  for (std::size_t i = 0; i < kPhantomPairs.size(); ++i) {
    const SphereFit fit = on_sphere(*(*fields)[i], pair_radius(po, i), 1.0);
    std::printf("  %d|%d %.3f/%.3f\n", kPhantomPairs[i][0], kPhantomPairs[i][1], fit.mean, fit.max);
  }
}

}  // namespace
}  // namespace voxmesh::optimize
