#include "voxmesh/templates/fit_params.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/image/trilinear.h"
#include "voxmesh/itk/distance_map.h"
#include "voxmesh/templates/parameters.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::templates {

using image::scalar_part;
using image::TrilinearField;
using itk_bridge::DistanceMapOptions;
using itk_bridge::label_box;
using itk_bridge::LabelBox;
using itk_bridge::signed_distance_map;

namespace {

constexpr int kP = kMeniscusParameterCount;
constexpr double kTwoPi = 2.0 * M_PI;
// Validity margins of the penalties (mm): the fit keeps r_outer - r_inner and h_outer
// above these at the checked angles (validate() asks only for > 0).
constexpr double kMinWidth = 0.5;
constexpr double kMinHeight = 0.3;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// The pose, world = o + t + s R(omega) F q: F, o fixed (the candidate's frame), omega, t,
// s the unknowns.
template <typename T>
void pose_point(const Mat3& axes, const Vec3& origin, const T* omega, const T* t, const T* s,
                const Eigen::Matrix<T, 3, 1>& local, T* world) {
  T q[3];
  for (int a = 0; a < 3; ++a) {
    q[a] = T(axes(a, 0)) * local[0] + T(axes(a, 1)) * local[1] + T(axes(a, 2)) * local[2];
  }
  T rq[3];
  ceres::AngleAxisRotatePoint(omega, q, rq);
  for (int a = 0; a < 3; ++a) world[a] = T(origin[a]) + t[a] + s[0] * rq[a];
}

// The inverse: the local point of a world point.
template <typename T>
Eigen::Matrix<T, 3, 1> unpose_point(const Mat3& axes, const Vec3& origin, const T* omega,
                                    const T* t, const T* s, const Vec3& world) {
  T d[3];
  for (int a = 0; a < 3; ++a) d[a] = (T(world[a]) - T(origin[a]) - t[a]) / s[0];
  const T minus_omega[3] = {-omega[0], -omega[1], -omega[2]};
  T q[3];
  ceres::AngleAxisRotatePoint(minus_omega, d, q);
  // F is orthonormal (possibly mirrored): F^-1 = F^T.
  Eigen::Matrix<T, 3, 1> local;
  for (int b = 0; b < 3; ++b) {
    local[b] = T(axes(0, b)) * q[0] + T(axes(1, b)) * q[1] + T(axes(2, b)) * q[2];
  }
  return local;
}

// The meniscus' signed distance in its cross-section at a local point (mm, negative
// inside): the largest of the signed distances to the lines of the trapezoid's four edges
// (exact inside the convex trapezoid, a lower bound of the distance outside) and, beyond
// the horns, the arc length to the nearer horn plane. Its sign is the exact inside test:
// negative or zero iff 0 <= angle <= Theta, r_inner <= r <= r_outer, 0 <= h <= top(r).
template <typename T>
T meniscus_section_level(const T* p, const Eigen::Matrix<T, 3, 1>& local) {
  using std::atan2;
  using std::sqrt;
  const T r = sqrt(local[0] * local[0] + local[1] * local[1] + T(1e-18));
  T angle = atan2(local[1], local[0]);
  if (scalar_part(angle) < 0) angle += T(kTwoPi);
  const T theta = p[0];
  T t = angle;
  T d_angle;
  if (scalar_part(angle) <= scalar_part(theta)) {
    const T to_start = r * angle, to_end = r * (theta - angle);
    d_angle = -(scalar_part(to_start) < scalar_part(to_end) ? to_start : to_end);
  } else {
    const T past_end = angle - theta, before_start = T(kTwoPi) - angle;
    if (scalar_part(past_end) < scalar_part(before_start)) {
      t = theta;
      d_angle = r * past_end;
    } else {
      t = T(0.0);
      d_angle = r * before_start;
    }
  }
  const T ri = quadratic(p + 1, t);
  const T ro = quadratic(p + 4, t);
  const T hi = quadratic(p + 7, t);
  const T ho = quadratic(p + 10, t);
  const T h = local[2];
  const T slope = (ho - hi) / (ro - ri);
  const T top = hi + (r - ri) * slope;
  T d = ri - r;
  const T candidates[4] = {r - ro, -h, (h - top) / sqrt(T(1.0) + slope * slope), d_angle};
  for (const T& c : candidates) {
    if (scalar_part(c) > scalar_part(d)) d = c;
  }
  return d;
}

// Family 1: the segmentation's signed distance at a template surface point.
struct SurfaceSampleCost {
  const TrilinearField* field;
  double tau, rho, eta, weight;
  Mat3 axes;
  Vec3 origin;
  template <typename T>
  bool operator()(const T* p, const T* omega, const T* t, const T* s, T* residual) const {
    const Eigen::Matrix<T, 3, 1> local = meniscus_local_point(p, tau, rho, eta);
    T world[3];
    pose_point(axes, origin, omega, t, s, local, world);
    residual[0] = T(weight) * (*field)(world);
    return true;
  }
};

// Family 2: the template's distance at a segmentation boundary point.
struct BoundaryPointCost {
  Vec3 point;
  double weight;
  Mat3 axes;
  Vec3 origin;
  template <typename T>
  bool operator()(const T* p, const T* omega, const T* t, const T* s, T* residual) const {
    const Eigen::Matrix<T, 3, 1> local = unpose_point(axes, origin, omega, t, s, point);
    residual[0] = T(weight) * meniscus_section_level(p, local);
    return true;
  }
};

// Family 3: penalties keeping the shape valid at one angle fraction.
struct ValidityCost {
  double tau, weight;
  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const T t = p[0] * T(tau);
    const T width = quadratic(p + 4, t) - quadratic(p + 1, t);
    const T hi = quadratic(p + 7, t);
    const T ho = quadratic(p + 10, t);
    const T ri = quadratic(p + 1, t);
    const auto below = [&](const T& x, double limit) {
      return scalar_part(x) < limit ? T(weight) * (T(limit) - x) : T(0.0);
    };
    residual[0] = below(width, kMinWidth);
    residual[1] = below(ho, kMinHeight);
    residual[2] = below(hi, 0.0);
    residual[3] = below(ri, kMinWidth);
    return true;
  }
};

