// The meniscus template: validation at the exact extrema, the 13-vector, Pappus' volume
// against independent integrations, and the exact inside test.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "voxmesh/templates/measure.h"
#include "voxmesh/templates/meniscus.h"

namespace voxmesh::templates {
namespace {

MeniscusParams typical() {
  MeniscusParams m;
  m.angle_deg = 250;
  m.r_inner = {12, 0.8, -0.1};
  m.r_outer = {21, 1.0, -0.12};
  m.h_inner = {0.6, 0.05, 0};
  m.h_outer = {6.5, -0.3, 0.05};
  return m;
}

// Direct triple integral of the solid in cylindrical coordinates, by composite Simpson in
// t and r and the exact height of the section at (t, r): V = int int top(t, r) r dr dt.
// Independent of the moment formula M(t) of meniscus_volume_pappus.
double simpson_volume(const MeniscusParams& m, int nt, int nr) {
  const double T = m.angle_rad();
  auto simpson_w = [](int i, int n) { return (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0); };
  double v = 0;
  for (int i = 0; i <= nt; ++i) {
    const double t = T * i / nt;
    const double ri = quadratic(m.r_inner.data(), t), ro = quadratic(m.r_outer.data(), t);
    const double hi = quadratic(m.h_inner.data(), t), ho = quadratic(m.h_outer.data(), t);
    double inner = 0;
    for (int j = 0; j <= nr; ++j) {
      const double r = ri + (ro - ri) * j / nr;
      const double top = hi + (r - ri) / (ro - ri) * (ho - hi);
      inner += simpson_w(j, nr) * top * r;
    }
    inner *= (ro - ri) / nr / 3.0;
    v += simpson_w(i, nt) * inner;
  }
  return v * T / nt / 3.0;
}

TEST(Meniscus, TypicalIsValid) { EXPECT_TRUE(typical().validate().is_ok()); }

TEST(Meniscus, ThetaOutOfRangeIsRefused) {
  for (double a : {0.0, -10.0, 360.5, std::nan("")}) {
    MeniscusParams m = typical();
    m.angle_deg = a;
    const Status s = m.validate();
    ASSERT_FALSE(s.is_ok()) << a;
    EXPECT_NE(s.message().find("angle_deg"), std::string::npos) << s.message();
  }
  MeniscusParams full = typical();
  full.angle_deg = 360;
  EXPECT_TRUE(full.validate().is_ok());
}

TEST(Meniscus, NonFiniteCoefficientIsRefused) {
  MeniscusParams m = typical();
  m.h_outer[1] = INFINITY;
  const Status s = m.validate();
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("h_outer[1]"), std::string::npos) << s.message();
}

// A minimum strictly inside [0, Theta] (at the vertex of the parabola), where sampling at
// the ends would not see it: r_inner(t) = 5 - 4 t + t^2 has its minimum 1 at t = 2 ... make
// it negative: 3.5 - 4 t + t^2 = -0.5 at t = 2 rad (114.6 deg).
TEST(Meniscus, DegenerateAtVertexNamesKeyAndAngle) {
  MeniscusParams m = typical();
  m.angle_deg = 250;  // 4.36 rad
  m.r_inner = {3.5, -4, 1};
  m.r_outer = {30, 0, 0};
  const Status s = m.validate();
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("r_inner"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("t = 2 rad (114.6 deg)"), std::string::npos) << s.message();
  EXPECT_TRUE(quadratic(m.r_inner.data(), 0.0) > 0);  // both ends positive
  EXPECT_TRUE(quadratic(m.r_inner.data(), m.angle_rad()) > 0);
}

TEST(Meniscus, RadiiCrossingNamesBothKeys) {
  MeniscusParams m = typical();
  m.r_inner = {12, 1.5, 0};  // reaches r_outer = 18 at t = 4 rad
  m.r_outer = {18, 0, 0};
  const Status s = m.validate();
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("r_inner >= r_outer"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("250 deg"), std::string::npos) << s.message();  // at the end
}

TEST(Meniscus, NegativeInnerHeightAndZeroOuterHeight) {
  MeniscusParams m = typical();
  m.h_inner = {-0.1, 0, 0};
  Status s = m.validate();
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("h_inner"), std::string::npos) << s.message();
  m = typical();
  m.h_inner = {0, 0, 0};  // a knife edge at the inner rim is allowed
  EXPECT_TRUE(m.validate().is_ok());
  m.h_outer = {4, -1, 0};  // 0 at t = 4 rad
  s = m.validate();
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("h_outer"), std::string::npos) << s.message();
}

