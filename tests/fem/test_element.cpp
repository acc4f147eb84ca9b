#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "voxmesh/fem/element.h"
#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::fem {
namespace {

constexpr CellType kElementTypes[] = {CellType::kTetrahedron, CellType::kHexahedron,
                                      CellType::kWedge, CellType::kPyramid};

// Reference node coordinates as documented in element.h.
std::vector<double> element_reference_nodes(CellType type) {
  switch (type) {
    case CellType::kTetrahedron:
      return {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    case CellType::kHexahedron:
      return {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1};
    case CellType::kWedge:
      return {0, 0, -1, 0, 1, -1, 1, 0, -1, 0, 0, 1, 0, 1, 1, 1, 0, 1};
    case CellType::kPyramid:
      return {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0, 0, 0, 1};
    default:
      return {};
  }
}

// A point strictly inside the reference cell.
std::array<double, 3> element_random_point(CellType type, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.02, 0.98);
  double a = u(rng), b = u(rng), c = u(rng);
  switch (type) {
    case CellType::kTetrahedron:
      return {a * (1 - b) * (1 - c) * 0.98, b * (1 - c) * 0.5, c * 0.6};
    case CellType::kHexahedron:
      return {2 * a - 1, 2 * b - 1, 2 * c - 1};
    case CellType::kWedge:
      return {a * (1 - b) * 0.98, b * 0.98 * 0.5, 2 * c - 1};
    case CellType::kPyramid: {
      const double z = 0.95 * c;
      return {(2 * a - 1) * (1 - z), (2 * b - 1) * (1 - z), z};
    }
    default:
      return {0, 0, 0};
  }
}

// Exact integral of x^i y^j z^k over the reference cell.
double element_monomial_integral(CellType type, int i, int j, int k) {
  auto fact = [](int n) {
    double f = 1;
    for (int m = 2; m <= n; ++m) f *= m;
    return f;
  };
  auto line = [](int p) { return p % 2 ? 0.0 : 2.0 / (p + 1); };  // over [-1, 1]
  switch (type) {
    case CellType::kTetrahedron:
      return fact(i) * fact(j) * fact(k) / fact(i + j + k + 3);
    case CellType::kHexahedron:
      return line(i) * line(j) * line(k);
    case CellType::kWedge:
      return fact(i) * fact(j) / fact(i + j + 2) * line(k);
    case CellType::kPyramid:
      // int_0^1 z^k (2 (1-z)^(i+1)/(i+1)) (2 (1-z)^(j+1)/(j+1)) dz for even i, j
      if (i % 2 || j % 2) return 0;
      return 4.0 / ((i + 1) * (j + 1)) * fact(k) * fact(i + j + 2) / fact(i + j + k + 3);
    default:
      return 0;
  }
}

// A hexahedron with non-planar faces: the unit-ish cube with every node moved.
std::vector<double> element_distorted_hex() {
  std::vector<double> x = element_reference_nodes(CellType::kHexahedron);
  const double d[24] = {0.1,  -0.2, 0.05, -0.15, 0.1,  0.2,  0.3,  -0.1, 0.05, 0.0,  0.25, -0.2,
                        -0.1, 0.15, 0.1,  0.2,   -0.3, 0.05, -0.2, 0.1,  -0.1, 0.15, 0.0,  0.3};
  for (int i = 0; i < 24; ++i) x[i] = 2.5 * x[i] + d[i] + (i % 3 == 0 ? 4 : 0);
  return x;
}

TEST(Element, PartitionOfUnityAndZeroGradientSum) {
  std::mt19937 rng(7);
  for (CellType type : kElementTypes) {
    const int nn = mesh::num_cell_nodes(type);
    for (int s = 0; s < 50; ++s) {
      const auto xi = element_random_point(type, rng);
      double n[kMaxCellNodes], dn[kMaxCellNodes][3];
      shape_functions(type, xi.data(), n, dn);
      double sum = 0, g[3] = {0, 0, 0};
      for (int i = 0; i < nn; ++i) {
        sum += n[i];
        for (int k = 0; k < 3; ++k) g[k] += dn[i][k];
      }
      EXPECT_NEAR(sum, 1, 1e-14) << mesh::cell_type_name(type);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(g[k], 0, 1e-14) << mesh::cell_type_name(type);
    }
  }
}

TEST(Element, KroneckerAtNodesAndLinearReproduction) {
  std::mt19937 rng(8);
  for (CellType type : kElementTypes) {
    const int nn = mesh::num_cell_nodes(type);
    const std::vector<double> nodes = element_reference_nodes(type);
    for (int a = 0; a < nn; ++a) {
      double n[kMaxCellNodes], dn[kMaxCellNodes][3];
      shape_functions(type, &nodes[3 * a], n, dn);
      for (int i = 0; i < nn; ++i) {
        EXPECT_NEAR(n[i], i == a ? 1 : 0, 1e-14) << mesh::cell_type_name(type) << " " << a;
      }
    }
    // sum_i N_i x_i = x (the reference map is the identity): linear completeness.
    for (int s = 0; s < 20; ++s) {
      const auto xi = element_random_point(type, rng);
      double n[kMaxCellNodes], dn[kMaxCellNodes][3];
      shape_functions(type, xi.data(), n, dn);
      for (int k = 0; k < 3; ++k) {
        double v = 0;
        for (int i = 0; i < nn; ++i) v += n[i] * nodes[3 * i + k];
        EXPECT_NEAR(v, xi[k], 1e-14) << mesh::cell_type_name(type);
      }
    }
  }
}

TEST(Element, GradientsMatchFiniteDifferences) {
  std::mt19937 rng(9);
  const double h = 1e-6;
  for (CellType type : kElementTypes) {
    const int nn = mesh::num_cell_nodes(type);
    for (int s = 0; s < 20; ++s) {
      auto xi = element_random_point(type, rng);
      double n[kMaxCellNodes], dn[kMaxCellNodes][3];
      shape_functions(type, xi.data(), n, dn);
      for (int k = 0; k < 3; ++k) {
        auto p = xi, m = xi;
        p[k] += h;
        m[k] -= h;
        double np[kMaxCellNodes], nm[kMaxCellNodes], d[kMaxCellNodes][3];
        shape_functions(type, p.data(), np, d);
        shape_functions(type, m.data(), nm, d);
        for (int i = 0; i < nn; ++i) {
          EXPECT_NEAR(dn[i][k], (np[i] - nm[i]) / (2 * h), 1e-8) << mesh::cell_type_name(type);
        }
      }
    }
  }
}

TEST(Element, PhysicalGradientsOfALinearFieldAreExact) {
  // On a distorted hexahedron (and on an affine image of each type) sum_i u(x_i) grad N_i
  // equals g for u = g . x: the isoparametric map reproduces linear fields.
  std::mt19937 rng(10);
  const double g[3] = {0.3, -1.2, 2.0};
  for (CellType type : kElementTypes) {
    std::vector<double> x = element_reference_nodes(type);
    if (type == CellType::kHexahedron) {
      x = element_distorted_hex();
    } else {
      for (std::size_t i = 0; i < x.size(); i += 3) {
        const double a = x[i], b = x[i + 1], c = x[i + 2];
        x[i] = 2 * a + 0.3 * b + 1;
        x[i + 1] = -0.2 * a + 1.5 * b + 0.1 * c;
        x[i + 2] = 0.1 * a + 0.2 * b + 3 * c - 2;
      }
    }
    const int nn = mesh::num_cell_nodes(type);
    for (int s = 0; s < 20; ++s) {
      const auto xi = element_random_point(type, rng);
      double n[kMaxCellNodes], grad[kMaxCellNodes][3];
      ASSERT_GT(physical_gradients(type, x.data(), xi.data(), n, grad), 0);
      for (int k = 0; k < 3; ++k) {
        double v = 0;
        for (int i = 0; i < nn; ++i) {
          v += (g[0] * x[3 * i] + g[1] * x[3 * i + 1] + g[2] * x[3 * i + 2]) * grad[i][k];
        }
        EXPECT_NEAR(v, g[k], 1e-12) << mesh::cell_type_name(type);
      }
    }
  }
}

TEST(Element, QuadratureIntegratesMonomialsToItsDegree) {
  for (CellType type : kElementTypes) {
    for (int degree = 1; degree <= 8; ++degree) {
      const auto& rule = quadrature_rule(type, degree);
      ASSERT_FALSE(rule.empty());
      for (int i = 0; i <= degree; ++i)
        for (int j = 0; i + j <= degree; ++j)
          for (int k = 0; i + j + k <= degree; ++k) {
            double q = 0;
            for (const QuadraturePoint& p : rule) {
              q += p.weight * std::pow(p.xi[0], i) * std::pow(p.xi[1], j) * std::pow(p.xi[2], k);
            }
            EXPECT_NEAR(q, element_monomial_integral(type, i, j, k), 1e-13)
                << mesh::cell_type_name(type) << " degree " << degree << ": " << i << j << k;
          }
    }
  }
  EXPECT_EQ(quadrature_rule(CellType::kHexahedron, 2).size(), 8u);
  EXPECT_EQ(quadrature_rule(CellType::kTetrahedron, 2).size(), 4u);
  EXPECT_TRUE(quadrature_rule(CellType::kTriangle, 2).empty());
  EXPECT_TRUE(quadrature_rule(CellType::kHexahedron, 0).empty());
}

TEST(Element, PyramidRuleIntegratesBedrosianProductsExactly) {
  // The rational functions are polynomials on the collapsed cube: the degree-2 rule gives
  // the same mass and stiffness entries as a degree-12 one.
  const auto& lo = quadrature_rule(CellType::kPyramid, 2);
  const auto& hi = quadrature_rule(CellType::kPyramid, 12);
  auto moments = [](const std::vector<QuadraturePoint>& rule) {
    std::vector<double> m(5 * 5 * 2, 0);
    for (const QuadraturePoint& p : rule) {
      double n[5], dn[5][3];
      shape_functions(CellType::kPyramid, p.xi, n, dn);
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j) {
          m[2 * (5 * i + j)] +=
              p.weight * (dn[i][0] * dn[j][0] + dn[i][1] * dn[j][1] + dn[i][2] * dn[j][2]);
          m[2 * (5 * i + j) + 1] += p.weight * n[i] * n[j];
        }
    }
    return m;
  };
  const auto a = moments(lo), b = moments(hi);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-13) << i;
}

