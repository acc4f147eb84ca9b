#include "voxmesh/fem/element.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

namespace voxmesh::fem {
namespace {

// Rules are precomputed up to this degree (once, thread-safe static initialisation).
constexpr int kMaxDegree = 20;

// P_n(z) by the three-term recurrence, and P_n'(z) = n (z P_n - P_{n-1}) / (z^2 - 1)
// (|z| < 1), returned as {P_n, P_n'}.
std::pair<double, double> legendre_with_derivative(int n, double z) {
  double p0 = 1, p1 = z;
  for (int k = 2; k <= n; ++k) {
    const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  if (n == 1) p0 = 1;
  return {p1, n * (z * p1 - p0) / (z * z - 1)};
}

// Gauss-Legendre nodes and weights on [0, 1] with n points (exact to degree 2n - 1):
// Newton on P_n from the Chebyshev-like initial guess cos(pi (i + 3/4) / (n + 1/2)).
void gauss_legendre01(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(n, 0);
  w.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    for (int it = 0; it < 100; ++it) {
      const auto [p, dp] = legendre_with_derivative(n, z);
      const double dz = p / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    // P_n' at the converged node for the weight.
    const double dp = legendre_with_derivative(n, z).second;
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2) on [-1,1], halved
  }
}

int points_for(int degree) { return std::max(1, (degree + 2) / 2); }  // ceil((d+1)/2)

std::vector<QuadraturePoint> hex_rule(int degree) {
  std::vector<double> x, w;
  gauss_legendre01(points_for(degree), x, w);
  std::vector<QuadraturePoint> q;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x.size(); ++j)
      for (std::size_t k = 0; k < x.size(); ++k)
        q.push_back({{2 * x[k] - 1, 2 * x[j] - 1, 2 * x[i] - 1}, 8 * w[i] * w[j] * w[k]});
  return q;
}

// Conical (Stroud) product on the unit tetrahedron: x = a, y = b (1 - a),
// z = c (1 - a) (1 - b), Jacobian (1 - a)^2 (1 - b); a monomial of degree d becomes of
// degree d + 2 in a, d + 1 in b, d in c.
std::vector<QuadraturePoint> tet_rule(int degree) {
  if (degree <= 1) return {{{0.25, 0.25, 0.25}, 1.0 / 6}};
  if (degree == 2) {
    // The symmetric 4-point rule (Keast): alpha = (5 + 3 sqrt 5) / 20.
    const double a = (5 + 3 * std::sqrt(5.0)) / 20, b = (5 - std::sqrt(5.0)) / 20;
    return {
        {{b, b, b}, 1.0 / 24}, {{a, b, b}, 1.0 / 24}, {{b, a, b}, 1.0 / 24}, {{b, b, a}, 1.0 / 24}};
  }
  std::vector<double> x, w;
  gauss_legendre01(points_for(degree + 2), x, w);
  std::vector<QuadraturePoint> q;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x.size(); ++j)
      for (std::size_t k = 0; k < x.size(); ++k) {
        const double a = x[i], b = x[j], c = x[k];
        q.push_back({{a, b * (1 - a), c * (1 - a) * (1 - b)},
                     w[i] * w[j] * w[k] * (1 - a) * (1 - a) * (1 - b)});
      }
  return q;
}

// Triangle rule on {xi, eta >= 0, xi + eta <= 1} (points as (xi, eta), weight).
std::vector<std::array<double, 3>> triangle_rule(int degree) {
  if (degree <= 1) return {{1.0 / 3, 1.0 / 3, 0.5}};
  if (degree == 2) {
    return {{1.0 / 6, 1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6, 1.0 / 6}, {1.0 / 6, 2.0 / 3, 1.0 / 6}};
  }
  std::vector<double> x, w;
  gauss_legendre01(points_for(degree + 1), x, w);
  std::vector<std::array<double, 3>> q;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x.size(); ++j)
      q.push_back({x[i], x[j] * (1 - x[i]), w[i] * w[j] * (1 - x[i])});
  return q;
}

