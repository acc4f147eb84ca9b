#include "voxmesh/templates/meniscus.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace voxmesh::templates {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

std::string fmt(double x, const char* spec = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof(buf), spec, x);
  return buf;
}

std::string angle_phrase(double t) {
  return "t = " + fmt(t, "%.4g") + " rad (" + fmt(t * 180.0 / M_PI, "%.4g") + " deg)";
}

// The minimum of q(t) = a + b t + c t^2 over [0, T] and where it is attained: at an end
// or, for c > 0, at the vertex t* = -b / (2c) when it lies inside. Exact, no sampling.
std::pair<double, double> quadratic_minimum(const std::array<double, 3>& q, double T) {
  std::pair<double, double> best{quadratic(q.data(), 0.0), 0.0};
  const double qt = quadratic(q.data(), T);
  if (qt < best.first) best = {qt, T};
  if (q[2] > 0) {
    const double ts = -q[1] / (2.0 * q[2]);
    if (ts > 0 && ts < T) {
      const double qs = quadratic(q.data(), ts);
      if (qs < best.first) best = {qs, ts};
    }
  }
  return best;
}

Status shape_error(const std::string& message) {
  return Status::error(ErrorCode::kInvalidArgument, message);
}

}  // namespace

Status MeniscusParams::validate() const {
  if (!std::isfinite(angle_deg) || !(angle_deg > 0) || angle_deg > 360) {
    return shape_error("angle_deg: Theta must satisfy 0 < Theta <= 360 degrees, got " +
                       fmt(angle_deg));
  }
  const std::array<std::pair<const char*, const std::array<double, 3>*>, 4> all = {
      {{"r_inner", &r_inner}, {"r_outer", &r_outer}, {"h_inner", &h_inner}, {"h_outer", &h_outer}}};
  for (const auto& [key, q] : all) {
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite((*q)[i])) {
        return shape_error(std::string(key) + "[" + std::to_string(i) + "]: not a finite number");
      }
    }
  }
  const double T = angle_rad();
  auto [ri_min, ri_at] = quadratic_minimum(r_inner, T);
  if (!(ri_min > 0)) {
    return shape_error("r_inner: r_inner(t) = " + fmt(ri_min) + " mm <= 0 at " +
                       angle_phrase(ri_at));
  }
  // r_outer - r_inner is a quadratic too: its coefficients are the differences.
  const std::array<double, 3> width = {r_outer[0] - r_inner[0], r_outer[1] - r_inner[1],
                                       r_outer[2] - r_inner[2]};
  auto [w_min, w_at] = quadratic_minimum(width, T);
  if (!(w_min > 0)) {
    return shape_error("r_inner, r_outer: r_inner >= r_outer (r_outer - r_inner = " + fmt(w_min) +
                       " mm) at " + angle_phrase(w_at));
  }
  auto [hi_min, hi_at] = quadratic_minimum(h_inner, T);
  if (!(hi_min >= 0)) {
    return shape_error("h_inner: h_inner(t) = " + fmt(hi_min) + " mm < 0 at " +
                       angle_phrase(hi_at));
  }
  auto [ho_min, ho_at] = quadratic_minimum(h_outer, T);
  if (!(ho_min > 0)) {
    return shape_error("h_outer: h_outer(t) = " + fmt(ho_min) + " mm <= 0 at " +
                       angle_phrase(ho_at));
  }
  return frame.validate();
}

std::array<double, kMeniscusParameterCount> meniscus_parameter_vector(const MeniscusParams& m) {
  std::array<double, kMeniscusParameterCount> x{};
  x[0] = m.angle_rad();
  for (int i = 0; i < 3; ++i) {
    x[1 + i] = m.r_inner[i];
    x[4 + i] = m.r_outer[i];
    x[7 + i] = m.h_inner[i];
    x[10 + i] = m.h_outer[i];
  }
  return x;
}

void set_meniscus_parameter_vector(const std::array<double, kMeniscusParameterCount>& x,
                                   MeniscusParams* m) {
  m->angle_deg = x[0] * 180.0 / M_PI;
  for (int i = 0; i < 3; ++i) {
    m->r_inner[i] = x[1 + i];
    m->r_outer[i] = x[4 + i];
    m->h_inner[i] = x[7 + i];
    m->h_outer[i] = x[10 + i];
  }
}

double meniscus_first_moment(const MeniscusParams& m, double t) {
  const double ri = quadratic(m.r_inner.data(), t);
  const double ro = quadratic(m.r_outer.data(), t);
  const double hi = quadratic(m.h_inner.data(), t);
  const double ho = quadratic(m.h_outer.data(), t);
  // Integral of r over the trapezoid {ri <= r <= ro, 0 <= h <= hi + (r - ri)/(ro - ri) (ho - hi)}:
  //   hi (ro^2 - ri^2) / 2 + (ho - hi)/(ro - ri) * integral of r (r - ri) dr over [ri, ro],
  // and the last integral is (ro - ri)^2 (2 ro + ri) / 6.
  return hi * (ro * ro - ri * ri) / 2.0 + (ho - hi) * (ro - ri) * (2.0 * ro + ri) / 6.0;
}

