// Structured hexahedral blocks for tests of several structures in one mesh (fit scoring,
// interpenetration, separation).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>

#include "voxmesh/mesh/mesh.h"

namespace voxmesh::testutil {

using BlockMap = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

// A block of n[0] x n[1] x n[2] hexes filling the box [lo, hi] of a parameter space, its
// points mapped by `map` (identity when empty), all of label `label`.
inline mesh::Mesh hex_block(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                            std::array<int, 3> n, Label label, const BlockMap& map = {}) {
  mesh::Mesh m;
  for (int k = 0; k <= n[2]; ++k)
    for (int j = 0; j <= n[1]; ++j)
      for (int i = 0; i <= n[0]; ++i) {
        Eigen::Vector3d p = lo + Eigen::Vector3d(double(i) / n[0] * (hi[0] - lo[0]),
                                                 double(j) / n[1] * (hi[1] - lo[1]),
                                                 double(k) / n[2] * (hi[2] - lo[2]));
        if (map) p = map(p);
        m.points.insert(m.points.end(), {p[0], p[1], p[2]});
      }
  const auto id = [&](int i, int j, int k) { return Index(i + (n[0] + 1) * (j + (n[1] + 1) * k)); };
  m.set_uniform(mesh::CellType::kHexahedron);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Index v[8] = {
            id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        m.add_cell(mesh::CellType::kHexahedron, v, label);
      }
  return m;
}

// Appends mesh b to a as a separate body (its own nodes).
inline void append_body(mesh::Mesh* a, const mesh::Mesh& b) {
  const Index offset = Index(a->num_points());
  a->points.insert(a->points.end(), b.points.begin(), b.points.end());
  for (std::int64_t c = 0; c < b.num_cells(); ++c) {
    Index v[8];
    for (int i = 0; i < b.cell_size(c); ++i) v[i] = b.cell_nodes(c)[i] + offset;
    a->add_cell(b.cell_type(c), v, b.labels[c]);
  }
}

}  // namespace voxmesh::testutil