// Volume of a trilinear hexahedron: the divergence theorem with x . n over each bilinear
// face, whose cone from the origin is the mean of its two triangulations' cones.
double element_trilinear_volume(const std::vector<double>& x) {
  auto cone = [&](int a, int b, int c) {
    const double* p = &x[3 * a];
    const double* q = &x[3 * b];
    const double* r = &x[3 * c];
    return (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) +
            p[2] * (q[0] * r[1] - q[1] * r[0])) /
           6;
  };
  const auto& info = mesh::cell_info(CellType::kHexahedron);
  double v = 0;
  for (int f = 0; f < info.num_faces; ++f) {
    const int* n = info.faces[f].nodes;
    v += 0.5 * (cone(n[0], n[1], n[2]) + cone(n[0], n[2], n[3]) + cone(n[0], n[1], n[3]) +
                cone(n[1], n[2], n[3]));
  }
  return v;
}

double element_quadrature_volume(CellType type, const std::vector<double>& x, int degree) {
  double v = 0;
  for (const QuadraturePoint& p : quadrature_rule(type, degree)) {
    double n[kMaxCellNodes], grad[kMaxCellNodes][3];
    v += p.weight * physical_gradients(type, x.data(), p.xi, n, grad);
  }
  return v;
}

double element_covering_tets_volume(CellType type, const std::vector<double>& x) {
  const auto& info = mesh::cell_info(type);
  double v = 0;
  for (int t = 0; t < info.num_tets; ++t) {
    const double* p[4];
    for (int k = 0; k < 4; ++k) p[k] = &x[3 * info.tets[t][k]];
    double a[3], b[3], c[3];
    for (int r = 0; r < 3; ++r) {
      a[r] = p[1][r] - p[0][r];
      b[r] = p[2][r] - p[0][r];
      c[r] = p[3][r] - p[0][r];
    }
    v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
          a[2] * (b[0] * c[1] - b[1] * c[0])) /
         6;
  }
  return v;
}