struct Sample {
  double tau, rho, eta;
};

// Parametric points on the six surface parts, at cell centres of an n_t x n_s grid on the
// femoral, tibial, inner and outer faces and an n_s x n_s grid on each horn.
std::vector<Sample> surface_samples(int n_t, int n_s) {
  std::vector<Sample> out;
  const auto mid = [](int i, int n) { return (i + 0.5) / n; };
  for (int i = 0; i < n_t; ++i) {
    for (int j = 0; j < n_s; ++j) {
      const double tau = mid(i, n_t), x = mid(j, n_s);
      out.push_back({tau, x, 1.0});  // femoral
      out.push_back({tau, x, 0.0});  // tibial
      out.push_back({tau, 0.0, x});  // inner rim
      out.push_back({tau, 1.0, x});  // outer rim
    }
  }
  for (int i = 0; i < n_s; ++i) {
    for (int j = 0; j < n_s; ++j) {
      out.push_back({0.0, mid(i, n_s), mid(j, n_s)});  // horn at t = 0
      out.push_back({1.0, mid(i, n_s), mid(j, n_s)});  // horn at t = Theta
    }
  }
  return out;
}

// Volume-weighted centroid and covariance of the meniscus in its local coordinates:
// midpoint quadrature in (tau, rho, eta) with the Jacobian determinant of the parametric
// map (meniscus.h) by central differences.
void local_moments(const std::array<double, kP>& p, Vec3* centroid, Mat3* covariance) {
  const int n[3] = {72, 8, 6};
  const double h = 1e-5;
  double volume = 0;
  Vec3 sum = Vec3::Zero();
  Mat3 sum2 = Mat3::Zero();
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int k = 0; k < n[2]; ++k) {
        const double c[3] = {(i + 0.5) / n[0], (j + 0.5) / n[1], (k + 0.5) / n[2]};
        Mat3 jac;
        for (int a = 0; a < 3; ++a) {
          double lo[3] = {c[0], c[1], c[2]}, hi[3] = {c[0], c[1], c[2]};
          lo[a] -= h;
          hi[a] += h;
          jac.col(a) = (meniscus_local_point(p.data(), hi[0], hi[1], hi[2]) -
                        meniscus_local_point(p.data(), lo[0], lo[1], lo[2])) /
                       (2 * h);
        }
        const double dv = std::abs(jac.determinant()) / (n[0] * n[1] * n[2]);
        const Vec3 x = meniscus_local_point(p.data(), c[0], c[1], c[2]);
        volume += dv;
        sum += dv * x;
        sum2 += dv * x * x.transpose();
      }
    }
  }
  *centroid = sum / volume;
  *covariance = sum2 / volume - *centroid * centroid->transpose();
}

