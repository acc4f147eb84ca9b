// Topography and magnitude error measures with hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "voxmesh/fem/measures.h"

namespace voxmesh::fem {
namespace {

const std::vector<double> kMeasuresRef{1.0, -2.0, 3.5, 0.25, -1.0};

TEST(Measures, AverageReferenced) {
  const std::vector<double> r = average_referenced({1, 2, 3, 6});
  ASSERT_EQ(r.size(), 4u);
  EXPECT_DOUBLE_EQ(r[0], -2);
  EXPECT_DOUBLE_EQ(r[1], -1);
  EXPECT_DOUBLE_EQ(r[2], 0);
  EXPECT_DOUBLE_EQ(r[3], 3);
  EXPECT_TRUE(average_referenced({}).empty());
  EXPECT_EQ(average_referenced({5}), std::vector<double>{0});
}

TEST(Measures, IdenticalScaledShiftedAndFlipped) {
  const TopographyErrors same = topography_errors(kMeasuresRef, kMeasuresRef);
  EXPECT_NEAR(same.rdm, 0, 1e-15);
  EXPECT_NEAR(same.mag, 1, 1e-15);
  EXPECT_NEAR(same.lnmag, 0, 1e-15);
  EXPECT_NEAR(same.re, 0, 1e-15);

  // Scaled by 3 and shifted by a constant (the reference does not matter): RDM 0, MAG 3,
  // RE = |3 - 1| = 2.
  std::vector<double> scaled;
  for (double v : kMeasuresRef) scaled.push_back(3 * v + 7);
  const TopographyErrors s = topography_errors(scaled, kMeasuresRef);
  EXPECT_NEAR(s.rdm, 0, 1e-14);
  EXPECT_NEAR(s.mag, 3, 1e-14);
  EXPECT_NEAR(s.lnmag, std::log(3.0), 1e-14);
  EXPECT_NEAR(s.re, 2, 1e-14);

  // Sign flip: RDM = || -v - v || / ||v|| = 2, MAG 1, RE 2.
  std::vector<double> flipped;
  for (double v : kMeasuresRef) flipped.push_back(-v);
  const TopographyErrors f = topography_errors(flipped, kMeasuresRef);
  EXPECT_NEAR(f.rdm, 2, 1e-14);
  EXPECT_NEAR(f.mag, 1, 1e-14);
  EXPECT_NEAR(f.re, 2, 1e-14);
}

TEST(Measures, HandValues) {
  // Already average-referenced: u = (1, -1, 0), ua = (1, 0, -1), both of norm sqrt 2.
  // u/|u| - ua/|ua| = (0, -1, 1)/sqrt 2 -> RDM 1; MAG 1; RE = |(0, -1, 1)| / sqrt 2 = 1.
  const TopographyErrors e = topography_errors({1, -1, 0}, {1, 0, -1});
  EXPECT_NEAR(e.rdm, 1, 1e-15);
  EXPECT_NEAR(e.mag, 1, 1e-15);
  EXPECT_NEAR(e.re, 1, 1e-15);
  // Orthogonal topographies: RDM sqrt 2; u = (2, -2, 0, 0), ua = (0, 0, 1, -1):
  // MAG = sqrt 8 / sqrt 2 = 2, RE = sqrt(8 + 2) / sqrt 2 = sqrt 5.
  const TopographyErrors o = topography_errors({2, -2, 0, 0}, {0, 0, 1, -1});
  EXPECT_NEAR(o.rdm, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(o.mag, 2, 1e-15);
  EXPECT_NEAR(o.lnmag, std::log(2.0), 1e-15);
  EXPECT_NEAR(o.re, std::sqrt(5.0), 1e-15);
}

TEST(Measures, BadSizesGiveNaN) {
  // Documented: mismatched sizes, fewer than 2 values or a constant reference: all NaN.
  for (const TopographyErrors& e :
       {topography_errors({1, 2}, {1, 2, 3}), topography_errors({1}, {1}),
        topography_errors({1, 2, 3}, {4, 4, 4})}) {
    EXPECT_TRUE(std::isnan(e.rdm));
    EXPECT_TRUE(std::isnan(e.mag));
    EXPECT_TRUE(std::isnan(e.lnmag));
    EXPECT_TRUE(std::isnan(e.re));
  }
  // A constant numeric field: no topography (RDM NaN), MAG 0, lnMAG -inf, RE 1.
  const TopographyErrors c = topography_errors({2, 2, 2, 2, 2}, kMeasuresRef);
  EXPECT_TRUE(std::isnan(c.rdm));
  EXPECT_EQ(c.mag, 0);
  EXPECT_TRUE(std::isinf(c.lnmag) && c.lnmag < 0);
  EXPECT_NEAR(c.re, 1, 1e-15);
}

TEST(Measures, RelativeL2) {
  EXPECT_EQ(relative_l2(kMeasuresRef, kMeasuresRef), 0);
  // No referencing: a constant offset counts. (3, 4) vs (0, 0) + ... : ||(1, 1)|| / ||(3, 4)||.
  EXPECT_NEAR(relative_l2({4, 5}, {3, 4}), std::sqrt(2.0) / 5, 1e-15);
  std::vector<double> doubled;
  for (double v : kMeasuresRef) doubled.push_back(2 * v);
  EXPECT_NEAR(relative_l2(doubled, kMeasuresRef), 1, 1e-15);
  EXPECT_TRUE(std::isnan(relative_l2({1, 2}, {1})));
  EXPECT_TRUE(std::isnan(relative_l2({}, {})));
  EXPECT_TRUE(std::isnan(relative_l2({1, 2}, {0, 0})));
}

}  // namespace
}  // namespace voxmesh::fem
