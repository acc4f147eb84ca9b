// Keeping node-shifted elements valid: the one module that owns it.
//
// Two mechanisms, both "put a shifted node back where it came from":
//   * before emission, on the brick lattice: hexahedra whose warped boundary faces vote
//     for both diagonal classes (see voxel::hex_split_conflict_nodes) get their nodes
//     put back until no conflict is left (flatten_hex_split_conflicts);
//   * after emission, on the Mesh, as the finishing stage's repair strategy: the nodes
//     of invalid cells go back to the positions held in the point attribute
//     kUnshiftedPositionAttribute (restore_unshifted_nodes). Node shifting with
//     S <= 0.3 never needs it in theory; it is there so that nothing invalid ships.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::boundary {

// Point attribute (float64 x 3, physical mm) that a shifting producer hands to the
// finishing stage: every node's position before shifting.
inline constexpr const char* kUnshiftedPositionAttribute = "voxmesh_unshifted_position";

struct FlattenReport {
  int rounds = 0;                   // conflict scans that found something to put back
  std::int64_t nodes_put_back = 0;  // nodes that had moved and were put back
  std::int64_t conflicts_left = 0;  // > 0 only when max_rounds ran out
  bool converged() const { return conflicts_left == 0; }
};

// Puts the nodes of conflicting hex faces back to `unshifted` (lattice voxel-corner
// coordinates, as lattice.positions) until no conflict is left or `max_rounds` scans
// have put nodes back. Each round only ever restores nodes, so it terminates: in the
// worst case every node is back and no face is warped.
FlattenReport flatten_hex_split_conflicts(const voxel::BrickGrid& grid,
                                          voxel::LatticeNodes& lattice,
                                          const std::vector<double>& unshifted,
                                          int max_rounds = 100);

// Mixed meshes (graded hybrid: hexahedra and pyramids): the same care as
// flatten_hex_split_conflicts, on the Mesh. Each warped boundary quad should be split along
// its inward diagonal by the common cuts (pyramid: tets 0124 and 0234; hexahedron: the
// central tet on local corners 1, 3, 4, 6). Pyramids rotate their base; hexahedra take
// whichever of their two numberings their warped boundary faces vote for (weighted by
// warp), and the nodes of the faces that lost the vote go back to
// kUnshiftedPositionAttribute, until no boundary quad is split outward or `max_rounds`
// rounds have put nodes back. Only node order changes otherwise: cells stay the same.
FlattenReport orient_boundary_quads(mesh::Mesh& mesh, int max_rounds = 100);

// Repair strategy for shifted meshes: puts every node of the given cells back to its
// kUnshiftedPositionAttribute position. Returns how many nodes moved (0: nothing left
// to try, e.g. no such attribute).
std::int64_t restore_unshifted_nodes(mesh::Mesh& mesh, const std::vector<std::int64_t>& cells);

}  // namespace voxmesh::boundary
