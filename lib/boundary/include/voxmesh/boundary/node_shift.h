// Node shifting (Camacho et al. 1997; vgrid "-shift"; FieldTrip's hexahedral meshes):
// smooths the staircase of a brick mesh by moving boundary nodes.
//
// For each mesh node, look at the labels of the 8 bricks around it. A label held by 1 to
// 3 of them is a minority. Let c be the mean of the centres of ALL minority bricks
// (several minorities are pooled). The node moves to (1 - S) x + S c.
//   * Background counts as a material, so the outer surface is smoothed too.
//   * Outside the image the border brick is replicated (mirrored across the border),
//     so nodes on the image border slide within the border plane: the image border is
//     a cut through tissue, not an anatomical surface.
//   * A node that touches background (a surface node) uses `surface_factor`; a node
//     among two or more tissues only (an interface node) uses `interface_factor`.
//     Either may be 0 to switch that kind of shifting off.
// With S <= 0.3 the worst hexahedron scaled Jacobian is 1 - 3 S (>= 0.1); S >= 1/3 can
// invert elements, so S is limited to [0, 0.3] unless the caller untangles the mesh
// afterwards (the mesh optimiser, pipeline::VoxelMeshOptions::improve), which may raise
// max_factor up to kMaxImprovedFactor.
#pragma once

#include <cstdint>

#include "voxmesh/core/status.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::boundary {

struct NodeShiftOptions {
  double surface_factor = 0.0;    // S at nodes touching background, in [0, 0.3]
  double interface_factor = 0.0;  // S at nodes between tissues only, in [0, 0.3]
  static constexpr double kMaxFactor = 0.3;
  static constexpr double kMaxImprovedFactor = 0.49;  // below 0.5: nodes stay in their voxel
  // The limit validate() enforces, in [kMaxFactor, kMaxImprovedFactor]; above kMaxFactor
  // only for callers that repair inverted elements afterwards.
  double max_factor = kMaxFactor;
  bool enabled() const { return surface_factor > 0 || interface_factor > 0; }
  Status validate() const;
};

struct NodeShiftReport {
  std::int64_t surface_nodes_shifted = 0;
  std::int64_t interface_nodes_shifted = 0;
  double max_displacement = 0;  // in voxel units
};

// Moves lattice.positions (voxel-corner coordinates) in place.
Result<NodeShiftReport> shift_nodes(const voxel::BrickGrid& grid, voxel::LatticeNodes& lattice,
                                    const NodeShiftOptions& options);

}  // namespace voxmesh::boundary