struct Candidate {
  std::string name;
  Frame frame;
  std::array<double, kP> p;
};

// Boundary face centres of the label (physical, mm): where a voxel of the label meets a
// voxel that is not (or the image's edge).
std::vector<Vec3> boundary_points(const image::LabelImage& seg, Label label, const LabelBox& box) {
  std::vector<Vec3> out;
  const auto& n = seg.size();
  const auto& g = seg.geometry();
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k) {
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j) {
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        if (seg.at(i, j, k) != label) continue;
        const std::int64_t ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          for (int dir = -1; dir <= 1; dir += 2) {
            std::int64_t nb[3] = {i, j, k};
            nb[a] += dir;
            const bool outside = nb[a] < 0 || nb[a] >= n[a];
            if (!outside && seg.at(nb[0], nb[1], nb[2]) == label) continue;
            Vec3 c(static_cast<double>(ijk[0]), static_cast<double>(ijk[1]),
                   static_cast<double>(ijk[2]));
            c[a] += 0.5 * dir;
            out.push_back(g.index_to_physical(c));
          }
        }
      }
    }
  }
  return out;
}

struct Problem {
  std::array<double, kP> p;
  double omega[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  double s = 1;
};

struct SolveOutcome {
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  std::string termination;
};

class MeniscusFitter {
 public:
  MeniscusFitter(const TrilinearField& field, std::vector<Vec3> points,
                 const FitParamsOptions& options, double loss_scale)
      : field_(field),
        points_(std::move(points)),
        options_(options),
        loss_scale_(loss_scale),
        samples_(surface_samples(options.angular_samples, options.section_samples)) {}

  SolveOutcome solve(const Candidate& c, int max_iterations, Problem* x) const {
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    const Mat3 axes = c.frame.axes();
    const Vec3 origin = c.frame.origin;
    const double w1 = 1.0 / std::sqrt(static_cast<double>(samples_.size()));
    for (const Sample& q : samples_) {
      auto* cost = new ceres::AutoDiffCostFunction<SurfaceSampleCost, 1, kP, 3, 3, 1>(
          new SurfaceSampleCost{&field_, q.tau, q.rho, q.eta, w1, axes, origin});
      problem.AddResidualBlock(cost, new ceres::CauchyLoss(loss_scale_ * w1), x->p.data(), x->omega,
                               x->t, &x->s);
    }
    if (!points_.empty() && options_.boundary_weight > 0) {
      const double w2 = std::sqrt(options_.boundary_weight / static_cast<double>(points_.size()));
      for (const Vec3& point : points_) {
        auto* cost = new ceres::AutoDiffCostFunction<BoundaryPointCost, 1, kP, 3, 3, 1>(
            new BoundaryPointCost{point, w2, axes, origin});
        problem.AddResidualBlock(cost, new ceres::CauchyLoss(loss_scale_ * w2), x->p.data(),
                                 x->omega, x->t, &x->s);
      }
    }
    const int n_validity = 16;
    for (int i = 0; i <= n_validity; ++i) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ValidityCost, 4, kP>(
                                   new ValidityCost{static_cast<double>(i) / n_validity, 10.0}),
                               nullptr, x->p.data());
    }
    problem.SetParameterLowerBound(x->p.data(), 0, 10.0 * M_PI / 180.0);
    problem.SetParameterUpperBound(x->p.data(), 0, kTwoPi);
    if (options_.pose == FitParamsOptions::Pose::kRigid) {
      problem.SetParameterBlockConstant(&x->s);
    } else {
      // For the meniscus the scale is the same as scaling the 12 lengths: r_outer's a
      // is held so the scale carries the overall size and the problem has no gauge
      // freedom (the scale would drift to a bound otherwise).
      problem.SetManifold(x->p.data(), new ceres::SubsetManifold(kP, {4}));
      problem.SetParameterLowerBound(&x->s, 0, 0.5);
      problem.SetParameterUpperBound(&x->s, 0, 2.0);
    }
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_QR;
    solver_options.max_num_iterations = max_iterations;
    solver_options.num_threads = options_.threads;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    SolveOutcome out;
    out.initial_cost = summary.initial_cost;
    out.final_cost = summary.final_cost;
    out.iterations = static_cast<int>(summary.iterations.size());
    out.termination = ceres::TerminationTypeToString(summary.termination_type);
    return out;
  }

 private:
  const TrilinearField& field_;
  std::vector<Vec3> points_;
  const FitParamsOptions& options_;
  double loss_scale_;
  std::vector<Sample> samples_;
};

