// Sliver repair (`voxmesh mesh --repair-below DEG`) by node relocation, flips and edge
// collapses: the nodes of every tet whose smallest dihedral angle is below a bound are
// moved, one at a time, to where the worst tet around them is better; then bad tets are
// re-split by flips inside one label, and short edges of bad tets collapsed where the
// labels' and interfaces' topology allows. The quality module's repair step for cut and
// smoothed tet meshes (marching tetrahedra leaves cone tets and tets around warped nodes
// below 10 degrees).
//
// What may move (roles as in boundary_smoothing.h): interior nodes freely; surface nodes
// within their tangent plane (the normal from their surface's triangles), at most a third
// of their mean surface edge, so a boundary moves by O(step^2 / radius); curve nodes along
// their curve's tangent; nodes on image border planes stay in them; fixed nodes and the
// nodes of cells other than tets never move. A surface or curve node none of whose
// constrained candidates helps tries them again unconstrained, within `leave_surface` of
// its mean boundary edge of where it was before its first such move (0.1 voxel at the
// default: the interfaces' mean distance is unchanged, tested).
//
// Candidates per node: the smart-Laplacian move towards the centroid of its neighbours
// (surface and curve nodes: of their surface or curve neighbours, then constrained), at
// 1, 1/2 and 1/4, and for each bad tet around it a move away from the opposite face
// along its normal (the way out of a sliver or a cap), at 0.3, 0.15 and 0.05 of that tet's
// mean edge, and down the gradient of its smallest angle's key (central differences), at
// 0.2, 0.1, 0.05 and 0.02 of it; each constrained as above.
//
// Acceptance (why it never makes the mesh worse): a candidate is valid when every tet
// around the node stays positive, no tet at or above the bound falls below it, no tet
// falls below the current worst around the node, and no tet's largest angle grows beyond
// max(max_dihedral_deg, its own); the valid candidate with the fewest bad
// tets around the node, then the best worst angle, is taken when it has fewer bad tets
// than now, or as many and a strictly better worst angle. So the number of bad tets never
// rises and the worst angle around a moved node never falls.
//
// Flips (after each relocation pass): for each bad tet, the best of the 2-3 flips across
// its faces and the removals of its edges (the n = 3..7 tets around an edge become 2n - 4
// over a triangulation of their ring, every triangulation tried; 3-2 is n = 3), among
// tets of its label only, taken when the new tets' worst smallest angle is strictly
// better, none is inverted, the volume is the same and no largest angle grows beyond
// max(max_dihedral_deg, the old tets' largest). The re-split region keeps its outer faces,
// so every boundary and interface triangle stays (tested).
//
// Collapses (after the flips, in the same pass): an edge of a bad tet, node b merged into
// node a, when b is not on the mesh's outer boundary (so the region around a and b keeps
// its outer faces and its new tets, all positive, tile exactly the old region; an outer
// boundary moved by a collapse could cross another part of the mesh across a thin gap,
// which no local test sees), b's material pairs and border planes are among a's, the interface
// triangles of the region around a and b, renamed, are exactly those after (so no layer is
// squeezed out, no component lost: every label's pieces and every interface's Euler
// characteristic stay, tested), no tet repeats, and the region's worst angle gets strictly
// better. Merged nodes are dropped at the end (the mesh's node ids change).
//
// Measured (tets below 10 degrees after marching -> relocation alone -> with flips -> with
// collapses -> with leaving): digimouse 9,741 -> 132 -> 30 -> 5 -> 1; colin27 (5 tissues)
// 36,880 -> 431 -> 89 -> 23 -> 3 (measured before collapses kept off the outer boundary;
// with that rule colin27 ends at 5, the mouse still at 1).
// Passes repeat until none moves a node, flips or collapses; if bad tets are then left
// next to collapsed regions (whose nodes are frozen until the boundary graph is rebuilt),
// the graph is rebuilt once and the passes start again.
// Sequential and deterministic (the nodes of bad tets are few).
#pragma once

#include <cstdint>

#include "voxmesh/boundary/boundary_smoothing.h"
#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::boundary {

struct SliverRepairOptions {
  double below_deg = 10.0;  // tets with a smaller dihedral angle are repaired, in (0, 60)
  int max_passes = 5;       // in [1, 100]
  // No move lets a tet's largest dihedral angle exceed max(this, its own), in (90, 180].
  double max_dihedral_deg = 170.0;
  // After each relocation pass, 2-3 flips and edge removals of the bad tets inside one label
  // (meshes of tets only, without per-cell data or face sets; others are left unflipped).
  bool flips = true;
  // Then collapses of short edges of bad tets (needs flips' conditions, and no per-node
  // data or node sets: merged nodes are dropped).
  bool collapses = true;
  // A surface or curve node none of whose moves within its surface or curve helps may
  // leave it, in total by at most this fraction of its mean surface or curve edge (0:
  // never), in [0, 0.5].
  double leave_surface = 0.1;
  Status validate() const;
};

struct SliverRepairReport {
  double below_deg = 0;
  std::int64_t bad_before = 0, bad_after = 0;  // tets below the bound
  std::int64_t bad_fixed = 0;                  // of bad_after: tets none of whose nodes may move
  double min_dihedral_before_deg = 0, min_dihedral_after_deg = 0;       // over all tets
  std::int64_t interior_moves = 0, surface_moves = 0, curve_moves = 0;  // relocations taken
  // Flips taken: 2-3 (one more cell each) and edge removals (n tets around an edge become
  // 2n - 4, n = 3..7).
  std::int64_t flips_2_3 = 0, edge_removals = 0;
  std::int64_t off_surface_moves = 0;  // of the surface and curve moves: leaving it
  std::int64_t collapses = 0;  // edges collapsed (one node and the tets around the edge fewer)
  int passes = 0;
  double seconds = 0;
};

// Moves mesh.points in place. `mesh`: positively oriented tets (other cells' nodes stay).
// Errors: kInvalidArgument for bad options, a mesh that is not 3-D or node masks whose
// size is not #points or 0.
Result<SliverRepairReport> repair_slivers(mesh::Mesh& mesh, const SliverRepairOptions& options,
                                          const BorderPlanes& planes = {});

}  // namespace voxmesh::boundary
