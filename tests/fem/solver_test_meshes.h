// Small structured meshes of boxes for the solver's tests (assembly, solve, error norms):
// hexahedra, Kuhn tetrahedra, a conforming mixed tet/hex/wedge/pyramid mesh, random
// interior distortion, boundary faces and nodes.
#pragma once

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "voxmesh/fem/assembly.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/sets.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::fem::solver_test {

using mesh::CellType;

// Grid of (nx+1)(ny+1)(nz+1) nodes spacing h (mm) from `origin`, x fastest.
inline void add_grid_points(mesh::Mesh& m, int nx, int ny, int nz, double h,
                            const std::array<double, 3>& origin) {
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        m.points.push_back(origin[0] + i * h);
        m.points.push_back(origin[1] + j * h);
        m.points.push_back(origin[2] + k * h);
      }
}

// The 8 corner ids of grid cube (i, j, k) in VTK hexahedron order.
inline std::array<Index, 8> cube_nodes(int nx, int ny, int i, int j, int k) {
  auto id = [&](int a, int b, int c) {
    return static_cast<Index>(a + (nx + 1) * (b + (ny + 1) * c));
  };
  return {id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
          id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
}

inline mesh::Mesh hex_box(int n, double h, Label label = 1) {
  mesh::Mesh m;
  add_grid_points(m, n, n, n, h, {0, 0, 0});
  m.set_uniform(CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto c = cube_nodes(n, n, i, j, k);
        m.add_cell(CellType::kHexahedron, c.data(), label);
      }
  return m;
}

// Every cube split into the 6 Kuhn tets around its diagonal 0-6 (conforming).
inline mesh::Mesh tet_box(int n, double h, Label label = 1) {
  mesh::Mesh m;
  add_grid_points(m, n, n, n, h, {0, 0, 0});
  m.set_uniform(CellType::kTetrahedron);
  const auto& info = mesh::cell_info(CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto c = cube_nodes(n, n, i, j, k);
        for (int t = 0; t < info.num_tets; ++t) {
          const Index tet[4] = {c[info.tets[t][0]], c[info.tets[t][1]], c[info.tets[t][2]],
                                c[info.tets[t][3]]};
          m.add_cell(CellType::kTetrahedron, tet, label);
        }
      }
  return m;
}

inline double orient3(const mesh::Mesh& m, Index a, Index b, Index c, Index d) {
  const double* p = m.point(a);
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = m.point(b)[k] - p[k];
    v[k] = m.point(c)[k] - p[k];
    w[k] = m.point(d)[k] - p[k];
  }
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
         u[2] * (v[0] * w[1] - v[1] * w[0]);
}

// Appends cells in VTK's positive orientation whatever order the caller gives.
inline void add_tet(mesh::Mesh& m, Index a, Index b, Index c, Index d, Label l) {
  if (orient3(m, a, b, c, d) < 0) std::swap(b, c);
  const Index n[4] = {a, b, c, d};
  m.add_cell(CellType::kTetrahedron, n, l);
}
// Wedge: triangle (a b c) and the translated (d e f).
inline void add_wedge(mesh::Mesh& m, Index a, Index b, Index c, Index d, Index e, Index f,
                      Label l) {
  // VTK: (p1-p0) x (p2-p0) points away from the top triangle.
  if (orient3(m, a, b, c, d) > 0) {
    std::swap(b, c);
    std::swap(e, f);
  }
  const Index n[6] = {a, b, c, d, e, f};
  m.add_cell(CellType::kWedge, n, l);
}
// Pyramid: base (a b c d) in cyclic order, apex e.
inline void add_pyramid(mesh::Mesh& m, Index a, Index b, Index c, Index d, Index e, Label l) {
  if (orient3(m, a, b, c, e) < 0) std::swap(b, d);
  const Index n[5] = {a, b, c, d, e};
  m.add_cell(CellType::kPyramid, n, l);
}

// A conforming mixed mesh on 4 x n x n cubes (spacing h), slabs along x:
//   i = 0: hexahedra, cubes of 6 pyramids around an extra centre node, and a z-column
//          of wedge pairs (all their faces towards other slabs are quadrilaterals);
//   i = 1: transition cubes, a pyramid on the x-low face (apex node 6) + 4 Kuhn tets;
//   i = 2: Kuhn tets;
//   i = 3: wedge pairs extruded along x (triangles on the x faces, Kuhn's diagonals).
inline mesh::Mesh mixed_box(int n, double h, Label label = 1) {
  mesh::Mesh m;
  const int nx = 4;
  add_grid_points(m, nx, n, n, h, {0, 0, 0});
  const auto& hex = mesh::cell_info(CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < nx; ++i) {
        const auto c = cube_nodes(nx, n, i, j, k);
        if (i == 0) {
          if (j == 0) {  // wedges extruded along z, cut plane x = y
            add_wedge(m, c[0], c[1], c[2], c[4], c[5], c[6], label);
            add_wedge(m, c[0], c[2], c[3], c[4], c[6], c[7], label);
          } else if ((j + k) % 2 == 0) {
            m.add_cell(CellType::kHexahedron, c.data(), label);
          } else {
            const Index centre = static_cast<Index>(m.num_points());
            for (int d = 0; d < 3; ++d) {
              m.points.push_back(0.125 * (m.point(c[0])[d] + m.point(c[6])[d]) * 4);
            }
            for (int f = 0; f < hex.num_faces; ++f) {
              const int* fn = hex.faces[f].nodes;
              add_pyramid(m, c[fn[0]], c[fn[1]], c[fn[2]], c[fn[3]], centre, label);
            }
          }
        } else if (i == 1) {
          add_pyramid(m, c[0], c[3], c[7], c[4], c[6], label);
          for (int t : {0, 1, 2, 4}) {  // the Kuhn tets off the x-low face
            add_tet(m, c[hex.tets[t][0]], c[hex.tets[t][1]], c[hex.tets[t][2]], c[hex.tets[t][3]],
                    label);
          }
        } else if (i == 2) {
          for (int t = 0; t < hex.num_tets; ++t) {
            add_tet(m, c[hex.tets[t][0]], c[hex.tets[t][1]], c[hex.tets[t][2]], c[hex.tets[t][3]],
                    label);
          }
        } else {  // wedges along x, cut plane y = z: triangles (0,0)-(1,0)-(1,1), (0,0)-(1,1)-(0,1)
          add_wedge(m, c[0], c[3], c[7], c[1], c[2], c[6], label);
          add_wedge(m, c[0], c[7], c[4], c[1], c[6], c[5], label);
        }
      }
  return m;
}

