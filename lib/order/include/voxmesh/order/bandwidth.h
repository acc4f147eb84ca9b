// Bandwidth of the node numbering: max over elements of (max node id - min node id) + 1.
// It bounds the half-bandwidth of the FE stiffness matrix.
#pragma once

#include <cstdint>

#include "voxmesh/mesh/mesh.h"

namespace voxmesh::order {

std::int64_t bandwidth(const mesh::Mesh& mesh);

}  // namespace voxmesh::order
