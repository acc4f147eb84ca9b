// Guarded boundary smoothing of a tetrahedral mesh (`voxmesh mesh --smooth-iterations N`):
// Taubin's lambda/mu low-pass filter (Taubin 1995, "A signal processing approach to fair
// surface design") on the nodes of the mesh's outer boundary and of its material
// interfaces, with every move checked against the tets around the node.
//
// Node roles, from the boundary and interface faces around each node (a face's pair is
// the two labels on its sides, label 0 = outside the mesh):
//   surface  one pair: smoothed over its neighbours on faces of that pair (the umbrella
//            operator, uniform weights);
//   curve    three pairs of three materials (a curve where three materials meet, the
//            outside counting as one) and exactly two neighbours along edges that carry
//            three pairs: smoothed along the curve only (a 1-D umbrella), so the curve is
//            not smeared into the surfaces;
//   fixed    everything else on the boundary: points where four or more materials meet,
//            ends and branches of curves, nodes where a layer is pinched (two pairs of
//            three materials: two parallel surfaces through one node), nodes of cells
//            other than tets, curve nodes on an image border plane, nodes on three
//            border planes;
//   interior untouched.
// Image border planes (BorderPlanes): the border is a cut through tissue, not an
// anatomical surface, so a node on one plane moves only within it, a node on two (a box
// edge) only along their line.
//
// One iteration is a lambda step (shrinking, lambda > 0) then a mu step (inflating,
// mu = 1 / (pass_band - 1 / lambda) < -lambda), which keeps the low frequencies of the
// surface and so its volume (Taubin's pass-band k_PB). The displacements of a step are
// computed from the positions at its start (Jacobi), keeping only their component along
// the surface normal (curves: across the curve), less the area-weighted mean normal step
// of the node's surface (no surface moves as a whole, so label volumes stay). They are
// then applied in chunks of consecutive node ids, even chunks in parallel, then odd ones,
// each node against the current positions of its neighbours; no tet spans a chunk, so
// the result is the same for every thread count. A node's inflating step never exceeds
// the fraction of its shrinking step the guard let it take.
//
// The guard (why no move can spoil the mesh): a move is taken only when every tet around
// the node keeps a positive volume, a smallest dihedral angle of at least
// min(min_dihedral_deg, the tet's own smallest before smoothing) and a largest of at most
// max(max_dihedral_deg, its own largest before). A refused move is halved up to
// max_halvings times, then skipped. So no element is inverted, none is pushed beyond the
// bounds, and a tet already beyond one never gets worse in it.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::boundary {

struct BoundarySmoothingOptions {
  int iterations = 0;              // lambda/mu pairs, in [0, 1000] (0: nothing moves)
  double lambda = 0.5;             // the shrinking step, in (0, 1]
  double pass_band = 0.1;          // Taubin's k_PB, in (0, 1): mu = 1 / (pass_band - 1 / lambda)
  double min_dihedral_deg = 10.0;  // the guard's bound (degrees), in [0, 60)
  // The guard's bound on the largest dihedral angle (degrees), in (90, 180]: measured on
  // the heads, with a min-angle guard alone the largest angle reached 170.1-178.7 degrees
  // after smoothing (167.0-174.8 after the sliver repair alone).
  double max_dihedral_deg = 170.0;
  int max_halvings = 3;  // a refused move is tried at 1/2, 1/4, ... of it, [0, 20]
  double mu() const { return 1.0 / (pass_band - 1.0 / lambda); }
  Status validate() const;
};

// The image's border planes, for voxel meshes: per node a bit mask (bit 2a: the low plane
// of index axis a, bit 2a+1: the high one; empty: no planes), and per axis the planes'
// unit normal in the mesh's frame.
struct BorderPlanes {
  std::vector<std::uint8_t> node_planes;  // #points, or empty
  std::array<std::array<double, 3>, 3> axis_normal{};
};

struct LabelVolume {
  Label label = 0;
  double before_mm3 = 0, after_mm3 = 0;
};

struct BoundarySmoothingReport {
  int iterations = 0;
  double lambda = 0, mu = 0;
  // Boundary and interface nodes by role (header); border: surface nodes held in a
  // border plane or on a box edge.
  std::int64_t surface_nodes = 0, curve_nodes = 0, fixed_nodes = 0, border_nodes = 0;
  // Over all steps: moves taken whole, taken shortened (halved), refused.
  std::int64_t moves = 0, shortened_moves = 0, refused_moves = 0;
  // Final against input position, over the surface and curve nodes.
  double mean_displacement_mm = 0, max_displacement_mm = 0;
  // Smallest dihedral angle of the tets around surface and curve nodes (0 when none).
  double min_dihedral_before_deg = 0, min_dihedral_after_deg = 0;
  std::vector<LabelVolume> volumes;  // per label of the mesh, ascending
  double max_volume_change = 0;      // max over labels of |after - before| / before
  double seconds = 0;
};

// Moves mesh.points in place. `mesh`: positively oriented cells; nodes of cells that are
// not tets stay fixed. Errors: kInvalidArgument for bad options, a mesh that is not 3-D
// or a node_planes size that is not #points or 0.
Result<BoundarySmoothingReport> smooth_boundary(mesh::Mesh& mesh,
                                                const BoundarySmoothingOptions& options,
                                                const BorderPlanes& planes = {});

}  // namespace voxmesh::boundary
