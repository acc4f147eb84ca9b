#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/SparseCholesky>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "fem/solver_test_meshes.h"
#include "voxmesh/fem/assembly.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::fem {
namespace {

using solver_test::boundary_faces;
using solver_test::boundary_nodes;

ConductivityModel assembly_iso(double s, Label label = 1) {
  ConductivityModel m;
  m.by_label[label] = {s, s};
  return m;
}

// u = a + g . x (x in mm, u in V).
struct AssemblyLinearField {
  double a = 0.7;
  double g[3] = {0.3, -1.1, 0.45};
  double operator()(const double* x) const { return a + g[0] * x[0] + g[1] * x[1] + g[2] * x[2]; }
  Eigen::VectorXd at_nodes(const mesh::Mesh& m) const {
    Eigen::VectorXd u(m.num_points());
    for (std::int64_t p = 0; p < m.num_points(); ++p) u[p] = (*this)(m.point(p));
    return u;
  }
};

double assembly_max_rel_error(const Eigen::VectorXd& u, const Eigen::VectorXd& exact) {
  return (u - exact).cwiseAbs().maxCoeff() / exact.cwiseAbs().maxCoeff();
}

void assembly_expect_symmetric_zero_row_sums(const SparseMatrix& k) {
  const double scale = k.coeffs().cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0);
  const SparseMatrix kt = k.transpose();
  const SparseMatrix diff = k - kt;
  EXPECT_LT(diff.coeffs().cwiseAbs().maxCoeff(), 1e-14 * scale);
  const Eigen::VectorXd rows = k * Eigen::VectorXd::Ones(k.cols());
  EXPECT_LT(rows.cwiseAbs().maxCoeff(), 1e-13 * scale);
  for (Eigen::Index i = 0; i < k.rows(); ++i) EXPECT_GT(k.coeff(i, i), 0) << i;
}

enum class AssemblyMeshKind { kHex, kTet, kMixed };

mesh::Mesh assembly_make_mesh(AssemblyMeshKind kind, bool distorted) {
  const double h = 1.5;
  mesh::Mesh m = kind == AssemblyMeshKind::kHex   ? solver_test::hex_box(4, h)
                 : kind == AssemblyMeshKind::kTet ? solver_test::tet_box(3, h)
                                                  : solver_test::mixed_box(3, h);
  if (distorted) solver_test::distort_interior(m, h, 0.2, 42);
  return m;
}

std::string assembly_kind_name(AssemblyMeshKind k) {
  return k == AssemblyMeshKind::kHex ? "hex" : k == AssemblyMeshKind::kTet ? "tet" : "mixed";
}

class AssemblyPatch : public ::testing::TestWithParam<std::tuple<AssemblyMeshKind, bool>> {};

TEST_P(AssemblyPatch, LinearFieldIsReproducedExactly) {
  const auto [kind, distorted] = GetParam();
  const mesh::Mesh m = assembly_make_mesh(kind, distorted);
  ASSERT_TRUE(m.check_invariants());
  auto k = assemble_stiffness(m, assembly_iso(0.33));
  ASSERT_TRUE(k) << k.status().message();
  assembly_expect_symmetric_zero_row_sums(*k);
  const AssemblyLinearField field;
  const Eigen::VectorXd exact = field.at_nodes(m);
  const Eigen::VectorXd u = solver_test::direct_reference_solve(
      *k, Eigen::VectorXd::Zero(m.num_points()), boundary_nodes(m), exact);
  EXPECT_LT(assembly_max_rel_error(u, exact), 1e-10);
}

