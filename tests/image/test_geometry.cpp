// ImageGeometry: index <-> physical conversion and refusal of invalid geometry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "util/synthetic.h"
#include "voxmesh/image/geometry.h"

namespace voxmesh::image {
namespace {

using Size = std::array<std::int64_t, 3>;

struct Frame {
  std::string name;
  Eigen::Vector3d spacing;
  Eigen::Vector3d origin;
  Eigen::Matrix3d direction;
  bool mirrored;
};

std::vector<Frame> frames() {
  Eigen::Matrix3d flip_x = Eigen::Matrix3d::Identity();
  flip_x(0, 0) = -1;
  Eigen::Matrix3d lps_from_ras = Eigen::Vector3d(-1, -1, 1).asDiagonal();  // det +1
  Eigen::Matrix3d permuted;  // axes swapped: a mirrored frame without negative entries
  permuted << 0, 1, 0, 1, 0, 0, 0, 0, 1;
  return {
      {"identity", Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
       false},
      {"anisotropic", Eigen::Vector3d(0.5, 0.8, 2.5), Eigen::Vector3d(-10, 3.25, 100),
       Eigen::Matrix3d::Identity(), false},
      {"flipped_x", Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(5, 0, 0), flip_x, true},
      {"lps_from_ras", Eigen::Vector3d(0.9, 0.9, 1.2), Eigen::Vector3d(90, 126, -72), lps_from_ras,
       false},
      {"permuted", Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 1, 1), permuted, true},
      {"oblique", Eigen::Vector3d(0.7, 1.1, 1.3), Eigen::Vector3d(-20, 15, 7),
       testutil::oblique_rotation(), false},
      {"mirrored_oblique", Eigen::Vector3d(0.7, 1.1, 1.3), Eigen::Vector3d(-20, 15, 7),
       testutil::mirrored_frame(), true},
  };
}

class GeometryFrames : public testing::TestWithParam<Frame> {};

TEST_P(GeometryFrames, MatrixIsDirectionTimesSpacing) {
  const Frame& f = GetParam();
  auto g = ImageGeometry::create({4, 5, 6}, f.spacing, f.origin, f.direction);
  ASSERT_TRUE(g) << g.status().message();
  EXPECT_TRUE(g->index_to_physical_matrix().isApprox(f.direction * f.spacing.asDiagonal()));
  EXPECT_EQ(g->is_mirrored(), f.mirrored);
  EXPECT_EQ(g->is_mirrored(), f.direction.determinant() < 0);
  EXPECT_DOUBLE_EQ(g->voxel_volume(), f.spacing.prod());
  EXPECT_EQ(g->num_voxels(), 4 * 5 * 6);
  EXPECT_EQ(g->size(), (Size{4, 5, 6}));
  EXPECT_EQ(g->spacing(), f.spacing);
  EXPECT_EQ(g->origin(), f.origin);
  EXPECT_EQ(g->direction(), f.direction);
}

TEST_P(GeometryFrames, VoxelZeroIsTheOriginAndAxesFollowTheDirectionColumns) {
  const Frame& f = GetParam();
  auto g = ImageGeometry::create({4, 5, 6}, f.spacing, f.origin, f.direction);
  ASSERT_TRUE(g);
  EXPECT_TRUE(g->index_to_physical(Eigen::Vector3d::Zero()).isApprox(f.origin));
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d step = g->index_to_physical(Eigen::Vector3d::Unit(a)) - f.origin;
    EXPECT_TRUE(step.isApprox(f.spacing[a] * f.direction.col(a))) << f.name << " axis " << a;
    EXPECT_NEAR(step.norm(), f.spacing[a], 1e-12);  // unit columns: one step is one spacing
  }
  // A continuous index is affine: the centre of a voxel pair is the mean of their centres.
  const Eigen::Vector3d p = g->index_to_physical(Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector3d q = g->index_to_physical(Eigen::Vector3d(2, 2, 3));
  EXPECT_TRUE(g->index_to_physical(Eigen::Vector3d(1.5, 2, 3)).isApprox((p + q) / 2));
}

TEST_P(GeometryFrames, IndexPhysicalRoundTrips) {
  const Frame& f = GetParam();
  auto g = ImageGeometry::create({64, 64, 64}, f.spacing, f.origin, f.direction);
  ASSERT_TRUE(g);
  // Voxel centres, voxel corners (half indices) and points outside the image.
  const std::vector<Eigen::Vector3d> indices = {
      {0, 0, 0}, {1, 2, 3}, {63, 63, 63}, {-0.5, -0.5, -0.5}, {63.5, 0.5, 17.5}, {-10, 100, 3.25}};
  for (const auto& i : indices) {
    const Eigen::Vector3d p = g->index_to_physical(i);
    const Eigen::Vector3d back = g->physical_to_index(p);
    EXPECT_LT((back - i).norm(), 1e-9) << f.name << ": " << i.transpose();
  }
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {-100, 50, 12.5}, {3, -7, 1e3}};
  for (const auto& p : points) {
    const Eigen::Vector3d again = g->index_to_physical(g->physical_to_index(p));
    EXPECT_LT((again - p).norm(), 1e-9 * (1 + p.norm())) << f.name << ": " << p.transpose();
  }
}