TEST(Element, DistortedHexVolumeIsExactWithTwoPointGauss) {
  const std::vector<double> x = element_distorted_hex();
  const double exact = element_trilinear_volume(x);
  EXPECT_NEAR(element_quadrature_volume(CellType::kHexahedron, x, 2), exact, 1e-12 * exact);
  EXPECT_NEAR(element_quadrature_volume(CellType::kHexahedron, x, 9), exact, 1e-12 * exact);
  // The Kuhn tets split each face along one diagonal: a different (polyhedral) volume when
  // the faces are not planar, equal when they are.
  EXPECT_GT(std::abs(element_covering_tets_volume(CellType::kHexahedron, x) - exact), 1e-6);
  std::vector<double> planar = element_reference_nodes(CellType::kHexahedron);
  for (std::size_t i = 0; i < planar.size(); i += 3) {
    const double a = planar[i], b = planar[i + 1], c = planar[i + 2];
    planar[i] = 2 * a + 0.5 * b;  // a parallelepiped
    planar[i + 1] = 1.5 * b + 0.2 * c;
    planar[i + 2] = 0.3 * a + c;
  }
  EXPECT_NEAR(element_quadrature_volume(CellType::kHexahedron, planar, 2),
              element_covering_tets_volume(CellType::kHexahedron, planar), 1e-12);
}