TEST_P(AssemblyPatch, NeumannAndDirichletLinearFieldIsExact) {
  // Flux sigma g . n on the faces x = min and x = max, Dirichlet elsewhere; an
  // anisotropic tensor, uniform over the mesh (radial direction along x: centre far away).
  const auto [kind, distorted] = GetParam();
  const mesh::Mesh m = assembly_make_mesh(kind, distorted);
  ConductivityModel sigma;
  sigma.by_label[1] = {0.2, 0.9};  // radial x, tangential y, z
  sigma.centre_mm = {-1e12, 0, 0};
  auto k = assemble_stiffness(m, sigma);
  ASSERT_TRUE(k) << k.status().message();
  const AssemblyLinearField field;
  const auto b = solver_test::bounds(m);
  const double flux_x = 0.2 * field.g[0] * 1e3;  // A/m^2 along +x (g in V/mm)
  Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  const auto low =
      boundary_faces(m, [&](const double* x) { return std::abs(x[0] - b[0]) < 1e-12; });
  const auto high =
      boundary_faces(m, [&](const double* x) { return std::abs(x[0] - b[3]) < 1e-12; });
  ASSERT_FALSE(low.empty());
  ASSERT_FALSE(high.empty());
  // Outward current density sigma du/dn: -flux_x on x = min, +flux_x on x = max.
  ASSERT_TRUE(add_face_flux(
      m, low, [&](const double*) { return -flux_x; }, {}, load));
  ASSERT_TRUE(add_face_flux(
      m, high, [&](const double*) { return flux_x; }, {}, load));
  std::vector<Index> fixed;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    const double* x = m.point(p);
    const bool yz = std::abs(x[1] - b[1]) < 1e-12 || std::abs(x[1] - b[4]) < 1e-12 ||
                    std::abs(x[2] - b[2]) < 1e-12 || std::abs(x[2] - b[5]) < 1e-12;
    if (yz) fixed.push_back(static_cast<Index>(p));
  }
  const Eigen::VectorXd exact = field.at_nodes(m);
  const Eigen::VectorXd u = solver_test::direct_reference_solve(*k, load, fixed, exact);
  EXPECT_LT(assembly_max_rel_error(u, exact), 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Meshes, AssemblyPatch,
                         ::testing::Combine(::testing::Values(AssemblyMeshKind::kHex,
                                                              AssemblyMeshKind::kTet,
                                                              AssemblyMeshKind::kMixed),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           return assembly_kind_name(std::get<0>(info.param)) +
                                  (std::get<1>(info.param) ? "Distorted" : "Regular");
                         });

TEST(Assembly, TwoLabelsIsotropicAndAnisotropicWithContinuousFlux) {
  // Label 1 (x < 3 mm) isotropic 0.5, label 2 anisotropic: radial (x) 0.5, tangential 2.0.
  // Across the plane x = 3 the normal flux 0.5 g_x is continuous, so u = a + g . x is the
  // exact solution and Q1 reproduces it, on distorted hexahedra too (the interface nodes
  // keep x = 3).
  for (bool mixed : {false, true}) {
    const double h = 1.5;
    mesh::Mesh m = mixed ? solver_test::mixed_box(3, h) : solver_test::hex_box(4, h);
    const double plane = mixed ? 2 * h : 2 * h;
    solver_test::distort_interior(m, h, 0.2, 7, [&](std::int64_t p, int axis) {
      return axis == 0 && std::abs(m.point(p)[0] - plane) < 1e-12;
    });
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      double cx = 0;
      const int nn = m.cell_size(c);
      for (int i = 0; i < nn; ++i) cx += m.point(m.cell_nodes(c)[i])[0] / nn;
      m.labels[c] = cx < plane ? 1 : 2;
    }
    ConductivityModel sigma;
    sigma.by_label[1] = {0.5, 0.5};
    sigma.by_label[2] = {0.5, 2.0};
    sigma.centre_mm = {-1e12, 0, 0};
    auto k = assemble_stiffness(m, sigma);
    ASSERT_TRUE(k) << k.status().message();
    assembly_expect_symmetric_zero_row_sums(*k);
    const AssemblyLinearField field;
    const Eigen::VectorXd exact = field.at_nodes(m);
    const Eigen::VectorXd u = solver_test::direct_reference_solve(
        *k, Eigen::VectorXd::Zero(m.num_points()), boundary_nodes(m), exact);
    EXPECT_LT(assembly_max_rel_error(u, exact), 1e-10) << (mixed ? "mixed" : "hex");
  }
}

TEST(Assembly, SameBitsForEveryThreadCount) {
  mesh::Mesh m = solver_test::mixed_box(6, 1.0);
  solver_test::distort_interior(m, 1.0, 0.2, 5);
  ConductivityModel sigma;
  sigma.by_label[1] = {0.3, 1.1};
  sigma.centre_mm = {2, 3, 3};
  auto many = assemble_stiffness(m, sigma);
  ASSERT_TRUE(many);
  SparseMatrix one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    auto r = assemble_stiffness(m, sigma);
    ASSERT_TRUE(r);
    one = std::move(*r);
  }
  ASSERT_EQ(one.nonZeros(), many->nonZeros());
  EXPECT_EQ(std::memcmp(one.valuePtr(), many->valuePtr(), sizeof(double) * one.nonZeros()), 0);
  EXPECT_EQ(std::memcmp(one.innerIndexPtr(), many->innerIndexPtr(), sizeof(int) * one.nonZeros()),
            0);
}

TEST(Assembly, UnitCubeHexMatrixHasKnownEntries) {
  // One cube of edge h (mm), sigma s: the Q1 Laplacian times s h L: diagonal 1/3, edge
  // neighbours 0, face and space diagonals -1/12.
  mesh::Mesh m = solver_test::hex_box(1, 2.0);
  auto k = assemble_stiffness(m, assembly_iso(0.5));
  ASSERT_TRUE(k);
  const double f = 0.5 * 2.0 * 1e-3;  // s h L
  EXPECT_NEAR(k->coeff(0, 0), f / 3, 1e-15);
  EXPECT_NEAR(k->coeff(0, 1), 0, 1e-15);  // along an edge
  EXPECT_NEAR(k->coeff(0, 2), 0, 1e-15);
  EXPECT_NEAR(k->coeff(0, 3), -f / 12, 1e-15);  // face diagonal (grid node 3 = local 2)
  EXPECT_NEAR(k->coeff(0, 7), -f / 12, 1e-15);  // space diagonal (grid node 7 = local 6)
  EXPECT_EQ(k->nonZeros(), 64);
}