// The fitted frame and parameters of a solved problem.
void apply_pose(const Candidate& c, const Problem& x, Frame* frame, std::array<double, kP>* p) {
  double rotation[9];
  ceres::AngleAxisToRotationMatrix(x.omega, rotation);  // column major
  const Mat3 r = Eigen::Map<const Mat3>(rotation);
  frame->origin = c.frame.origin + Vec3(x.t[0], x.t[1], x.t[2]);
  const Mat3 axes = r * c.frame.axes();
  frame->u = axes.col(0).normalized();
  frame->v = axes.col(1).normalized();
  frame->w = axes.col(2).normalized();
  *p = x.p;
  for (int q = 1; q < kP; ++q) (*p)[q] *= x.s;  // lengths; Theta stays
}

SurfaceDistance surface_distance(const TrilinearField& seg_field,
                                 const TrilinearField& template_field,
                                 const std::vector<Vec3>& seg_points,
                                 const std::array<double, kP>& p, const Frame& frame) {
  SurfaceDistance d;
  double sum = 0, sum2 = 0;
  const auto add = [&](double x) {
    x = std::abs(x);
    sum += x;
    sum2 += x * x;
    d.max = std::max(d.max, x);
    ++d.count;
  };
  for (const Sample& q : surface_samples(240, 16)) {
    add(seg_field.value(frame.to_world(meniscus_local_point(p.data(), q.tau, q.rho, q.eta))));
  }
  for (const Vec3& x : seg_points) add(template_field.value(x));
  if (d.count > 0) {
    d.mean = sum / static_cast<double>(d.count);
    d.rms = std::sqrt(sum2 / static_cast<double>(d.count));
  }
  return d;
}

// Grows the voxel index box [lo, hi] to hold the continuous index c plus one voxel.
void grow_index_box(const Vec3& c, std::array<std::int64_t, 3>* lo,
                    std::array<std::int64_t, 3>* hi) {
  for (int a = 0; a < 3; ++a) {
    (*lo)[a] = std::min((*lo)[a], static_cast<std::int64_t>(std::floor(c[a])) - 1);
    (*hi)[a] = std::max((*hi)[a], static_cast<std::int64_t>(std::ceil(c[a])) + 1);
  }
}

// The voxels [lo, hi] of grid g, clipped to g (lo, hi updated), as a grid of their own
// (same spacing and direction); `size` receives its size.
Result<image::ImageGeometry> clipped_sub_grid(const image::ImageGeometry& g,
                                              std::array<std::int64_t, 3>* lo,
                                              std::array<std::int64_t, 3>* hi,
                                              std::array<std::int64_t, 3>* size) {
  for (int a = 0; a < 3; ++a) {
    (*lo)[a] = std::max<std::int64_t>((*lo)[a], 0);
    (*hi)[a] = std::min<std::int64_t>((*hi)[a], g.size()[a] - 1);
    (*size)[a] = (*hi)[a] - (*lo)[a] + 1;
  }
  const Vec3 origin = g.index_to_physical(Vec3(
      static_cast<double>((*lo)[0]), static_cast<double>((*lo)[1]), static_cast<double>((*lo)[2])));
  return image::ImageGeometry::create(*size, g.spacing(), origin, g.direction());
}

