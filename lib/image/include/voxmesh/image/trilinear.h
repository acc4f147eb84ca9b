// Trilinear interpolation of a ScalarImage at a physical point, templated on the scalar
// type so that Ceres' automatic differentiation (ceres::Jet) sees the derivative of the
// value with respect to the point: Ceres has no 3-D interpolator of its own.
//
// The point (mm, LPS) goes to a continuous index through the geometry's matrices
// (c = (D diag(spacing))^-1 (p - origin), voxel centres at integers, geometry.h). The cell
// (i, j, k) = floor(c) is chosen from the scalar part only (a Jet's value), while the
// weights f = c - floor(c) keep their derivative parts, so
//     v(c) = sum over the 8 corners of prod_a (f_a or 1 - f_a) * value(corner)
// is differentiated exactly inside each cell (the gradient jumps across cell faces, where
// trilinear interpolation is only C0).
//
// Border: c is clamped to [0, n_a - 1] on every axis first, so a point outside the grid
// takes the value of the nearest point of the grid's box of voxel centres, and the
// derivative along a clamped axis is zero there. Callers that need a useful gradient
// outside (the distance maps of templates/fit_params.h) pad the image so their points
// stay inside.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "voxmesh/image/scalar_image.h"

namespace voxmesh::image {

// The value part of a scalar: the number itself, or the `a` member of a ceres::Jet
// (recursively, for nested Jets), without including Ceres here.
inline double scalar_part(double x) { return x; }
template <typename J>
double scalar_part(const J& jet) {
  return scalar_part(jet.a);
}

// A value and its derivatives along three directions: the little of a Jet that
// TrilinearField::operator() needs, for callers without Ceres.
struct Dual3 {
  double a = 0;
  double v[3] = {0, 0, 0};
  Dual3() = default;
  explicit Dual3(double value) : a(value) {}
  Dual3(double value, int axis) : a(value) { v[axis] = 1; }
  friend Dual3 operator+(const Dual3& x, const Dual3& y) {
    Dual3 r(x.a + y.a);
    for (int i = 0; i < 3; ++i) r.v[i] = x.v[i] + y.v[i];
    return r;
  }
  friend Dual3 operator-(const Dual3& x, const Dual3& y) {
    Dual3 r(x.a - y.a);
    for (int i = 0; i < 3; ++i) r.v[i] = x.v[i] - y.v[i];
    return r;
  }
  friend Dual3 operator*(const Dual3& x, const Dual3& y) {
    Dual3 r(x.a * y.a);
    for (int i = 0; i < 3; ++i) r.v[i] = x.a * y.v[i] + x.v[i] * y.a;
    return r;
  }
  friend Dual3 operator*(const Dual3& x, double s) {
    Dual3 r(x.a * s);
    for (int i = 0; i < 3; ++i) r.v[i] = x.v[i] * s;
    return r;
  }
};

// The trilinear blend of the 8 corner values at(di, dj, dk) (each 0 or 1) of a cell with
// the fractional coordinates f (3 values in [0, 1]), for any scalar type T.
template <typename T, typename At>
T trilinear_blend(const T* f, const At& at) {
  const T one(1.0);
  const T c00 = (one - f[0]) * at(0, 0, 0) + f[0] * at(1, 0, 0);
  const T c10 = (one - f[0]) * at(0, 1, 0) + f[0] * at(1, 1, 0);
  const T c01 = (one - f[0]) * at(0, 0, 1) + f[0] * at(1, 0, 1);
  const T c11 = (one - f[0]) * at(0, 1, 1) + f[0] * at(1, 1, 1);
  const T c0 = (one - f[1]) * c00 + f[1] * c10;
  const T c1 = (one - f[1]) * c01 + f[1] * c11;
  return (one - f[2]) * c0 + f[2] * c1;
}

class TrilinearField {
 public:
  // `image` must outlive the field (it is referenced, not copied).
  explicit TrilinearField(const image::ScalarImage& image)
      : image_(&image),
        physical_to_index_(image.geometry().index_to_physical_matrix().inverse()),
        origin_(image.geometry().origin()) {}

  const image::ScalarImage& image() const { return *image_; }

  // The interpolated value at the physical point `world` (3 values, mm).
  template <typename T>
  T operator()(const T* world) const {
    T c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = T(physical_to_index_(a, 0)) * (world[0] - T(origin_[0])) +
             T(physical_to_index_(a, 1)) * (world[1] - T(origin_[1])) +
             T(physical_to_index_(a, 2)) * (world[2] - T(origin_[2]));
    }
    std::int64_t cell[3];
    T f[3];
    for (int a = 0; a < 3; ++a) {
      const std::int64_t n = image_->size()[a];
      const double hi = static_cast<double>(n - 1);
      if (scalar_part(c[a]) <= 0.0) {
        c[a] = T(0.0);  // clamped: constant outside, zero derivative along this axis
      } else if (scalar_part(c[a]) >= hi) {
        c[a] = T(hi);
      }
      // The lower corner, at most n - 2 so that the upper one exists (n = 1: the only
      // voxel, weight 0 on the missing neighbour).
      cell[a] = std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(scalar_part(c[a]))),
                                       std::max<std::int64_t>(n - 2, 0));
      f[a] = c[a] - T(static_cast<double>(cell[a]));
    }
    const auto at = [&](int di, int dj, int dk) {
      const std::int64_t i = std::min<std::int64_t>(cell[0] + di, image_->size()[0] - 1);
      const std::int64_t j = std::min<std::int64_t>(cell[1] + dj, image_->size()[1] - 1);
      const std::int64_t k = std::min<std::int64_t>(cell[2] + dk, image_->size()[2] - 1);
      return static_cast<double>(image_->at(i, j, k));
    };
    return trilinear_blend(f, at);
  }

  double value(const Eigen::Vector3d& world) const { return (*this)(world.data()); }

  // The value and, when `gradient` is not null, its exact cell-wise gradient (mm^-1 times
  // the image's unit, 3 values) at `world`: operator() evaluated on a forward-mode dual
  // number, so it is the same function the Jets differentiate (zero along clamped axes).
  double value_and_gradient(const double* world, double* gradient) const {
    if (gradient == nullptr) return (*this)(world);
    const Dual3 x[3] = {Dual3(world[0], 0), Dual3(world[1], 1), Dual3(world[2], 2)};
    const Dual3 v = (*this)(x);
    for (int a = 0; a < 3; ++a) gradient[a] = v.v[a];
    return v.a;
  }

 private:
  const image::ScalarImage* image_;
  Eigen::Matrix3d physical_to_index_;
  Eigen::Vector3d origin_;
};

}  // namespace voxmesh::image
