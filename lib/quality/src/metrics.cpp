#include "voxmesh/quality/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace voxmesh::quality {

namespace {

Point sub(const Point& a, const Point& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point cross(const Point& a, const Point& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Point& a, const Point& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Point& a) { return std::sqrt(dot(a, a)); }
double det3(const Point& a, const Point& b, const Point& c) { return dot(a, cross(b, c)); }

double scaled(const Point& a, const Point& b, const Point& c) {
  const double l = norm(a) * norm(b) * norm(c);
  return l > 0 ? det3(a, b, c) / l : 0;
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace

double tet_volume(const Point& p0, const Point& p1, const Point& p2, const Point& p3) {
  return det3(sub(p1, p0), sub(p2, p0), sub(p3, p0)) / 6.0;
}

AngleRange tet_dihedral_range(const Point& p0, const Point& p1, const Point& p2, const Point& p3) {
  // Outward face normals; the dihedral angle at the edge shared by faces a and b is
  // pi minus the angle between their outward normals.
  const Point* p[4] = {&p0, &p1, &p2, &p3};
  Point n[4];
  for (int f = 0; f < 4; ++f) {  // face f is opposite vertex f
    const Point& a = *p[(f + 1) % 4];
    const Point& b = *p[(f + 2) % 4];
    const Point& c = *p[(f + 3) % 4];
    Point nn = cross(sub(b, a), sub(c, a));
    // Orient away from the opposite vertex.
    if (dot(nn, sub(*p[f], a)) > 0) nn = {-nn[0], -nn[1], -nn[2]};
    n[f] = nn;
  }
  AngleRange r{180.0, 0.0};
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b) {
      const double l = norm(n[a]) * norm(n[b]);
      double cosang = l > 0 ? -dot(n[a], n[b]) / l : 1.0;
      cosang = std::clamp(cosang, -1.0, 1.0);
      const double deg = std::acos(cosang) * 180.0 / kPi;
      r.min_deg = std::min(r.min_deg, deg);
      r.max_deg = std::max(r.max_deg, deg);
    }
  }
  return r;
}

TetKeys tet_keys(const double* p0, const double* p1, const double* p2, const double* p3) {
  double e1[3], e2[3], e3[3];
  for (int d = 0; d < 3; ++d) {
    e1[d] = p1[d] - p0[d];
    e2[d] = p2[d] - p0[d];
    e3[d] = p3[d] - p0[d];
  }
  auto cross = [](const double* a, const double* b, double* out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
  };
  // Face normals with one consistent orientation (all outward for a positive tet, all
  // inward for a negative one: the pairwise products are the same either way). Face f
  // is opposite vertex f; the normal of face 0 uses edges from p1.
  double n[4][3];
  double f1[3], f2[3];
  for (int d = 0; d < 3; ++d) {
    f1[d] = p2[d] - p1[d];
    f2[d] = p3[d] - p1[d];
  }
  cross(f1, f2, n[0]);  // (1, 2, 3): outward for a positive tet
  cross(e3, e2, n[1]);  // (0, 3, 2)
  cross(e1, e3, n[2]);  // (0, 1, 3)
  cross(e2, e1, n[3]);  // (0, 2, 1)
  TetKeys k;
  k.volume6 = e1[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - e1[1] * (e2[0] * e3[2] - e2[2] * e3[0]) +
              e1[2] * (e2[0] * e3[1] - e2[1] * e3[0]);
  double inv[4];
  for (int f = 0; f < 4; ++f) {
    const double s = n[f][0] * n[f][0] + n[f][1] * n[f][1] + n[f][2] * n[f][2];
    inv[f] = s > 0 ? 1.0 / s : 0.0;
  }
  k.max_key = -1.0;
  k.min_key = 1.0;
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b) {
      double key = 1.0;
      if (inv[a] > 0 && inv[b] > 0) {
        const double c = -(n[a][0] * n[b][0] + n[a][1] * n[b][1] + n[a][2] * n[b][2]);
        key = c * std::abs(c) * inv[a] * inv[b];
      }
      k.max_key = std::max(k.max_key, key);
      k.min_key = std::min(k.min_key, key);
    }
  }
  return k;
}

double dihedral_deg_from_key(double key) {
  const double c = std::clamp(std::copysign(std::sqrt(std::abs(key)), key), -1.0, 1.0);
  return std::acos(c) * 180.0 / kPi;
}

HexMetrics hex_metrics(const std::array<Point, 8>& p) {
  // Corner frames: corner -> its three edge neighbours in right-handed order.
  static constexpr int kCorner[8][4] = {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7},
                                        {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}};
  HexMetrics m;
  m.min_corner_jacobian = std::numeric_limits<double>::infinity();
  m.scaled_jacobian_corner = std::numeric_limits<double>::infinity();
  for (const auto& c : kCorner) {
    const Point e1 = sub(p[c[1]], p[c[0]]), e2 = sub(p[c[2]], p[c[0]]), e3 = sub(p[c[3]], p[c[0]]);
    m.min_corner_jacobian = std::min(m.min_corner_jacobian, det3(e1, e2, e3));
    m.scaled_jacobian_corner = std::min(m.scaled_jacobian_corner, scaled(e1, e2, e3));
  }
  // Trilinear map x(r,s,t) = sum N_i(r,s,t) p_i on [-1,1]^3; Gauss points +-1/sqrt(3).
  static constexpr double kSign[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                         {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  const double g = 1.0 / std::sqrt(3.0);
  m.volume = 0;
  m.min_gauss_jacobian = std::numeric_limits<double>::infinity();
  m.scaled_jacobian_gauss = std::numeric_limits<double>::infinity();
  for (const auto& gp : kSign) {
    const double r = gp[0] * g, s = gp[1] * g, t = gp[2] * g;
    Point jr{0, 0, 0}, js{0, 0, 0}, jt{0, 0, 0};
    for (int i = 0; i < 8; ++i) {
      const double sr = kSign[i][0], ss = kSign[i][1], st = kSign[i][2];
      const double dr = sr * (1 + ss * s) * (1 + st * t) / 8;
      const double ds = ss * (1 + sr * r) * (1 + st * t) / 8;
      const double dt = st * (1 + sr * r) * (1 + ss * s) / 8;
      for (int d = 0; d < 3; ++d) {
        jr[d] += dr * p[i][d];
        js[d] += ds * p[i][d];
        jt[d] += dt * p[i][d];
      }
    }
    const double det = det3(jr, js, jt);
    m.volume += det;  // Gauss weights are 1 on [-1,1]^3
    m.min_gauss_jacobian = std::min(m.min_gauss_jacobian, det);
    m.scaled_jacobian_gauss = std::min(m.scaled_jacobian_gauss, scaled(jr, js, jt));
  }
  return m;
}

}  // namespace voxmesh::quality