double meniscus_volume_pappus(const MeniscusParams& m) {
  // 4-point Gauss-Legendre on [0, Theta]: exact for polynomials of degree <= 7; M(t) has
  // degree 6.
  static const double kNodes[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                   0.8611363115940526};
  static const double kWeights[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                     0.3478548451374538};
  const double T = m.angle_rad();
  double v = 0;
  for (int i = 0; i < 4; ++i) {
    const double t = 0.5 * T * (kNodes[i] + 1.0);
    v += kWeights[i] * meniscus_first_moment(m, t);
  }
  return 0.5 * T * v;
}

namespace {

class MeniscusShape final : public Shape {
 public:
  explicit MeniscusShape(const MeniscusParams& m) : m_(m), theta_(m.angle_rad()) {
    full_ring_ = theta_ >= kTwoPi * (1.0 - 1e-12);
    compute_bounds();
  }

  bool inside(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d p = m_.frame.to_local(world);
    if (p.z() < 0) return false;
    const double t = angle_of(p);
    if (t > theta_) return false;
    const double r = std::hypot(p.x(), p.y());
    const double ri = quadratic(m_.r_inner.data(), t);
    const double ro = quadratic(m_.r_outer.data(), t);
    if (r < ri || r > ro) return false;
    const double hi = quadratic(m_.h_inner.data(), t);
    const double ho = quadratic(m_.h_outer.data(), t);
    return p.z() <= hi + (r - ri) / (ro - ri) * (ho - hi);
  }

  // The max of signed distances (or distance-like functions with unit gradient across
  // their zero set) to the bounding surfaces of the section at the point's angle, and
  // the distance to the nearer horn half-plane. Exactly zero on the boundary, negative
  // inside, and (up to the t-dependence of the rims) no larger than the distance to the
  // boundary, so measure_shape can use it to size its steps.
  double level(const Eigen::Vector3d& world) const override {
    const Eigen::Vector3d p = m_.frame.to_local(world);
    const double phi = angle_of(p);
    const double r = std::hypot(p.x(), p.y());
    double t = phi;
    double d_angle = -1e300;
    if (!full_ring_) {
      if (phi <= theta_) {
        d_angle = -half_plane_distance(r, std::min(phi, theta_ - phi));
      } else {
        // Outside the wedge: the nearer horn.
        const double to_end = phi - theta_;
        const double to_start = kTwoPi - phi;
        d_angle = half_plane_distance(r, std::min(to_end, to_start));
        t = to_end <= to_start ? theta_ : 0.0;
      }
    }
    const double ri = quadratic(m_.r_inner.data(), t);
    const double ro = quadratic(m_.r_outer.data(), t);
    const double hi = quadratic(m_.h_inner.data(), t);
    const double ho = quadratic(m_.h_outer.data(), t);
    const double slope = (ho - hi) / (ro - ri);
    const double top = hi + (r - ri) * slope;
    double d = std::max({ri - r, r - ro, -p.z(), (p.z() - top) / std::sqrt(1.0 + slope * slope)});
    return std::max(d, d_angle);
  }

  Box bounds() const override { return bounds_; }

 private:
  // Distance from a point at radius r to a half-plane through the axis at angle dphi.
  static double half_plane_distance(double r, double dphi) {
    return dphi < M_PI / 2 ? r * std::sin(dphi) : r;
  }

  // The angle from u towards v in [0, 2 pi).
  static double angle_of(const Eigen::Vector3d& p) {
    double a = std::atan2(p.y(), p.x());
    if (a < 0) a += kTwoPi;
    if (a >= kTwoPi) a = 0;
    return a;
  }

  // The world box of the sections at densely sampled angles, padded by the largest sagitta
  // between samples (the rims are smooth curves of radius <= r_max) and a little more.
  void compute_bounds() {
    const int n = 1440;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
    double r_max = 0, h_max = 0;
    for (int i = 0; i <= n; ++i) {
      const double t = theta_ * i / n;
      const double ri = quadratic(m_.r_inner.data(), t);
      const double ro = quadratic(m_.r_outer.data(), t);
      const double hin = quadratic(m_.h_inner.data(), t);
      const double hout = quadratic(m_.h_outer.data(), t);
      r_max = std::max(r_max, ro);
      h_max = std::max({h_max, hin, hout});
      const double c = std::cos(t), s = std::sin(t);
      for (const auto& [r, h] :
           {std::pair{ri, 0.0}, std::pair{ro, 0.0}, std::pair{ro, hout}, std::pair{ri, hin}}) {
        const Eigen::Vector3d w = m_.frame.to_world({r * c, r * s, h});
        lo = lo.cwiseMin(w);
        hi = hi.cwiseMax(w);
      }
    }
    // The radius may also vary between samples: pad by the sagitta of the angular step
    // plus a relative margin covering the change of the quadratics over one step.
    const double dt = theta_ / n;
    const double pad = r_max * (1.0 - std::cos(dt)) + 1e-3 * (r_max + h_max) + 1e-6;
    bounds_.lo = lo.array() - pad;
    bounds_.hi = hi.array() + pad;
  }

  MeniscusParams m_;
  double theta_;
  bool full_ring_ = false;
  Box bounds_;
};

}  // namespace

std::unique_ptr<Shape> make_params_shape(const MeniscusParams& m) {
  return std::make_unique<MeniscusShape>(m);
}

}  // namespace voxmesh::templates
