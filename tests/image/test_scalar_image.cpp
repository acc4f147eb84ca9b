// ScalarImage: construction from a grid and from values, refusal of a value array that does
// not match the grid, and the flat index shared with LabelImage.
#include <gtest/gtest.h>

#include <vector>

#include "util/synthetic.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/image/scalar_image.h"

namespace voxmesh::image {
namespace {

ImageGeometry grid(int nx, int ny, int nz) {
  return ImageGeometry::create({nx, ny, nz}, Eigen::Vector3d(0.5, 1.0, 2.5),
                               Eigen::Vector3d(-3, 4, 7), testutil::oblique_rotation())
      .value();
}

TEST(ScalarImage, FromGeometryIsFilled) {
  const ScalarImage im(grid(3, 4, 5), -1.5f);
  EXPECT_EQ(im.num_voxels(), 60);
  EXPECT_EQ(im.size(), (std::array<std::int64_t, 3>{3, 4, 5}));
  for (float v : im.values()) EXPECT_EQ(v, -1.5f);
  EXPECT_EQ(ScalarImage(grid(2, 2, 2)).values(), std::vector<float>(8, 0.0f));
}

TEST(ScalarImage, CreateKeepsValuesAndGeometry) {
  std::vector<float> values(24);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = 0.25f * static_cast<float>(i) - 2;
  auto im = ScalarImage::create(grid(2, 3, 4), values);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->values(), values);
  EXPECT_EQ(im->geometry().origin(), Eigen::Vector3d(-3, 4, 7));
  EXPECT_EQ(im->geometry().spacing(), Eigen::Vector3d(0.5, 1.0, 2.5));
  EXPECT_EQ(im->geometry().direction(), testutil::oblique_rotation());
}

TEST(ScalarImage, RefusesValuesThatDoNotFitTheGrid) {
  for (std::size_t n : {std::size_t{0}, std::size_t{23}, std::size_t{25}}) {
    auto im = ScalarImage::create(grid(2, 3, 4), std::vector<float>(n, 1.0f));
    ASSERT_FALSE(im.is_ok()) << n << " values";
    EXPECT_EQ(im.status().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(
        im.status().message().find("2 x 3 x 4 voxels needs 24 values, got " + std::to_string(n)),
        std::string::npos)
        << im.status().message();
  }
}

TEST(ScalarImage, FlatIndexIsThatOfLabelImage) {
  ScalarImage field(grid(3, 4, 5));
  const LabelImage labels(grid(3, 4, 5));
  for (std::int64_t k = 0; k < 5; ++k)
    for (std::int64_t j = 0; j < 4; ++j)
      for (std::int64_t i = 0; i < 3; ++i) {
        ASSERT_EQ(field.flat_index(i, j, k), labels.flat_index(i, j, k));
        field.at(i, j, k) = static_cast<float>(field.flat_index(i, j, k));
      }
  for (std::int64_t n = 0; n < field.num_voxels(); ++n) {
    EXPECT_EQ(field.values()[n], static_cast<float>(n));  // x fastest
  }
  field.data()[7] = 42.0f;
  EXPECT_EQ(field.at(1, 2, 0), 42.0f);
}

}  // namespace
}  // namespace voxmesh::image
