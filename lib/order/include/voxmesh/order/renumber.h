// Node renumbering for a small bandwidth (the profile of the FE system matrix).
#pragma once

#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::order {

// Reverse Cuthill-McKee (Cuthill & McKee 1969; George's reversal): breadth-first
// search from a pseudo-peripheral vertex of each connected component (found by
// repeated BFS, George & Liu 1979), neighbours visited by increasing degree (ties by
// id, so the result is deterministic), the whole order reversed. Returns new_of_old
// (a permutation of the graph's vertices), ready for mesh::permute_nodes.
std::vector<Index> reverse_cuthill_mckee(const mesh::Graph& graph);

}  // namespace voxmesh::order