TEST(Element, VolumesOfAffineCellsMatchCoveringTets) {
  for (CellType type : kElementTypes) {
    std::vector<double> x = element_reference_nodes(type);
    for (std::size_t i = 0; i < x.size(); i += 3) {
      const double a = x[i], b = x[i + 1], c = x[i + 2];
      x[i] = 1.2 * a - 0.3 * b + 0.1 * c + 5;
      x[i + 1] = 0.4 * a + 0.9 * b;
      x[i + 2] = -0.2 * a + 0.1 * b + 1.7 * c;
    }
    EXPECT_NEAR(element_quadrature_volume(type, x, 2), element_covering_tets_volume(type, x), 1e-12)
        << mesh::cell_type_name(type);
  }
}

TEST(Element, InverseMapRoundTrip) {
  std::mt19937 rng(11);
  for (CellType type : kElementTypes) {
    std::vector<double> x = element_reference_nodes(type);
    if (type == CellType::kHexahedron)
      x = element_distorted_hex();
    else
      for (std::size_t i = 0; i < x.size(); i += 3) {
        x[i] = 3 * x[i] + 0.4 * x[i + 1] - 1;
        x[i + 1] = 2 * x[i + 1] - 0.3 * x[i + 2];
        x[i + 2] = 2.5 * x[i + 2] + 0.2 * x[i];
      }
    const int nn = mesh::num_cell_nodes(type);
    for (int s = 0; s < 30; ++s) {
      const auto xi = element_random_point(type, rng);
      double n[kMaxCellNodes], dn[kMaxCellNodes][3];
      shape_functions(type, xi.data(), n, dn);
      double p[3] = {0, 0, 0};
      for (int i = 0; i < nn; ++i)
        for (int k = 0; k < 3; ++k) p[k] += n[i] * x[3 * i + k];
      double back[3];
      ASSERT_TRUE(inverse_map(type, x.data(), p, back)) << mesh::cell_type_name(type);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], xi[k], 1e-10) << mesh::cell_type_name(type);
    }
    // A point far outside: no success.
    const double far[3] = {100, 100, 100};
    double back[3];
    EXPECT_FALSE(inverse_map(type, x.data(), far, back)) << mesh::cell_type_name(type);
  }
}

TEST(Element, InverseMapOnAStronglyDistortedHex) {
  // Interior-node-like moves of 30 % of the edge, still positive: Newton with damping.
  std::vector<double> x = element_reference_nodes(CellType::kHexahedron);
  const double d[8][3] = {{0.3, 0.3, 0.2},    {-0.3, 0.2, 0.3}, {-0.2, -0.3, 0.3},
                          {0.3, -0.2, 0.1},   {0.2, 0.3, -0.3}, {-0.3, 0.3, -0.2},
                          {-0.1, -0.3, -0.3}, {0.3, -0.3, -0.2}};
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) x[3 * i + k] += 2 * d[i][k];
  std::mt19937 rng(12);
  for (int s = 0; s < 50; ++s) {
    const auto xi = element_random_point(CellType::kHexahedron, rng);
    double n[8], dn[8][3];
    shape_functions(CellType::kHexahedron, xi.data(), n, dn);
    double p[3] = {0, 0, 0};
    for (int i = 0; i < 8; ++i)
      for (int k = 0; k < 3; ++k) p[k] += n[i] * x[3 * i + k];
    double back[3];
    ASSERT_TRUE(inverse_map(CellType::kHexahedron, x.data(), p, back));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], xi[k], 1e-10);
  }
}

TEST(Element, InvertedCellHasNonPositiveJacobian) {
  std::vector<double> x = element_reference_nodes(CellType::kTetrahedron);
  std::swap(x[3], x[6]);  // swap nodes 1 and 2 (x coordinates and y coordinates)
  std::swap(x[4], x[7]);
  double n[4], grad[4][3];
  const double xi[3] = {0.25, 0.25, 0.25};
  EXPECT_LT(physical_gradients(CellType::kTetrahedron, x.data(), xi, n, grad), 0);
  EXPECT_FALSE(is_supported_element(CellType::kTriangle));
  EXPECT_EQ(physical_gradients(CellType::kQuad, x.data(), xi, n, grad), 0);
}

}  // namespace
}  // namespace voxmesh::fem
