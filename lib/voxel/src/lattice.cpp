#include "voxmesh/voxel/lattice.h"

#include <tbb/parallel_for.h>

#include <numeric>

namespace voxmesh::voxel {

namespace {

// True when any of the 8 bricks around the lattice node is a meshed (tissue) brick.
// Unlike labels_around_node, bricks outside the grid count as absent here.
bool node_used(const BrickGrid& g, std::int64_t li, std::int64_t lj, std::int64_t lk) {
  const auto& n = g.size();
  for (std::int64_t k = lk - 1; k <= lk; ++k) {
    if (k < 0 || k >= n[2]) continue;
    for (std::int64_t j = lj - 1; j <= lj; ++j) {
      if (j < 0 || j >= n[1]) continue;
      for (std::int64_t i = li - 1; i <= li; ++i) {
        if (i < 0 || i >= n[0]) continue;
        if (g.label(i, j, k) != kBackground) return true;
      }
    }
  }
  return false;
}

}  // namespace

Result<LatticeNodes> number_lattice_nodes(const BrickGrid& grid) {
  const std::int64_t lx = grid.lattice_size(0), ly = grid.lattice_size(1),
                     lz = grid.lattice_size(2);
  LatticeNodes out;
  out.node_of_lattice.assign(static_cast<std::size_t>(lx * ly * lz), -1);
  // Pass 1: mark used nodes and count them per z-plane (planes in parallel).
  std::vector<std::int64_t> per_plane(static_cast<std::size_t>(lz) + 1, 0);
  tbb::parallel_for(std::int64_t{0}, lz, [&](std::int64_t lk) {
    std::int64_t count = 0;
    Index* row = out.node_of_lattice.data() + lk * lx * ly;
    for (std::int64_t lj = 0; lj < ly; ++lj)
      for (std::int64_t li = 0; li < lx; ++li)
        if (node_used(grid, li, lj, lk)) {
          row[li + lx * lj] = 0;
          ++count;
        }
    per_plane[static_cast<std::size_t>(lk) + 1] = count;
  });
  std::partial_sum(per_plane.begin(), per_plane.end(), per_plane.begin());
  const std::int64_t total = per_plane.back();
  if (total == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "every brick is background: nothing to mesh");
  }
  auto fits = checked_index(total, "number of mesh nodes");
  if (!fits) return fits.status();
  out.positions.resize(static_cast<std::size_t>(total) * 3);
  // Pass 2: number in slice order and store voxel-corner coordinates.
  tbb::parallel_for(std::int64_t{0}, lz, [&](std::int64_t lk) {
    std::int64_t id = per_plane[static_cast<std::size_t>(lk)];
    Index* row = out.node_of_lattice.data() + lk * lx * ly;
    const double z = grid.corner_coordinate(2, lk);
    for (std::int64_t lj = 0; lj < ly; ++lj) {
      const double y = grid.corner_coordinate(1, lj);
      for (std::int64_t li = 0; li < lx; ++li) {
        Index& slot = row[li + lx * lj];
        if (slot < 0) continue;
        slot = static_cast<Index>(id);
        double* p = out.positions.data() + 3 * id;
        p[0] = grid.corner_coordinate(0, li);
        p[1] = y;
        p[2] = z;
        ++id;
      }
    }
  });
  return out;
}

void labels_around_node(const BrickGrid& grid, std::int64_t li, std::int64_t lj, std::int64_t lk,
                        Label out[8]) {
  for (int b = 0; b < 8; ++b) {
    out[b] = grid.label_clamped(li + kHexCorner[b][0] - 1, lj + kHexCorner[b][1] - 1,
                                lk + kHexCorner[b][2] - 1);
  }
}

}  // namespace voxmesh::voxel
