// LabelImage layout and label counts; the LPS/RAS convention helpers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numeric>

#include "util/synthetic.h"
#include "voxmesh/image/convention.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::image {
namespace {

ImageGeometry geometry(std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  return ImageGeometry::axis_aligned({nx, ny, nz}, Eigen::Vector3d(1, 2, 3)).value();
}

TEST(LabelImage, DefaultIsEmpty) {
  const LabelImage im;
  EXPECT_EQ(im.num_voxels(), 0);
  EXPECT_TRUE(im.labels().empty());
}

TEST(LabelImage, AllocatesBackground) {
  const LabelImage im(geometry(3, 4, 5));
  EXPECT_EQ(im.num_voxels(), 60);
  EXPECT_EQ(im.size(), (std::array<std::int64_t, 3>{3, 4, 5}));
  EXPECT_EQ(im.geometry().spacing(), Eigen::Vector3d(1, 2, 3));
  for (Label l : im.labels()) EXPECT_EQ(l, kBackground);
}

TEST(LabelImage, XIsFastestThenYThenZ) {
  LabelImage im(geometry(3, 4, 5));
  EXPECT_EQ(im.flat_index(0, 0, 0), 0);
  EXPECT_EQ(im.flat_index(1, 0, 0), 1);
  EXPECT_EQ(im.flat_index(0, 1, 0), 3);
  EXPECT_EQ(im.flat_index(0, 0, 1), 12);
  EXPECT_EQ(im.flat_index(2, 3, 4), 59);
  // Every voxel has its own flat index, and at() reads and writes that element.
  for (std::int64_t k = 0; k < 5; ++k)
    for (std::int64_t j = 0; j < 4; ++j)
      for (std::int64_t i = 0; i < 3; ++i)
        im.at(i, j, k) = static_cast<Label>(im.flat_index(i, j, k));
  std::vector<Label> expected(60);
  std::iota(expected.begin(), expected.end(), Label{0});
  EXPECT_EQ(im.labels(), expected);
  const LabelImage& c = im;
  EXPECT_EQ(c.at(2, 1, 3), 2 + 3 * (1 + 4 * 3));
}

TEST(LabelImage, TakesItsLabels) {
  std::vector<Label> labels(2 * 2 * 2);
  std::iota(labels.begin(), labels.end(), Label{10});
  const LabelImage im(geometry(2, 2, 2), labels);
  EXPECT_EQ(im.labels(), labels);
  EXPECT_EQ(im.at(1, 1, 1), 17);
  EXPECT_EQ(im.at(1, 0, 1), 15);
}

TEST(LabelImage, IsAValueType) {
  LabelImage a(geometry(2, 2, 2));
  a.at(1, 1, 1) = 4;
  LabelImage b = a;
  b.at(1, 1, 1) = 5;
  b.at(0, 0, 0) = 6;
  EXPECT_EQ(a.at(1, 1, 1), 4);
  EXPECT_EQ(a.at(0, 0, 0), 0);
  EXPECT_EQ(b.at(1, 1, 1), 5);
}

TEST(LabelCounts, CountsEveryLabelIncludingBackground) {
  LabelImage im(geometry(4, 3, 2));
  im.at(0, 0, 0) = 1;
  im.at(1, 0, 0) = 1;
  im.at(3, 2, 1) = 7;
  im.at(2, 2, 1) = static_cast<Label>(kMaxLabel);  // the largest label has its own bin
  const auto counts = label_counts(im);
  EXPECT_EQ(counts, (std::map<Label, std::int64_t>{{0, 20}, {1, 2}, {7, 1}, {65535, 1}}));
}

TEST(LabelCounts, SumToTheVoxelCountOnTheCorpus) {
  for (const auto& [name, im] : testutil::corpus()) {
    const auto counts = label_counts(im);
    std::int64_t total = 0;
    for (const auto& [label, n] : counts) {
      EXPECT_GT(n, 0) << name << " label " << label;
      EXPECT_EQ(n, std::count(im.labels().begin(), im.labels().end(), label)) << name;
      total += n;
    }
    EXPECT_EQ(total, im.num_voxels()) << name;
  }
}

TEST(Convention, LpsIsTheIdentityAndRasNegatesXAndY) {
  const Eigen::Vector3d p(1.5, -2, 3);
  EXPECT_EQ(lps_to(Convention::kLps, p), p);
  EXPECT_EQ(lps_to(Convention::kRas, p), Eigen::Vector3d(-1.5, 2, 3));
  EXPECT_EQ(to_lps(Convention::kRas, Eigen::Vector3d(-1.5, 2, 3)), p);
  EXPECT_EQ(to_lps(Convention::kLps, p), p);
}

TEST(Convention, RoundTripsAndKeepsOrientation) {
  const Eigen::Vector3d a(0.1, 0.2, 0.3), b(2, -1, 0.5), c(-1, 4, 2), d(3, 3, -3);
  for (Convention conv : {Convention::kLps, Convention::kRas}) {
    EXPECT_EQ(to_lps(conv, lps_to(conv, b)), b) << convention_name(conv);
    // Signed tet volume is unchanged: the flip has determinant +1, so element
    // orientation survives writing in either frame.
    const Eigen::Vector3d ta = lps_to(conv, a), tb = lps_to(conv, b), tc = lps_to(conv, c),
                          td = lps_to(conv, d);
    EXPECT_DOUBLE_EQ((tb - ta).cross(tc - ta).dot(td - ta), (b - a).cross(c - a).dot(d - a));
  }
}

TEST(Convention, Names) {
  EXPECT_STREQ(convention_name(Convention::kLps), "LPS");
  EXPECT_STREQ(convention_name(Convention::kRas), "RAS");
}

}  // namespace
}  // namespace voxmesh::image