// Dice of `t` voxelised (voxel centre inside) on the voxels [lo, hi] of the segmentation's
// grid, clipped to it, against `label`; the voxel counts of both sets, and optionally the
// template's voxels on that sub-grid.
Result<double> dice_in_box(const Template& t, const image::LabelImage& seg, Label label,
                           std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
                           long long* n_seg, long long* n_template,
                           image::LabelImage* template_mask) {
  std::array<std::int64_t, 3> size{};
  auto grid = clipped_sub_grid(seg.geometry(), &lo, &hi, &size);
  if (!grid) return grid.status();
  Template one = t;
  one.label = 1;
  auto voxels = voxelise({one}, *grid, VoxeliseOptions{});
  if (!voxels) return voxels.status();
  long long both = 0;
  *n_seg = 0;
  *n_template = 0;
  std::int64_t flat = 0;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i, ++flat) {
        const bool x = seg.at(lo[0] + i, lo[1] + j, lo[2] + k) == label;
        const bool y = voxels->image.labels()[flat] != 0;
        *n_seg += x;
        *n_template += y;
        both += x && y;
      }
    }
  }
  if (template_mask != nullptr) *template_mask = std::move(voxels->image);
  return *n_seg + *n_template == 0
             ? 0.0
             : 2.0 * static_cast<double>(both) / static_cast<double>(*n_seg + *n_template);
}

// Dice of the template voxelised on the segmentation's grid (voxel centre inside) against
// the label, over the union of the label's box and the template's index box (from dense
// surface samples, one voxel added), clipped to the image. `template_mask` (optional)
// receives the template's voxels on that grid.
Result<double> dice_on_grid(const image::LabelImage& seg, Label label, const LabelBox& box,
                            const MeniscusParams& side, const std::array<double, kP>& p,
                            const Frame& frame, long long* n_seg, long long* n_template,
                            image::LabelImage* template_mask) {
  const auto& g = seg.geometry();
  std::array<std::int64_t, 3> lo = box.lo, hi = box.hi;
  for (const Sample& q : surface_samples(240, 8)) {
    const Vec3 c =
        g.physical_to_index(frame.to_world(meniscus_local_point(p.data(), q.tau, q.rho, q.eta)));
    grow_index_box(c, &lo, &hi);
  }
  Template t;
  t.name = "fitted";
  t.label = 1;
  MeniscusParams m = side;
  m.frame = frame;
  set_meniscus_parameter_vector(p, &m);
  t.params = m;
  return dice_in_box(t, seg, label, lo, hi, n_seg, n_template, template_mask);
}

// The start candidates: the start as it is, then the principal-axes ones.
std::vector<Candidate> candidates(const MeniscusParams& m, const image::LabelImage& seg,
                                  Label label, const LabelBox& box, bool from_segmentation) {
  std::vector<Candidate> out;
  out.push_back({"start", m.frame, meniscus_parameter_vector(m)});
  if (!from_segmentation) return out;
  // The structure's moments (physical positions of its voxel centres).
  const auto& g = seg.geometry();
  Vec3 sum = Vec3::Zero();
  Mat3 sum2 = Mat3::Zero();
  double count = 0;
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k) {
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j) {
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        if (seg.at(i, j, k) != label) continue;
        const Vec3 x = g.index_to_physical(
            Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
        sum += x;
        sum2 += x * x.transpose();
        count += 1;
      }
    }
  }
  const Vec3 centroid = sum / count;
  const Mat3 covariance = sum2 / count - centroid * centroid.transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> seg_eigen(covariance);  // ascending eigenvalues
  Vec3 w = seg_eigen.eigenvectors().col(0);
  if (w.dot(m.frame.w) < 0) w = -w;
  // The template's own moments in its local coordinates.
  const std::array<double, kP> p0 = meniscus_parameter_vector(m);
  Vec3 c_local;
  Mat3 cov_local;
  local_moments(p0, &c_local, &cov_local);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> t_eigen(cov_local.topLeftCorner<2, 2>());
  const Eigen::Vector2d major = t_eigen.eigenvectors().col(1);
  const double beta = std::atan2(major.y(), major.x());
  // Scales matching the second moments: in the plane (radii) and along the axis (heights).
  const double in_plane_seg = seg_eigen.eigenvalues()[1] + seg_eigen.eigenvalues()[2];
  const double in_plane_t = cov_local(0, 0) + cov_local(1, 1);
  const double sigma_r = std::sqrt(in_plane_seg / in_plane_t);
  const double sigma_h = std::sqrt(seg_eigen.eigenvalues()[0] / cov_local(2, 2));
  std::array<double, kP> p = p0;
  for (int q = 1; q < 7; ++q) p[q] *= sigma_r;
  for (int q = 7; q < kP; ++q) p[q] *= sigma_h;
  const double handed = m.frame.mirrored() ? -1.0 : 1.0;
  const struct {
    const char* name;
    int axis;
    double sign;
  } choices[4] = {{"+major", 2, 1}, {"-major", 2, -1}, {"+middle", 1, 1}, {"-middle", 1, -1}};
  for (const auto& choice : choices) {
    Vec3 e = choice.sign * seg_eigen.eigenvectors().col(choice.axis);
    e = (e - e.dot(w) * w).normalized();
    const Vec3 n = handed * w.cross(e);
    Frame f;
    f.u = (std::cos(beta) * e - std::sin(beta) * n).normalized();
    f.v = (std::sin(beta) * e + std::cos(beta) * n).normalized();
    f.w = w;
    const Vec3 c_scaled(sigma_r * c_local.x(), sigma_r * c_local.y(), sigma_h * c_local.z());
    f.origin = centroid - f.axes() * c_scaled;
    out.push_back({choice.name, f, p});
  }
  return out;
}