TEST(Assembly, TensorIsRadialTangential) {
  ConductivityModel sigma;
  sigma.by_label[3] = {0.1, 0.4};
  sigma.centre_mm = {1, 2, 3};
  const double c[3] = {1 + 3, 2 + 4, 3};  // r = (0.6, 0.8, 0)
  const auto s = sigma.tensor(3, c);
  const double r[3] = {0.6, 0.8, 0}, t[3] = {-0.8, 0.6, 0}, z[3] = {0, 0, 1};
  for (int i = 0; i < 3; ++i) {
    double sr = 0, stv = 0, sz = 0;
    for (int j = 0; j < 3; ++j) {
      sr += s[3 * i + j] * r[j];
      stv += s[3 * i + j] * t[j];
      sz += s[3 * i + j] * z[j];
    }
    EXPECT_NEAR(sr, 0.1 * r[i], 1e-15);
    EXPECT_NEAR(stv, 0.4 * t[i], 1e-15);
    EXPECT_NEAR(sz, 0.4 * z[i], 1e-15);
  }
}

TEST(Assembly, LoadsIntegrateConstants) {
  const mesh::Mesh m = solver_test::mixed_box(2, 1.0);  // 4 x 2 x 2 mm
  Eigen::VectorXd load = Eigen::VectorXd::Zero(m.num_points());
  ASSERT_TRUE(add_volume_source(
      m, [](const double*) { return 2.0; }, {}, load));
  EXPECT_NEAR(load.sum(), 2.0 * 16e-9, 1e-20);
  load.setZero();
  const auto faces = boundary_faces(m);
  ASSERT_TRUE(add_face_flux(
      m, faces, [](const double*) { return 3.0; }, {}, load));
  EXPECT_NEAR(load.sum(), 3.0 * (2 * 4 + 4 * 8) * 1e-6, 1e-18);
  // Linear source: the integral of x over the box is the volume times the centre (2 mm).
  load.setZero();
  ASSERT_TRUE(add_volume_source(
      m, [](const double* x) { return x[0]; }, {}, load));
  EXPECT_NEAR(load.sum(), 2.0 * 16e-9, 1e-20);
}

TEST(Assembly, ErrorsAreReported) {
  mesh::Mesh m = solver_test::hex_box(2, 1.0);
  // A label without conductivity.
  m.labels[3] = 9;
  auto r = assemble_stiffness(m, assembly_iso(1.0));
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("label 9"), std::string::npos);
  m.labels[3] = 1;
  // A bad value.
  EXPECT_EQ(assemble_stiffness(m, assembly_iso(-1.0)).status().code(), ErrorCode::kInvalidArgument);
  // Options.
  AssemblyOptions bad;
  bad.length_unit_m = 0;
  EXPECT_EQ(assemble_stiffness(m, assembly_iso(1.0), bad).status().code(),
            ErrorCode::kInvalidArgument);
  bad = {};
  bad.degree = 0;
  EXPECT_FALSE(bad.validate());
  // An inverted cell: swap two nodes of cell 5.
  mesh::Mesh inv = m;
  std::swap(inv.cell_nodes(5)[1], inv.cell_nodes(5)[3]);
  r = assemble_stiffness(inv, assembly_iso(1.0));
  EXPECT_EQ(r.status().code(), ErrorCode::kQualityFailure);
  EXPECT_NE(r.status().message().find("cell 5"), std::string::npos);
  // Surface cells.
  mesh::Mesh tri;
  tri.points = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Index t[3] = {0, 1, 2};
  tri.add_cell(mesh::CellType::kTriangle, t, 1);
  EXPECT_EQ(assemble_stiffness(tri, assembly_iso(1.0)).status().code(),
            ErrorCode::kUnsupportedFormat);
  // Load sizes and faces.
  Eigen::VectorXd load = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(add_volume_source(
                m, [](const double*) { return 1.0; }, {}, load)
                .code(),
            ErrorCode::kInvalidArgument);
  load = Eigen::VectorXd::Zero(m.num_points());
  EXPECT_EQ(add_face_flux(
                m, {{0, 6}}, [](const double*) { return 1.0; }, {}, load)
                .code(),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(add_face_flux(
                m, {{99, 0}}, [](const double*) { return 1.0; }, {}, load)
                .code(),
            ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace voxmesh::fem