TEST(Meniscus, BadFrameIsRefused) {
  MeniscusParams m = typical();
  m.frame.u = Eigen::Vector3d(1, 0.1, 0);
  EXPECT_FALSE(m.validate().is_ok());
}

TEST(Meniscus, ParameterVectorRoundTrip) {
  const MeniscusParams m = typical();
  const auto x = meniscus_parameter_vector(m);
  EXPECT_NEAR(x[0], 250 * M_PI / 180, 1e-15);
  EXPECT_EQ(x[3], m.r_inner[2]);
  EXPECT_EQ(x[12], m.h_outer[2]);
  MeniscusParams back;
  set_meniscus_parameter_vector(x, &back);
  EXPECT_NEAR(back.angle_deg, 250, 1e-12);
  EXPECT_EQ(back.r_outer, m.r_outer);
  EXPECT_EQ(back.h_inner, m.h_inner);
  // The parametric point agrees with the parameters.
  const Eigen::Vector3d p = meniscus_local_point(x.data(), 0.5, 1.0, 1.0);
  const double t = 0.5 * x[0];
  EXPECT_NEAR(std::hypot(p.x(), p.y()), quadratic(m.r_outer.data(), t), 1e-12);
  EXPECT_NEAR(p.z(), quadratic(m.h_outer.data(), t), 1e-12);
}

// Pappus for a section varying with t:
//   V = int_0^Theta M(t) dt,  M(t) = h_i (r_o^2 - r_i^2)/2 + (h_o - h_i)(r_o - r_i)(2 r_o + r_i)/6.
// Constant section (b = c = 0): V = Theta * M = Theta * A * r_centroid.
TEST(Meniscus, PappusConstantSectionClosedForm) {
  MeniscusParams m;
  m.angle_deg = 180;
  m.r_inner = {10, 0, 0};
  m.r_outer = {20, 0, 0};
  m.h_inner = {2, 0, 0};
  m.h_outer = {6, 0, 0};
  // Rectangle 10 x 2 at centroid 15 plus triangle (10 x 4)/2 at centroid 10 + 20 = 30/... :
  // triangle corners (10,2), (20,2), (20,6): centroid r = (10 + 20 + 20)/3.
  const double moment = 10 * 2 * 15 + 0.5 * 10 * 4 * (50.0 / 3.0);
  EXPECT_NEAR(meniscus_volume_pappus(m), M_PI * moment, 1e-9);
}

struct PappusCase {
  const char* name;
  MeniscusParams m;
};

void PrintTo(const PappusCase& c, std::ostream* os) { *os << c.name; }

class PappusTest : public ::testing::TestWithParam<PappusCase> {};

TEST_P(PappusTest, AgreesWithTripleIntegralAndRayQuadrature) {
  const MeniscusParams& m = GetParam().m;
  ASSERT_TRUE(m.validate().is_ok()) << m.validate().message();
  const double pappus = meniscus_volume_pappus(m);
  const double direct = simpson_volume(m, 2000, 200);
  EXPECT_NEAR(pappus, direct, 1e-8 * pappus) << GetParam().name;
  auto shape = make_params_shape(m);
  auto meas = measure_shape(*shape);  // default grid step 0.2 mm
  ASSERT_TRUE(meas.is_ok()) << meas.status().message();
  EXPECT_NEAR(meas->volume_mm3, pappus, 1e-3 * pappus) << GetParam().name;
  std::printf("[ pappus ] %s: Pappus %.6f, Simpson %.6f, rays(0.2 mm) %.4f mm^3 (%.4f %%)\n",
              GetParam().name, pappus, direct, meas->volume_mm3,
              100 * (meas->volume_mm3 - pappus) / pappus);
}

