// CellOctree: same-label bricks of a BrickGrid collected into cubic cells of edge up to
// e_max = e_min * 2^max_level (vgrid's "octree" mode), aligned to an octree over the
// brick grid: a cell of level l covers bricks [i, i + 2^l) x [j, ..) x [k, ..) with i, j, k
// multiples of 2^l, and every brick in it carries the cell's label.
//
// Balance rule (2:1 across faces and edges): two cells that share part of a face or part
// of an edge differ by at most one level. Cells meeting only at a corner are not
// constrained (a corner contact creates no hanging node). Consequences the transition
// meshing relies on (graded_mesher.h):
//   * a cell of level l has hanging nodes only at its edge midpoints and face centres;
//   * the face of a cell whose neighbour across that face is one level coarser has no
//     hanging node at all.
//
// Built bottom up in one pass per level: an aligned block becomes a cell of level l when
// its eight children are cells of level l - 1 with one label, every brick in it allows
// level l (options below), and no cell sharing part of a face or an edge with the block
// is finer than l - 1. Cells finer than l - 1 are final by then, so the result is
// balanced without a ripple pass, and deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/voxel/brick_grid.h"

namespace voxmesh::voxel {

struct OctreeOptions {
  // Largest cell edge as a power of two of bricks: e_max = e_min * 2^max_level. 0 keeps
  // every brick on its own (the isotropic mesh).
  int max_level = 0;
  static constexpr int kMaxLevel = 10;  // 1024 bricks
  // Per-label limits (vgrid's material file): label -> largest level for its cells,
  // overriding max_level for that label (may exceed it, up to kMaxLevel).
  std::map<Label, int> label_max_level;
  // Labels kept at level 0 (same as label_max_level[label] = 0).
  std::vector<Label> keep_fine;
  // Bricks within this many bricks (along faces, edges or corners) of a brick of another
  // label, background included, stay at level 0: N layers of fine cells along every
  // interface and surface. 0: cells grow right up to the interface.
  int boundary_layers = 0;
  static constexpr int kMaxBoundaryLayers = 64;
  Status validate() const;
  // True when some cell may be coarser than a brick.
  bool graded() const;
};

struct OctreeCell {
  std::int32_t i = 0, j = 0, k = 0;  // lowest brick (multiples of 2^level)
  std::int8_t level = 0;             // edge 2^level bricks
  Label label = kBackground;
  std::int64_t size() const { return std::int64_t{1} << level; }
};

struct OctreeReport {
  std::int64_t bricks = 0;                   // meshed bricks
  std::vector<std::int64_t> cells_by_level;  // leaves per level, index = level
  std::int64_t fine_by_boundary_layers = 0;  // bricks held at level 0 by boundary_layers
};

class CellOctree {
 public:
  // Errors: options (kInvalidArgument), kEmptyLabels when every brick is background.
  static Result<CellOctree> build(const BrickGrid& grid, const OctreeOptions& options);

  // Leaves in slice order of their lowest brick (k, then j, then i).
  const std::vector<OctreeCell>& cells() const { return cells_; }
  // Level of the leaf that holds brick (i, j, k); -1 for background or outside the grid.
  int level_at(std::int64_t i, std::int64_t j, std::int64_t k) const;
  int max_level() const { return max_level_; }
  const OctreeReport& report() const { return report_; }

 private:
  std::array<std::int64_t, 3> size_{};
  std::vector<std::int8_t> level_;  // per brick, x fastest
  std::vector<OctreeCell> cells_;
  int max_level_ = 0;
  OctreeReport report_;
};

}  // namespace voxmesh::voxel