TEST_P(GeometryFrames, MirroredFramesReverseOrientation) {
  // The signed volume of the index-space unit cube's corner frame, mapped to physical
  // space, is negative exactly when the geometry reports a mirrored frame.
  const Frame& f = GetParam();
  auto g = ImageGeometry::create({2, 2, 2}, f.spacing, f.origin, f.direction);
  ASSERT_TRUE(g);
  const Eigen::Vector3d o = g->index_to_physical(Eigen::Vector3d::Zero());
  const Eigen::Vector3d a = g->index_to_physical(Eigen::Vector3d::UnitX()) - o;
  const Eigen::Vector3d b = g->index_to_physical(Eigen::Vector3d::UnitY()) - o;
  const Eigen::Vector3d c = g->index_to_physical(Eigen::Vector3d::UnitZ()) - o;
  const double signed_volume = a.cross(b).dot(c);
  EXPECT_NEAR(std::abs(signed_volume), g->voxel_volume(), 1e-12);
  EXPECT_EQ(signed_volume < 0, g->is_mirrored());
}

INSTANTIATE_TEST_SUITE_P(Frames, GeometryFrames, testing::ValuesIn(frames()),
                         [](const testing::TestParamInfo<Frame>& i) { return i.param.name; });

TEST(Geometry, AxisAlignedIsIdentityDirection) {
  auto g = ImageGeometry::axis_aligned({2, 3, 4}, Eigen::Vector3d(1, 2, 3));
  ASSERT_TRUE(g);
  EXPECT_EQ(g->direction(), Eigen::Matrix3d::Identity());
  EXPECT_EQ(g->origin(), Eigen::Vector3d::Zero());
  EXPECT_EQ(g->index_to_physical(Eigen::Vector3d(1, 1, 1)), Eigen::Vector3d(1, 2, 3));
  auto h =
      ImageGeometry::axis_aligned({2, 3, 4}, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(5, 6, 7));
  ASSERT_TRUE(h);
  EXPECT_EQ(h->index_to_physical(Eigen::Vector3d(1, 1, 1)), Eigen::Vector3d(6, 8, 10));
}

TEST(Geometry, TinyButValidFramesAreAccepted) {
  // The singularity test is scale-free: columns are normalised first.
  auto g = ImageGeometry::create({2, 2, 2}, Eigen::Vector3d(1e-4, 1e-4, 1e-4),
                                 Eigen::Vector3d::Zero(), 1e-8 * testutil::oblique_rotation());
  ASSERT_TRUE(g) << g.status().message();
  const Eigen::Vector3d i(1, 0.5, 0.25);
  EXPECT_LT((g->physical_to_index(g->index_to_physical(i)) - i).norm(), 1e-9);
}

struct BadGeometry {
  std::string name;
  Size size;
  Eigen::Vector3d spacing;
  Eigen::Vector3d origin;
  Eigen::Matrix3d direction;
  std::string message;  // a part of the expected message
};

std::vector<BadGeometry> bad_geometries() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d one = Eigen::Vector3d::Ones();
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Eigen::Matrix3d repeated = id;  // two equal columns
  repeated.col(2) = repeated.col(1);
  Eigen::Matrix3d coplanar = id;  // third column in the plane of the first two
  coplanar.col(2) = Eigen::Vector3d(1, 1, 0).normalized();
  Eigen::Matrix3d zero_column = id;
  zero_column.col(0).setZero();
  Eigen::Matrix3d nan_entry = id;
  nan_entry(1, 2) = nan;
  return {
      {"zero_spacing", {2, 2, 2}, {1, 0, 1}, zero, id, "spacing along axis 1 is 0"},
      {"negative_spacing", {2, 2, 2}, {-0.5, 1, 1}, zero, id, "spacing along axis 0 is -0.5"},
      {"nan_spacing", {2, 2, 2}, {1, 1, nan}, zero, id, "spacing along axis 2"},
      {"inf_spacing", {2, 2, 2}, {inf, 1, 1}, zero, id, "spacing along axis 0"},
      {"zero_size", {2, 0, 2}, one, zero, id, "size along axis 1 is 0"},
      {"negative_size", {2, 2, -3}, one, zero, id, "size along axis 2 is -3"},
      {"nan_origin", {2, 2, 2}, one, {0, nan, 0}, id, "origin is not finite"},
      {"singular_direction", {2, 2, 2}, one, zero, repeated, "singular"},
      {"coplanar_direction", {2, 2, 2}, one, zero, coplanar, "singular"},
      {"zero_direction_column", {2, 2, 2}, one, zero, zero_column, "zero column"},
      {"nan_direction", {2, 2, 2}, one, zero, nan_entry, "not finite"},
  };
}

class GeometryRefused : public testing::TestWithParam<BadGeometry> {};

TEST_P(GeometryRefused, WithInvalidGeometryAndAMessage) {
  const BadGeometry& b = GetParam();
  auto g = ImageGeometry::create(b.size, b.spacing, b.origin, b.direction);
  ASSERT_FALSE(g);
  EXPECT_EQ(g.status().code(), ErrorCode::kInvalidGeometry);
  EXPECT_NE(g.status().message().find(b.message), std::string::npos) << g.status().message();
}

INSTANTIATE_TEST_SUITE_P(Cases, GeometryRefused, testing::ValuesIn(bad_geometries()),
                         [](const testing::TestParamInfo<BadGeometry>& i) { return i.param.name; });

TEST(Geometry, AxisAlignedRefusesZeroSpacingToo) {
  auto g = ImageGeometry::axis_aligned({2, 2, 2}, Eigen::Vector3d(1, 1, 0));
  ASSERT_FALSE(g);
  EXPECT_EQ(g.status().code(), ErrorCode::kInvalidGeometry);
}

}  // namespace
}  // namespace voxmesh::image