std::vector<QuadraturePoint> wedge_rule(int degree) {
  std::vector<double> x, w;
  gauss_legendre01(points_for(degree), x, w);
  std::vector<QuadraturePoint> q;
  for (const auto& t : triangle_rule(degree))
    for (std::size_t k = 0; k < x.size(); ++k)
      q.push_back({{t[0], t[1], 2 * x[k] - 1}, 2 * t[2] * w[k]});
  return q;
}

// Collapsed hexahedron (Duffy): xi = u (1 - w), eta = v (1 - w), zeta = w on
// [-1,1]^2 x [0,1], Jacobian (1 - w)^2. Bedrosian's functions are polynomials in
// (u, v, w) there (the rational term xi eta zeta / (1 - zeta) = u v w (1 - w)), so the
// rule integrates them and their products exactly; a monomial of degree d needs
// degree d in u, v and d + 2 in w.
std::vector<QuadraturePoint> pyramid_rule(int degree) {
  std::vector<double> x, w, xz, wz;
  gauss_legendre01(points_for(degree), x, w);
  gauss_legendre01(points_for(degree + 2), xz, wz);
  std::vector<QuadraturePoint> q;
  for (std::size_t k = 0; k < xz.size(); ++k)
    for (std::size_t j = 0; j < x.size(); ++j)
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double s = 1 - xz[k];
        q.push_back(
            {{(2 * x[i] - 1) * s, (2 * x[j] - 1) * s, xz[k]}, 4 * w[i] * w[j] * wz[k] * s * s});
      }
  return q;
}

struct RuleTable {
  // [type slot][degree]
  std::vector<QuadraturePoint> rules[mesh::kNumCellTypes][kMaxDegree + 1];
  RuleTable() {
    for (int d = 1; d <= kMaxDegree; ++d) {
      rules[mesh::cell_type_slot(CellType::kTetrahedron)][d] = tet_rule(d);
      rules[mesh::cell_type_slot(CellType::kHexahedron)][d] = hex_rule(d);
      rules[mesh::cell_type_slot(CellType::kWedge)][d] = wedge_rule(d);
      rules[mesh::cell_type_slot(CellType::kPyramid)][d] = pyramid_rule(d);
    }
  }
};

const RuleTable& rule_table() {
  static const RuleTable table;
  return table;
}

// Reference node coordinates (see element.h).
constexpr double kHexNodes[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                    {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
constexpr double kPyramidBase[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
// Wedge triangle corners (xi, eta) of nodes 0, 1, 2 (and 3, 4, 5): (0,0), (0,1), (1,0), so
// that VTK's winding ((p1-p0) x (p2-p0) away from the top triangle) is a positive map.
constexpr int kWedgeCorner[3] = {0, 2, 1};  // barycentric index: L0 = 1-xi-eta, L1 = xi, L2 = eta

bool inside_reference(CellType type, const double* xi, double tol) {
  switch (type) {
    case CellType::kTetrahedron:
      return xi[0] >= -tol && xi[1] >= -tol && xi[2] >= -tol && xi[0] + xi[1] + xi[2] <= 1 + tol;
    case CellType::kHexahedron:
      return std::abs(xi[0]) <= 1 + tol && std::abs(xi[1]) <= 1 + tol && std::abs(xi[2]) <= 1 + tol;
    case CellType::kWedge:
      return xi[0] >= -tol && xi[1] >= -tol && xi[0] + xi[1] <= 1 + tol &&
             std::abs(xi[2]) <= 1 + tol;
    case CellType::kPyramid:
      return xi[2] >= -tol && xi[2] <= 1 + tol && std::abs(xi[0]) <= 1 - xi[2] + tol &&
             std::abs(xi[1]) <= 1 - xi[2] + tol;
    default:
      return false;
  }
}

void reference_centre(CellType type, double* xi) {
  xi[0] = xi[1] = xi[2] = 0;
  if (type == CellType::kTetrahedron) xi[0] = xi[1] = xi[2] = 0.25;
  if (type == CellType::kWedge) xi[0] = xi[1] = 1.0 / 3;
  if (type == CellType::kPyramid) xi[2] = 0.25;
}

// Jacobian J[r][c] = d x_r / d xi_c; returns det J and fills its inverse.
double jacobian(CellType type, const double* coords, const double xi[3], double* n, double (*dn)[3],
                double j[3][3]) {
  shape_functions(type, xi, n, dn);
  const int nn = mesh::num_cell_nodes(type);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) j[r][c] = 0;
  for (int i = 0; i < nn; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) j[r][c] += coords[3 * i + r] * dn[i][c];
  return j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) -
         j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0]) +
         j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
}

