// Small structured meshes built by hand for the mesh module's tests (the mesh module
// sits below the voxel mesher, so its tests cannot use it).
#pragma once

#include <array>

#include "voxmesh/mesh/mesh.h"

namespace voxmesh::mesh::testing {

// n x n x n unit hexahedra on nodes (i, j, k), x fastest; cell labels 1 for x < n/2,
// 2 otherwise. With `kuhn`, each hex is split into its 6 Kuhn tets (conforming).
inline Mesh cube_grid(int n, bool kuhn = false) {
  Mesh m;
  const int l = n + 1;
  for (int k = 0; k < l; ++k)
    for (int j = 0; j < l; ++j)
      for (int i = 0; i < l; ++i)
        m.points.insert(m.points.end(), {double(i), double(j), double(k)});
  m.set_uniform(kuhn ? CellType::kTetrahedron : CellType::kHexahedron);
  static constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                        {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const CellTypeInfo& hex = cell_info(CellType::kHexahedron);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Index v[8];
        for (int c = 0; c < 8; ++c)
          v[c] = (i + kCorner[c][0]) + l * ((j + kCorner[c][1]) + l * (k + kCorner[c][2]));
        const Label label = 2 * i < n ? 1 : 2;
        if (!kuhn) {
          m.add_cell(CellType::kHexahedron, v, label);
          continue;
        }
        for (int t = 0; t < hex.num_tets; ++t) {
          Index tv[4];
          for (int q = 0; q < 4; ++q) tv[q] = v[hex.tets[t][q]];
          m.add_cell(CellType::kTetrahedron, tv, label);
        }
      }
  return m;
}

}  // namespace voxmesh::mesh::testing
