// Conforming elements from a balanced CellOctree (octree.h): graded tetrahedra, or
// hexahedra with tetrahedral/pyramidal transition cells (hybrid).
//
// Every cell is either PLAIN (no hanging node on its boundary and no coarser neighbour
// across a face) or a TRANSITION cell. Plain cells are split like bricks: tet5 or tet6
// (brick_mesher.h) on the cell's own scale, or kept as one hexahedron (hybrid).
// A transition cell gets a node at its centre C and becomes the cones from C over a
// triangulation (or, in hybrid, quads) of each of its six faces. Each face is
// triangulated by a rule that depends only on the face, never on the cell, so the two
// cells sharing a face see the same triangles:
//
//   (a) the face has a centre node or hanging edge midpoints (a finer neighbour across
//       it, or finer cells along its edges): fan from the face centre F over the face's
//       corners and existing edge midpoints. F is a node of the mesh (the finer cells'
//       corner, or a new node shared by the two cells).
//           v3 ---- m2 ---- v2
//           |  \     |    / |       corners v, edge midpoints m (those that exist),
//           |    \   |  /   |       face centre F: triangles (p, next p, F) around
//           m3 ---- F ---- m1       the boundary
//           |    /   |  \   |
//           |  /     |    \ |
//           v0 ---- m0 ---- v1
//   (b) the neighbour across is one level coarser (the face is a quarter of the coarse
//       face, which the coarse side fans as in (a)): the diagonal through the corner that
//       is the coarse face's centre.
//   (c) otherwise (same-level neighbour, or the mesh boundary): tet6 and hybrid-tet:
//       the diagonal from the face's lowest to its highest corner (Kuhn, as tet6 bricks);
//       tet5: the diagonal joining the corners of odd parity on the cell's scale (as
//       tet5 bricks); hybrid: the face stays a quad (a pyramid from C), matching a
//       hexahedral neighbour.
//
// Angle bound (index space, cubic cells): every transition tetrahedron is one of three
// shapes, a Kuhn simplex (C, F, m, v), a quarter-pyramid tet (C, F, v, v') and a
// half-face tet (C, v, v', v''), each with dihedral angles in [45, 120] degrees; plain
// cells add the tet5 and tet6 brick shapes (>= 45 degrees). So no tetrahedron from a
// transition is below 45 degrees. Anisotropic spacing scales this as for bricks.
//
// Nodes: brick-lattice points used by some cell (corners, edge midpoints, face and cell
// centres of cells above level 0) plus one centre node per level-0 transition cell,
// numbered slice by slice (lattice plane k, then the level-0 centres between planes k
// and k + 1), so the bandwidth stays about one slice of nodes. Cells are emitted in the
// octree's slice order. Orientation as for bricks: positive in voxel-corner index space,
// node order flipped for mirrored frames.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/lattice.h"
#include "voxmesh/voxel/octree.h"

namespace voxmesh::voxel {

enum class GradedElement { kTet5, kTet6, kHybrid };
const char* graded_element_name(GradedElement e);

// The smallest dihedral angle (degrees) of any tetrahedron the transition rules create
// in a cubic cell (see above).
inline constexpr double kTransitionMinDihedralDeg = 45.0;

struct GradedNodes {
  // Lattice-point node ids (node_of_lattice, -1 unused) and the positions of ALL nodes
  // (#nodes x 3, voxel-corner coordinates), ready for boundary::shift_nodes, which moves
  // only lattice points.
  LatticeNodes lattice;
  // Nodes placed at the centre of their cell or face (transition-cell centres and the
  // fan centres of faces that are not split): after nodes move they go back to the mean
  // of `corners` (8 for a cell, 4 for a face), so cones keep their apex inside.
  struct Centre {
    Index node;
    std::array<Index, 8> corners;  // the last 4 are -1 for a face centre
  };
  std::vector<Centre> centres;
};

struct GradedReport {
  std::int64_t plain_cells = 0, transition_cells = 0;
  std::int64_t tets = 0, pyramids = 0, hexes = 0;
};

struct GradedMesh {
  mesh::Mesh mesh;  // cells and labels; points empty (they are nodes.lattice.positions)
  GradedNodes nodes;
  GradedReport report;
};

// Errors: kTooLarge when node ids or connectivity would overflow.
Result<GradedMesh> emit_graded_elements(const BrickGrid& grid, const CellOctree& tree,
                                        GradedElement element);

// Puts every centre node back at the mean of its corners (after shifting).
void recentre_nodes(GradedNodes& nodes);

}  // namespace voxmesh::voxel
