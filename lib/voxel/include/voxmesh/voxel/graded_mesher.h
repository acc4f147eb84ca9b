// Conforming elements from a balanced CellOctree (octree.h): graded tetrahedra, or
// hexahedra with tetrahedral/pyramidal transition cells (hybrid).
//
// Every cell is either PLAIN (no hanging node on its boundary) or a TRANSITION cell
// (hanging edge midpoints or a split face, i.e. finer cells along its edges or across a
// face). Plain cells are split on their own scale:
//   tet6:   Kuhn split around the diagonal from the cell's ODD corner (each coordinate an
//           odd multiple of the cell edge) to its antipode: six tets, every face diagonal
//           through the face's odd-odd corner;
//   tet5:   the brick split whose face diagonals join the corners of EVEN parity on the
//           cell's scale (the mirror of the isotropic tet5's convention);
//   hybrid: one hexahedron.
// A transition cell gets a node at its centre C and becomes the cones from C over its six
// faces. Each face is triangulated by a rule that depends only on the face, never on the
// cell, so the two cells sharing it see the same triangles:
//   fan faces (a finer neighbour across, or hanging midpoints on its edges):
//     split, or 3-4 midpoints: fan from the face centre F over the corners and midpoints;
//           v3 ---- m2 ---- v2
//           |  \     |    / |       corners v, edge midpoints m (those that exist),
//           |    \   |  /   |       face centre F: triangles (p, next p, F) around
//           m3 ---- F ---- m1       the boundary
//           |    /   |  \   |
//           |  /     |    \ |
//           v0 ---- m0 ---- v1
//     1-2 midpoints, not split: fan from a midpoint (see emit_midpoint_fan);
//     hybrid, split: the quarters (v, m, F, m') stay quads (pyramids), matching the
//     hexahedra across.
//   plain and coarse faces (the neighbour across one level coarser, or same level, or
//   none): tets take the diagonal through the odd-odd corner (tet5: joining the even
//   corners, the same on coarse faces, which lie on even planes); on a coarse face that
//   corner is the coarse face's centre, so the coarse side's fan matches. Hybrid: quad.
// So a cell next to a coarser one is not a transition cell: only the coarse side pays.
//
// Angle bound (index space, cubic cells): transition tets are cones from C over these
// triangles; their dihedral angles lie in [30, 125.3] degrees (the midpoint fans give the
// 30; the centre fans and diagonals 45 to 120). Plain cells give the tet5 and tet6 brick
// shapes (>= 45). So no tetrahedron is below 30 degrees. Anisotropic spacing scales this
// as for bricks, and bricks clipped by the image border (when e_min does not divide the
// image size) are boxes, split as in the isotropic mesh (they stay level 0).
//
// Nodes: the brick-lattice points some cell uses (corners, hanging midpoints, centres of
// transition cells and of their centre-fanned faces; a level-0 cell has no hanging node, so
// it is never a transition cell), numbered slice by slice as the isotropic lattice, so the
// bandwidth stays about one slice of nodes. Cells are emitted in the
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
inline constexpr double kTransitionMinDihedralDeg = 30.0;

struct GradedNodes {
  // Node ids per lattice point (node_of_lattice, -1 unused) and their positions (#nodes
  // x 3, voxel-corner coordinates), ready for boundary::shift_nodes.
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
