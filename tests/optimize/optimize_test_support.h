// Helpers the optimiser's tests share.
#pragma once

#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::optimize::test_support {

// 1 for every node on a boundary or interface face, 0 for the rest.
inline std::vector<char> boundary_nodes(const mesh::Mesh& m) {
  const mesh::NodeCells inc = mesh::node_cells(m);
  const mesh::FaceTable faces =
      mesh::build_faces(m, inc, mesh::FaceSelection::kBoundaryAndInterface);
  std::vector<char> b(m.num_points(), 0);
  for (const mesh::Face& f : faces.faces) {
    for (Index p : mesh::face_nodes(m, f)) {
      if (p >= 0) b[p] = 1;
    }
  }
  return b;
}

}  // namespace voxmesh::optimize::test_support