// Axis-aligned bounding box of the points.
inline std::array<double, 6> bounds(const mesh::Mesh& m) {
  std::array<double, 6> b{1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
  for (std::int64_t p = 0; p < m.num_points(); ++p)
    for (int k = 0; k < 3; ++k) {
      b[k] = std::min(b[k], m.point(p)[k]);
      b[3 + k] = std::max(b[3 + k], m.point(p)[k]);
    }
  return b;
}

inline bool on_box_boundary(const mesh::Mesh& m, std::int64_t p, const std::array<double, 6>& b) {
  for (int k = 0; k < 3; ++k) {
    const double x = m.point(p)[k];
    if (std::abs(x - b[k]) < 1e-12 || std::abs(x - b[3 + k]) < 1e-12) return true;
  }
  return false;
}

// Moves every node off the box boundary by up to `fraction` x h per coordinate (uniform
// random): non-affine cells with non-planar faces. `keep` may pin a coordinate (e.g. a
// label interface plane): keep(p, axis) true leaves that coordinate.
inline void distort_interior(mesh::Mesh& m, double h, double fraction, unsigned seed,
                             const std::function<bool(std::int64_t, int)>& keep = {}) {
  const auto b = bounds(m);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-fraction * h, fraction * h);
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (on_box_boundary(m, p, b)) continue;
    for (int k = 0; k < 3; ++k) {
      const double d = u(rng);
      if (!keep || !keep(p, k)) m.points[3 * p + k] += d;
    }
  }
}

inline std::vector<Index> boundary_nodes(const mesh::Mesh& m) {
  const auto b = bounds(m);
  std::vector<Index> nodes;
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (on_box_boundary(m, p, b)) nodes.push_back(static_cast<Index>(p));
  }
  return nodes;
}

// Boundary faces of the mesh (outward), optionally only those whose nodes all satisfy
// `select(x)`.
inline std::vector<mesh::CellFace> boundary_faces(
    const mesh::Mesh& m, const std::function<bool(const double*)>& select = {}) {
  const mesh::NodeCells inc = mesh::node_cells(m);
  const mesh::FaceTable table = mesh::build_faces(m, inc, mesh::FaceSelection::kBoundary);
  std::vector<mesh::CellFace> faces;
  for (const mesh::Face& f : table.faces) {
    if (!f.boundary()) continue;
    const auto nodes = mesh::face_nodes(m, f);
    bool ok = true;
    for (int i = 0; i < 4 && nodes[i] >= 0; ++i) {
      if (select && !select(m.point(nodes[i]))) ok = false;
    }
    if (ok) faces.push_back({f.cell[0], f.local[0]});
  }
  return faces;
}

// Solves K u = load with u = values_all on `fixed` by a direct factorisation (LDLT) of the
// reduced system: the reference, independent of solve.cpp. values_all has #points entries
// (only those of the fixed nodes are read).
inline Eigen::VectorXd direct_reference_solve(const SparseMatrix& k, const Eigen::VectorXd& load,
                                              const std::vector<Index>& fixed,
                                              const Eigen::VectorXd& values_all) {
  const Eigen::Index n = k.rows();
  std::vector<int> map(n, 0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (Index f : fixed) {
    map[f] = -1;
    u[f] = values_all[f];
  }
  int nf = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (map[i] >= 0) map[i] = nf++;
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd b(nf);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (map[i] < 0) continue;
    b[map[i]] = load[i];
    for (SparseMatrix::InnerIterator it(k, i); it; ++it) {
      if (map[it.col()] >= 0)
        t.emplace_back(map[i], map[it.col()], it.value());
      else
        b[map[i]] -= it.value() * u[it.col()];
    }
  }
  Eigen::SparseMatrix<double> kff(nf, nf);
  kff.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(kff);
  const Eigen::VectorXd x = ldlt.solve(b);
  for (Eigen::Index i = 0; i < n; ++i)
    if (map[i] >= 0) u[i] = x[map[i]];
  return u;
}

}  // namespace voxmesh::fem::solver_test
