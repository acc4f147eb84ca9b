#include "voxmesh/voxel/lattice.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>

namespace voxmesh::voxel {

namespace {

// Marks, for lattice row (lj, lk), the nodes that a meshed brick uses: a node is used
// when any of the up to 8 bricks around it is tissue. `rows` (size nx) is scratch: the OR
// of the up to 4 brick rows around the lattice row, so each brick label is read once.
void mark_row(const BrickGrid& g, std::int64_t lj, std::int64_t lk, std::vector<char>& rows,
              Index* out) {
  const auto& n = g.size();
  std::fill(rows.begin(), rows.end(), 0);
  for (std::int64_t k = lk - 1; k <= lk; ++k) {
    if (k < 0 || k >= n[2]) continue;
    for (std::int64_t j = lj - 1; j <= lj; ++j) {
      if (j < 0 || j >= n[1]) continue;
      const Label* bricks = g.labels().data() + g.brick_index(0, j, k);
      for (std::int64_t i = 0; i < n[0]; ++i) rows[i] |= bricks[i] != kBackground;
    }
  }
  // Node li touches bricks li - 1 and li of the row.
  out[0] = rows[0] ? 0 : -1;
  for (std::int64_t li = 1; li < n[0]; ++li) out[li] = (rows[li - 1] | rows[li]) ? 0 : -1;
  out[n[0]] = rows[n[0] - 1] ? 0 : -1;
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
    Index* plane = out.node_of_lattice.data() + lk * lx * ly;
    std::vector<char> rows(static_cast<std::size_t>(grid.size()[0]));
    for (std::int64_t lj = 0; lj < ly; ++lj) {
      Index* row = plane + lx * lj;
      mark_row(grid, lj, lk, rows, row);
      for (std::int64_t li = 0; li < lx; ++li) count += row[li] == 0;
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