// inv = J^-1 given det.
void invert3(const double j[3][3], double det, double inv[3][3]) {
  inv[0][0] = (j[1][1] * j[2][2] - j[1][2] * j[2][1]) / det;
  inv[0][1] = (j[0][2] * j[2][1] - j[0][1] * j[2][2]) / det;
  inv[0][2] = (j[0][1] * j[1][2] - j[0][2] * j[1][1]) / det;
  inv[1][0] = (j[1][2] * j[2][0] - j[1][0] * j[2][2]) / det;
  inv[1][1] = (j[0][0] * j[2][2] - j[0][2] * j[2][0]) / det;
  inv[1][2] = (j[0][2] * j[1][0] - j[0][0] * j[1][2]) / det;
  inv[2][0] = (j[1][0] * j[2][1] - j[1][1] * j[2][0]) / det;
  inv[2][1] = (j[0][1] * j[2][0] - j[0][0] * j[2][1]) / det;
  inv[2][2] = (j[0][0] * j[1][1] - j[0][1] * j[1][0]) / det;
}

}  // namespace

bool is_supported_element(CellType type) {
  return type == CellType::kTetrahedron || type == CellType::kHexahedron ||
         type == CellType::kWedge || type == CellType::kPyramid;
}

const std::vector<QuadraturePoint>& quadrature_rule(CellType type, int degree) {
  static const std::vector<QuadraturePoint> kEmpty;
  if (!is_supported_element(type) || degree < 1 || degree > kMaxDegree) return kEmpty;
  return rule_table().rules[mesh::cell_type_slot(type)][degree];
}

void shape_functions(CellType type, const double xi[3], double* n, double (*dn)[3]) {
  const double x = xi[0], y = xi[1], z = xi[2];
  switch (type) {
    case CellType::kTetrahedron: {
      n[0] = 1 - x - y - z;
      n[1] = x;
      n[2] = y;
      n[3] = z;
      const double g[4][3] = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) dn[i][k] = g[i][k];
      return;
    }
    case CellType::kHexahedron: {
      for (int i = 0; i < 8; ++i) {
        const double a = 1 + kHexNodes[i][0] * x, b = 1 + kHexNodes[i][1] * y,
                     c = 1 + kHexNodes[i][2] * z;
        n[i] = 0.125 * a * b * c;
        dn[i][0] = 0.125 * kHexNodes[i][0] * b * c;
        dn[i][1] = 0.125 * kHexNodes[i][1] * a * c;
        dn[i][2] = 0.125 * kHexNodes[i][2] * a * b;
      }
      return;
    }
    case CellType::kWedge: {
      const double l[3] = {1 - x - y, x, y};
      const double dl[3][2] = {{-1, -1}, {1, 0}, {0, 1}};
      for (int t = 0; t < 2; ++t) {
        const double s = t == 0 ? 0.5 * (1 - z) : 0.5 * (1 + z);
        const double ds = t == 0 ? -0.5 : 0.5;
        for (int c = 0; c < 3; ++c) {
          const int i = 3 * t + c, b = kWedgeCorner[c];
          n[i] = l[b] * s;
          dn[i][0] = dl[b][0] * s;
          dn[i][1] = dl[b][1] * s;
          dn[i][2] = l[b] * ds;
        }
      }
      return;
    }
    case CellType::kPyramid: {
      // Bedrosian (1992): N_i = [(1 + a xi)(1 + b eta) - zeta + a b xi eta zeta / (1 - zeta)] / 4
      // for the base corners (a, b) = (+-1, +-1), N_4 = zeta. The rational term vanishes
      // towards the apex (|xi eta| <= (1 - zeta)^2); at the apex it is taken as 0.
      const double s = 1 - z;
      double t = 0, tx = 0, ty = 0, tz = 0;
      if (s > 1e-14) {
        t = x * y * z / s;
        tx = y * z / s;
        ty = x * z / s;
        tz = x * y / (s * s);
      }
      for (int i = 0; i < 4; ++i) {
        const double a = kPyramidBase[i][0], b = kPyramidBase[i][1];
        n[i] = 0.25 * ((1 + a * x) * (1 + b * y) - z + a * b * t);
        dn[i][0] = 0.25 * (a * (1 + b * y) + a * b * tx);
        dn[i][1] = 0.25 * (b * (1 + a * x) + a * b * ty);
        dn[i][2] = 0.25 * (-1 + a * b * tz);
      }
      n[4] = z;
      dn[4][0] = dn[4][1] = 0;
      dn[4][2] = 1;
      return;
    }
    default:
      return;
  }
}