MeniscusParams make(double deg, std::array<double, 3> ri, std::array<double, 3> ro,
                    std::array<double, 3> hi, std::array<double, 3> ho) {
  MeniscusParams m;
  m.angle_deg = deg;
  m.r_inner = ri;
  m.r_outer = ro;
  m.h_inner = hi;
  m.h_outer = ho;
  return m;
}

MeniscusParams rotated_typical() {
  MeniscusParams m = typical();
  // A mirrored oblique frame: the volume does not depend on the pose.
  Eigen::Matrix3d r = (Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()) *
                       Eigen::AngleAxisd(-0.9, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
  m.frame.origin = {-50.4, -4.2, -6.5};
  m.frame.u = r.col(0);
  m.frame.v = -r.col(1);
  m.frame.w = r.col(2);
  return m;
}

INSTANTIATE_TEST_SUITE_P(
    Meniscus, PappusTest,
    ::testing::Values(PappusCase{"constant",
                                 make(180, {10, 0, 0}, {20, 0, 0}, {2, 0, 0}, {6, 0, 0})},
                      PappusCase{"typical", typical()},
                      PappusCase{"full_ring_varying", make(360, {12, 0.5, -0.05}, {20, 1.2, -0.15},
                                                           {0, 0.2, 0}, {5, 0.4, -0.05})},
                      PappusCase{"knife_edge_narrow",
                                 make(90, {25, -2, 0.5}, {28, -1, 0.4}, {0, 0, 0}, {4, 1, -0.3})},
                      PappusCase{"mirrored_oblique", rotated_typical()}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Meniscus, InsideMatchesTheSection) {
  const MeniscusParams m = rotated_typical();
  auto shape = make_params_shape(m);
  const double T = m.angle_rad();
  for (double tau : {0.01, 0.3, 0.77, 0.99}) {
    const double t = tau * T;
    const double ri = quadratic(m.r_inner.data(), t), ro = quadratic(m.r_outer.data(), t);
    const double hi = quadratic(m.h_inner.data(), t), ho = quadratic(m.h_outer.data(), t);
    auto world = [&](double r, double h) {
      return m.frame.to_world({r * std::cos(t), r * std::sin(t), h});
    };
    const double rm = 0.5 * (ri + ro), hm = 0.5 * (hi + 0.5 * (ho - hi));
    EXPECT_TRUE(shape->inside(world(rm, hm)));
    EXPECT_LT(shape->level(world(rm, hm)), 0);
    EXPECT_FALSE(shape->inside(world(ri - 0.01, hm)));
    EXPECT_FALSE(shape->inside(world(ro + 0.01, hm)));
    EXPECT_FALSE(shape->inside(world(rm, -0.01)));
    EXPECT_FALSE(shape->inside(world(rm, 0.5 * (hi + ho) + 0.01)));
    EXPECT_GT(shape->level(world(ro + 0.5, hm)), 0);
    EXPECT_NEAR(shape->level(world(ro + 0.5, hm)), 0.5, 1e-9);
  }
  // Beyond the horns.
  const double ro0 = quadratic(m.r_outer.data(), 0.0);
  EXPECT_FALSE(shape->inside(m.frame.to_world({ro0 - 1, -0.05, 1})));
  EXPECT_TRUE(shape->inside(m.frame.to_world({ro0 - 1, 0.05, 1})));
}

TEST(Meniscus, LevelSignAgreesWithInsideAndBoundsContain) {
  const MeniscusParams m = rotated_typical();
  auto shape = make_params_shape(m);
  const Box b = shape->bounds();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  int in = 0;
  for (int i = 0; i < 200000; ++i) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = b.lo[k] - 1 + u(rng) * (b.hi[k] - b.lo[k] + 2);
    const double l = shape->level(p);
    if (std::fabs(l) < 1e-9) continue;
    const bool ins = shape->inside(p);
    in += ins;
    EXPECT_EQ(ins, l < 0) << p.transpose();
    if (ins) {
      EXPECT_TRUE((p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all());
    }
  }
  EXPECT_GT(in, 1000);
}

}  // namespace
}  // namespace voxmesh::templates
