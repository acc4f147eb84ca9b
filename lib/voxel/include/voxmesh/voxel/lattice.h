// Lattice nodes of a BrickGrid: the brick corners that at least one meshed brick uses,
// numbered slice by slice (z), row by row (y), x fastest, as vgrid does. That order
// bounds the bandwidth by about one slice of nodes.
#pragma once

#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/voxel/brick_grid.h"

namespace voxmesh::voxel {

struct LatticeNodes {
  // Per lattice node (x fastest, lattice_size(0) x lattice_size(1) x lattice_size(2)):
  // its node id, or -1 when no meshed brick uses it.
  std::vector<Index> node_of_lattice;
  // #nodes x 3: voxel-corner coordinates (continuous index + 1/2). Node shifting moves
  // these; they become physical coordinates only at the end.
  std::vector<double> positions;

  std::int64_t num_nodes() const { return static_cast<std::int64_t>(positions.size() / 3); }
};

// kEmptyLabels when every brick is background.
Result<LatticeNodes> number_lattice_nodes(const BrickGrid& grid);

// The labels of the 8 bricks around lattice node (li, lj, lk), clamped at the image
// border (see BrickGrid::label_clamped), in local hex-corner order: brick b sits at
// offset (dx, dy, dz) - 1 with (dx, dy, dz) the corner offsets of VTK hex corner b.
void labels_around_node(const BrickGrid& grid, std::int64_t li, std::int64_t lj, std::int64_t lk,
                        Label out[8]);

// VTK hexahedron corner offsets: c0 000, c1 100, c2 110, c3 010, c4 001, c5 101, c6 111, c7 011.
constexpr int kHexCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

}  // namespace voxmesh::voxel