double physical_gradients(CellType type, const double* coords, const double xi[3], double* n,
                          double (*grad)[3]) {
  if (!is_supported_element(type)) return 0;
  double dn[kMaxCellNodes][3], j[3][3], inv[3][3];
  const double det = jacobian(type, coords, xi, n, dn, j);
  if (!(det > 0)) return det;
  invert3(j, det, inv);
  // grad = J^-T dn: grad_k = sum_c dn_c inv[c][k].
  const int nn = mesh::num_cell_nodes(type);
  for (int i = 0; i < nn; ++i)
    for (int k = 0; k < 3; ++k)
      grad[i][k] = dn[i][0] * inv[0][k] + dn[i][1] * inv[1][k] + dn[i][2] * inv[2][k];
  return det;
}

bool inverse_map(CellType type, const double* coords, const double x[3], double xi[3],
                 double tolerance) {
  if (!is_supported_element(type)) return false;
  const int nn = mesh::num_cell_nodes(type);
  // Length scale of the cell for a scale-free residual test.
  double scale = 0;
  for (int i = 1; i < nn; ++i)
    for (int r = 0; r < 3; ++r) scale = std::max(scale, std::abs(coords[3 * i + r] - coords[r]));
  if (!(scale > 0)) return false;
  reference_centre(type, xi);
  double n[kMaxCellNodes], dn[kMaxCellNodes][3], j[3][3], inv[3][3];
  auto residual = [&](const double* p, double* f) {
    double nv[kMaxCellNodes], dv[kMaxCellNodes][3];
    shape_functions(type, p, nv, dv);
    for (int r = 0; r < 3; ++r) f[r] = -x[r];
    for (int i = 0; i < nn; ++i)
      for (int r = 0; r < 3; ++r) f[r] += nv[i] * coords[3 * i + r];
    return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  };
  double f[3];
  double norm = residual(xi, f);
  for (int it = 0; it < 60; ++it) {
    if (norm <= 1e-14 * scale) break;
    const double det = jacobian(type, coords, xi, n, dn, j);
    if (!(std::abs(det) > 0)) return false;
    invert3(j, det, inv);
    double step[3];
    for (int c = 0; c < 3; ++c) step[c] = inv[c][0] * f[0] + inv[c][1] * f[1] + inv[c][2] * f[2];
    // Damped Newton: halve the step until the residual decreases (robust on strongly
    // non-affine hexahedra, where the full step can overshoot out of the cell).
    double lambda = 1, trial[3], ft[3], nt = norm;
    bool improved = false;
    for (int h = 0; h < 30; ++h) {
      for (int c = 0; c < 3; ++c) trial[c] = xi[c] - lambda * step[c];
      // Keep the pyramid's rational term defined.
      if (type == CellType::kPyramid) trial[2] = std::min(trial[2], 1 - 1e-12);
      nt = residual(trial, ft);
      if (nt < norm) {
        improved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!improved) break;
    const double moved =
        lambda * std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);
    for (int c = 0; c < 3; ++c) {
      xi[c] = trial[c];
      f[c] = ft[c];
    }
    norm = nt;
    if (moved < 1e-15) break;
  }
  // Converged: residual small relative to the cell (a point outside a cell may still
  // converge, to xi outside the reference cell).
  if (!(norm <= 1e-10 * scale)) return false;
  return inside_reference(type, xi, tolerance);
}

}  // namespace voxmesh::fem
