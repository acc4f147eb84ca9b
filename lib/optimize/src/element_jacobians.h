// Corner edge matrices and Gauss-point Jacobians of the volume cell types, templated on
// the scalar (double for measuring, ceres::Jet for the AutoDiff cost functions).
//
// Node order is VTK's (mesh/cell_type.h). A corner's edge matrix has the columns
// p[b] - p[a], p[c] - p[a], p[d] - p[a] of its corner frame (a; b, c, d) from the cell
// table: right-handed, so det > 0, in a positive cell. These are the frames and signs of
// quality::hex_metrics (the tests compare the numbers).
//
// Tetrahedron: the element is affine, so every corner's edge matrix is the first one times
// a fixed permutation-like matrix: one determinant and one mean ratio describe the whole
// element (T = A W^-1 is the Jacobian of the affine map from the regular tet, the same at
// every corner). Hexahedron: the 8 corners and the 2x2x2 Gauss points of the trilinear map
// x(r,s,t) on [-1,1]^3, scaled by 2 so that a cube of edge h has det h^3 at both kinds of
// samples (the raw Gauss Jacobian of hex_metrics is this / 8). Wedge and pyramid: the
// corners of their frames.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::optimize::detail {

template <class T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

template <class T>
T det3(const Mat3<T>& m) {
  return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
         m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
         m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

// Columns x[f[1]] - x[f[0]], x[f[2]] - x[f[0]], x[f[3]] - x[f[0]]; x: one pointer per node.
template <class T>
Mat3<T> corner_matrix(const T* const* x, const int* f) {
  Mat3<T> m;
  for (int c = 0; c < 3; ++c) {
    for (int d = 0; d < 3; ++d) m(d, c) = x[f[c + 1]][d] - x[f[0]][d];
  }
  return m;
}

// Number of corner samples with their own matrix (a tet has one, see above).
constexpr int num_corner_samples(mesh::CellType t) {
  return t == mesh::CellType::kTetrahedron ? 1 : mesh::cell_info(t).num_corner_frames;
}
constexpr int num_gauss_samples(mesh::CellType t) { return mesh::cell_info(t).trilinear ? 8 : 0; }

template <class T>
Mat3<T> corner_sample(mesh::CellType t, const T* const* x, int i) {
  return corner_matrix(x, mesh::cell_info(t).corner_frames[i]);
}

// 2 x the Jacobian d x / d(r, s, t) of the trilinear hexahedron at Gauss point g (0..7,
// the sign pattern of node g times 1/sqrt(3)).
template <class T>
Mat3<T> hex_gauss_sample(const T* const* x, int g) {
  static constexpr double kSign[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                         {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  const double q = 1.0 / std::sqrt(3.0);
  const double r = kSign[g][0] * q, s = kSign[g][1] * q, u = kSign[g][2] * q;
  Mat3<T> m = Mat3<T>::Constant(T(0));
  for (int i = 0; i < 8; ++i) {
    const double sr = kSign[i][0], ss = kSign[i][1], su = kSign[i][2];
    // d N_i / d(r, s, u) x 2 (N_i = (1 + sr r)(1 + ss s)(1 + su u) / 8).
    const double dr = sr * (1 + ss * s) * (1 + su * u) / 4;
    const double ds = ss * (1 + sr * r) * (1 + su * u) / 4;
    const double du = su * (1 + sr * r) * (1 + ss * s) / 4;
    for (int d = 0; d < 3; ++d) {
      m(d, 0) += dr * x[i][d];
      m(d, 1) += ds * x[i][d];
      m(d, 2) += du * x[i][d];
    }
  }
  return m;
}

// The inverse of the ideal corner matrix W (unit edges) of each type, for the mean ratio
// of T = A W^-1: regular tet; unit cube corner (W = I); wedge corner: two triangle edges
// at 60 degrees and the vertical edge; pyramid base corner of the all-edges-equal
// pyramid (apex at height 1/sqrt(2) over the square's centre).
inline Mat3<double> ideal_corner_inverse(mesh::CellType t) {
  Mat3<double> w = Mat3<double>::Identity();
  const double s3 = std::sqrt(3.0);
  switch (t) {
    case mesh::CellType::kTetrahedron:
      w << 1, 0.5, 0.5, 0, s3 / 2, s3 / 6, 0, 0, std::sqrt(2.0 / 3.0);
      break;
    case mesh::CellType::kWedge:
      w << 1, 0.5, 0, 0, s3 / 2, 0, 0, 0, 1;
      break;
    case mesh::CellType::kPyramid:
      w << 1, 0, 0.5, 0, 1, 0.5, 0, 0, 1 / std::sqrt(2.0);
      break;
    default:
      break;
  }
  return w.inverse();
}

// Inverse mean ratio of T (>= 1, 1 for an ideal corner): |T|_F^2 / (3 det(T)^(2/3))
// (Knupp 2001). Only for det(T) > 0.
template <class T>
T inverse_mean_ratio(const Mat3<T>& m) {
  using std::cbrt;
  const T det = det3(m);
  const T c = cbrt(det);
  return m.squaredNorm() / (3.0 * c * c);
}

}  // namespace voxmesh::optimize::detail