// The generic path (any template type): the shape parameters of shape_parameters() and a
// rigid pose about the structure's centroid, world = c + t + R(omega) (x - c) applied by
// transformed(); residuals = the template's level() at the segmentation's boundary points
// (family 2 only: a generic Shape has no parametric surface points), Cauchy loss, central
// numeric derivatives (each evaluation rebuilds the shape).
struct GenericCost {
  const Template* start;
  const std::vector<Vec3>* points;
  Vec3 pivot;
  double weight;
  double loss_scale;
  int n_params;
  bool operator()(double const* const* blocks, double* residuals) const {
    Template t = *start;
    std::vector<double> values(blocks[0], blocks[0] + n_params);
    if (!set_shape_parameters(&t, values)) return false;  // an invalid shape: step refused
    double rotation[9];
    ceres::AngleAxisToRotationMatrix(blocks[1], rotation);
    Eigen::Affine3d pose = Eigen::Affine3d::Identity();
    pose.linear() = Eigen::Map<const Mat3>(rotation);
    pose.translation() =
        pivot + Vec3(blocks[2][0], blocks[2][1], blocks[2][2]) - pose.linear() * pivot;
    const std::unique_ptr<Shape> shape = make_shape(transformed(t, pose));
    // Cauchy's rho(l^2) = s^2 log(1 + l^2 / s^2) as a residual (sign(l) sqrt(rho)): the
    // same robust loss per point as the meniscus path, inside one residual block.
    for (std::size_t q = 0; q < points->size(); ++q) {
      const double l = shape->level((*points)[q]);
      const double r = loss_scale * std::sqrt(std::log1p((l * l) / (loss_scale * loss_scale)));
      residuals[q] = weight * (l < 0 ? -r : r);
    }
    return true;
  }
};

Result<FitParamsResult> fit_generic(const Template& start, const image::LabelImage& seg,
                                    Label label, const LabelBox& box,
                                    const std::vector<Vec3>& all_points,
                                    const std::vector<Vec3>& points, double loss_scale,
                                    const image::ScalarImage& sdf,
                                    const DistanceMapOptions& map_options,
                                    const FitParamsOptions& options) {
  const std::vector<ShapeParameter> parameters = shape_parameters(start);
  const int n = static_cast<int>(parameters.size());
  if (n == 0 || points.empty()) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "fit-params: nothing to fit (no shape parameters or no boundary points)");
  }
  std::vector<double> values(n);
  for (int i = 0; i < n; ++i) values[i] = parameters[i].value;
  double omega[3] = {0, 0, 0}, t[3] = {0, 0, 0};
  Vec3 pivot = Vec3::Zero();
  for (const Vec3& x : all_points) pivot += x;
  pivot /= static_cast<double>(all_points.size());
  const double w = 1.0 / std::sqrt(static_cast<double>(points.size()));
  auto* cost = new ceres::DynamicNumericDiffCostFunction<GenericCost, ceres::CENTRAL>(
      new GenericCost{&start, &points, pivot, w, loss_scale, n});
  cost->AddParameterBlock(n);
  cost->AddParameterBlock(3);
  cost->AddParameterBlock(3);
  cost->SetNumResiduals(static_cast<int>(points.size()));
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, values.data(), omega, t);
  for (int i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(values.data(), i, parameters[i].lower);
    problem.SetParameterUpperBound(values.data(), i, parameters[i].upper);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.threads;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);

  FitParamsResult result;
  result.candidate = "start";
  Template fitted = start;
  VOXMESH_RETURN_IF_ERROR(set_shape_parameters(&fitted, values));
  double rotation[9];
  ceres::AngleAxisToRotationMatrix(omega, rotation);
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  pose.linear() = Eigen::Map<const Mat3>(rotation);
  pose.translation() = pivot + Vec3(t[0], t[1], t[2]) - pose.linear() * pivot;
  result.fitted = transformed(fitted, pose);
  result.iterations = static_cast<int>(summary.iterations.size());
  result.termination = ceres::TerminationTypeToString(summary.termination_type);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;

  // Dice over the union of the label's box and the template's bounds, on seg's grid.
  const auto dice_of_template = [&](const Template& tt, long long* n_seg, long long* n_tpl,
                                    image::LabelImage* mask_out) -> Result<double> {
    const auto& g = seg.geometry();
    const Box b = make_shape(tt)->bounds();
    std::array<std::int64_t, 3> lo = box.lo, hi = box.hi;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 x((corner & 1) ? b.hi.x() : b.lo.x(), (corner & 2) ? b.hi.y() : b.lo.y(),
                   (corner & 4) ? b.hi.z() : b.lo.z());
      const Vec3 c = g.physical_to_index(x);
      grow_index_box(c, &lo, &hi);
    }
    return dice_in_box(tt, seg, label, lo, hi, n_seg, n_tpl, mask_out);
  };
  image::LabelImage mask;
  auto dice =
      dice_of_template(result.fitted, &result.segmentation_voxels, &result.template_voxels, &mask);
  if (!dice) return dice.status();
  result.dice = *dice;
  long long a = 0, b = 0;
  auto initial = dice_of_template(start, &a, &b, nullptr);
  if (!initial) return initial.status();
  result.initial_dice = *initial;
  // Surface distance: each side's boundary face centres in the other's distance map.
  auto template_sdf = signed_distance_map(mask, 1, map_options);
  if (template_sdf) {
    const TrilinearField seg_field(sdf), template_field(template_sdf.value());
    const LabelBox mask_box = label_box(mask, 1);
    double sum = 0, sum2 = 0;
    const auto add = [&](double x) {
      x = std::abs(x);
      sum += x;
      sum2 += x * x;
      result.distance.max = std::max(result.distance.max, x);
      ++result.distance.count;
    };
    for (const Vec3& x : boundary_points(mask, 1, mask_box)) add(seg_field.value(x));
    for (const Vec3& x : all_points) add(template_field.value(x));
    result.distance.mean = sum / static_cast<double>(result.distance.count);
    result.distance.rms = std::sqrt(sum2 / static_cast<double>(result.distance.count));
  } else if (template_sdf.status().code() != ErrorCode::kEmptyLabels) {
    return template_sdf.status();
  }
  return result;
}

}  // namespace

Status FitParamsOptions::validate() const {
  const auto bad = [](const std::string& what) {
    return Status::error(ErrorCode::kInvalidArgument, "fit-params: " + what);
  };
  if (max_iterations < 1) return bad("max iterations must be >= 1");
  if (!std::isfinite(loss_scale_mm) || loss_scale_mm < 0) {
    return bad("loss scale must be >= 0 mm (0: one voxel)");
  }
  if (angular_samples < 4) return bad("angular samples must be >= 4");
  if (section_samples < 2) return bad("section samples must be >= 2");
  if (boundary_points < 0) return bad("boundary points must be >= 0");
  if (!std::isfinite(boundary_weight) || boundary_weight < 0) {
    return bad("boundary weight must be >= 0");
  }
  if (threads < 1) return bad("threads must be >= 1");
  DistanceMapOptions map_options;
  map_options.margin_mm = margin_mm;
  return map_options.validate();
}

Result<FitParamsResult> fit_template_parameters(const Template& start, const image::LabelImage& seg,
                                                Label label, const FitParamsOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const auto clock_start = std::chrono::steady_clock::now();
  const LabelBox box = label_box(seg, label);
  if (box.count == 0) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "label " + std::to_string(label) + " is not in the segmentation");
  }
  DistanceMapOptions map_options;
  map_options.margin_mm = options.margin_mm;
  auto sdf = signed_distance_map(seg, label, map_options);
  if (!sdf) return sdf.status();
  const TrilinearField field(sdf.value());

  const std::vector<Vec3> all_points = boundary_points(seg, label, box);
  std::vector<Vec3> points;
  if (options.boundary_points > 0) {
    const std::size_t stride = std::max<std::size_t>(
        1, all_points.size() / static_cast<std::size_t>(options.boundary_points));
    for (std::size_t q = 0; q < all_points.size(); q += stride) points.push_back(all_points[q]);
  }
  const double loss_scale =
      options.loss_scale_mm > 0 ? options.loss_scale_mm : seg.geometry().spacing().maxCoeff();
  const auto* meniscus = std::get_if<MeniscusParams>(&start.params);
  if (meniscus == nullptr || options.generic) {
    auto generic = fit_generic(start, seg, label, box, all_points, points, loss_scale, *sdf,
                               map_options, options);
    if (generic) {
      generic->seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
    }
    return generic;
  }
  VOXMESH_RETURN_IF_ERROR(meniscus->validate());
  const MeniscusFitter fitter(field, points, options, loss_scale);

  // A short solve per candidate; the lowest cost goes on.
  const std::vector<Candidate> cands =
      candidates(*meniscus, seg, label, box, options.initialise_from_segmentation);
  int iterations = 0;
  std::size_t best = 0;
  Problem best_x;
  double best_cost = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < cands.size(); ++c) {
    Problem x;
    x.p = cands[c].p;
    const SolveOutcome o = fitter.solve(cands[c], std::min(20, options.max_iterations), &x);
    iterations += o.iterations;
    if (o.final_cost < best_cost) {
      best_cost = o.final_cost;
      best = c;
      best_x = x;
    }
  }
  const Candidate& chosen = cands[best];
  FitParamsResult result;
  result.candidate = chosen.name;
  const SolveOutcome final_outcome = fitter.solve(chosen, options.max_iterations, &best_x);
  iterations += final_outcome.iterations;

  Frame frame;
  std::array<double, kP> p{};
  apply_pose(chosen, best_x, &frame, &p);
  result.fitted = start;
  auto& fitted = std::get<MeniscusParams>(result.fitted.params);
  fitted.frame = frame;
  set_meniscus_parameter_vector(p, &fitted);
  if (Status valid = fitted.validate(); !valid) {
    return Status::error(ErrorCode::kInternal,
                         "fit-params: the fitted meniscus is invalid: " + valid.message());
  }
  result.scale = best_x.s;
  result.iterations = iterations;
  result.termination = final_outcome.termination;
  result.initial_cost = final_outcome.initial_cost;
  result.final_cost = final_outcome.final_cost;

  // Dice on the segmentation's own grid, over the union of the label's box and the
  // template's (voxels of the template beyond the image do not exist on that grid).
  image::LabelImage fitted_mask;
  auto dice = dice_on_grid(seg, label, box, *meniscus, p, frame, &result.segmentation_voxels,
                           &result.template_voxels, &fitted_mask);
  if (!dice) return dice.status();
  result.dice = *dice;
  {
    Frame f0;
    std::array<double, kP> p0{};
    Problem x0;
    x0.p = chosen.p;
    apply_pose(chosen, x0, &f0, &p0);
    long long a = 0, b = 0;
    auto initial = dice_on_grid(seg, label, box, *meniscus, p0, f0, &a, &b, nullptr);
    if (!initial) return initial.status();
    result.initial_dice = *initial;
  }
  auto template_sdf = signed_distance_map(fitted_mask, 1, map_options);
  if (template_sdf) {
    const TrilinearField template_field(template_sdf.value());
    result.distance = surface_distance(field, template_field, all_points, p, frame);
  } else if (template_sdf.status().code() != ErrorCode::kEmptyLabels) {
    return template_sdf.status();
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  return result;
}

}  // namespace voxmesh::templates
