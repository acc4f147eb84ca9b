#include "voxmesh/voxel/octree.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>
#include <string>

namespace voxmesh::voxel {

Status OctreeOptions::validate() const {
  auto bad_level = [](int l) { return l < 0 || l > kMaxLevel; };
  if (bad_level(max_level)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "octree level " + std::to_string(max_level) + " is outside 0.." +
                             std::to_string(kMaxLevel) + " (e_max = e_min * 2^level)");
  }
  for (const auto& [label, level] : label_max_level) {
    if (label == kBackground) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "label 0 (background) is never meshed and takes no e_max");
    }
    if (bad_level(level)) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "label " + std::to_string(label) + ": octree level " +
                               std::to_string(level) + " is outside 0.." +
                               std::to_string(kMaxLevel));
    }
  }
  for (Label label : keep_fine) {
    if (label == kBackground) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "keep-fine label 0 (background) is never meshed");
    }
  }
  if (boundary_layers < 0 || boundary_layers > kMaxBoundaryLayers) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "boundary layers " + std::to_string(boundary_layers) + " is outside 0.." +
                             std::to_string(kMaxBoundaryLayers));
  }
  return Status::ok();
}

bool OctreeOptions::graded() const {
  if (max_level > 0) return true;
  for (const auto& [label, level] : label_max_level) {
    (void)label;
    if (level > 0) return true;
  }
  return false;
}

namespace {

using Size3 = std::array<std::int64_t, 3>;

std::int64_t flat(const Size3& n, std::int64_t i, std::int64_t j, std::int64_t k) {
  return i + n[0] * (j + n[1] * k);
}

// Bricks of a tissue label with a brick of another label (background included) among
// their 26 neighbours inside the grid, grown by layers - 1 bricks (Chebyshev distance):
// the bricks that boundary_layers keeps fine.
std::vector<char> boundary_band(const BrickGrid& grid, int layers) {
  const Size3& n = grid.size();
  std::vector<char> band(static_cast<std::size_t>(grid.num_bricks()), 0);
  tbb::parallel_for(std::int64_t{0}, n[2], [&](std::int64_t k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const Label l = grid.label(i, j, k);
        if (l == kBackground) continue;
        bool edge = false;
        for (std::int64_t dk = -1; dk <= 1 && !edge; ++dk) {
          for (std::int64_t dj = -1; dj <= 1 && !edge; ++dj) {
            for (std::int64_t di = -1; di <= 1 && !edge; ++di) {
              const std::int64_t a = i + di, b = j + dj, c = k + dk;
              if (a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2]) continue;
              edge = grid.label(a, b, c) != l;
            }
          }
        }
        band[static_cast<std::size_t>(flat(n, i, j, k))] = edge;
      }
    }
  });
  // Separable dilation (a max filter of radius layers - 1 along x, then y, then z).
  const std::int64_t r = layers - 1;
  if (r <= 0) return band;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<char> next(band.size(), 0);
    const std::int64_t stride = axis == 0 ? 1 : axis == 1 ? n[0] : n[0] * n[1];
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    tbb::parallel_for(std::int64_t{0}, n[v], [&](std::int64_t b) {
      for (std::int64_t a = 0; a < n[u]; ++a) {
        std::int64_t idx[3];
        idx[axis] = 0;
        idx[u] = a;
        idx[v] = b;
        const std::int64_t start = flat(n, idx[0], idx[1], idx[2]);
        // Distance to the last marked brick along the line, forward then backward.
        std::int64_t last = -(r + 1) - 1;
        for (std::int64_t x = 0; x < n[axis]; ++x) {
          if (band[static_cast<std::size_t>(start + x * stride)]) last = x;
          if (x - last <= r) next[static_cast<std::size_t>(start + x * stride)] = 1;
        }
        last = n[axis] + r + 1;
        for (std::int64_t x = n[axis] - 1; x >= 0; --x) {
          if (band[static_cast<std::size_t>(start + x * stride)]) last = x;
          if (last - x <= r) next[static_cast<std::size_t>(start + x * stride)] = 1;
        }
      }
    });
    band.swap(next);
  }
  return band;
}

}  // namespace

int CellOctree::level_at(std::int64_t i, std::int64_t j, std::int64_t k) const {
  if (i < 0 || j < 0 || k < 0 || i >= size_[0] || j >= size_[1] || k >= size_[2]) return -1;
  return level_[static_cast<std::size_t>(flat(size_, i, j, k))];
}

Result<CellOctree> CellOctree::build(const BrickGrid& grid, const OctreeOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  CellOctree tree;
  const Size3 n = grid.size();
  tree.size_ = n;
  const std::size_t total = static_cast<std::size_t>(grid.num_bricks());

  // Per-label largest level.
  std::vector<std::int8_t> label_cap(static_cast<std::size_t>(kMaxLabel) + 1,
                                     static_cast<std::int8_t>(options.max_level));
  for (const auto& [label, level] : options.label_max_level)
    label_cap[label] = static_cast<std::int8_t>(level);
  for (Label label : options.keep_fine) label_cap[label] = 0;

  // cap[b]: the largest level the cell holding brick b may reach; after a merge, the
  // entry at a cell's lowest brick holds the minimum over the cell.
  std::vector<char> band;
  if (options.boundary_layers > 0) band = boundary_band(grid, options.boundary_layers);
  tree.level_.assign(total, -1);
  std::vector<std::int8_t> cap(total, 0);
  const auto& vox = grid.geometry().size();
  const int e = grid.e_min();
  tbb::parallel_for(std::int64_t{0}, n[2], [&](std::int64_t k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const std::size_t b = static_cast<std::size_t>(flat(n, i, j, k));
        const Label l = grid.label(i, j, k);
        if (l == kBackground) continue;
        tree.level_[b] = 0;
        // Bricks clipped by the image border are boxes, not cubes: they stay on their own
        // so that every coarse cell is a cube and the transition angles hold.
        const bool partial = (i + 1) * e > vox[0] || (j + 1) * e > vox[1] || (k + 1) * e > vox[2];
        cap[b] = (partial || (!band.empty() && band[b])) ? 0 : label_cap[l];
      }
    }
  });
  if (!band.empty()) {
    tree.report_.fine_by_boundary_layers =
        std::count_if(band.begin(), band.end(), [](char c) { return c != 0; });
  }
  int top = 0;
  for (std::int8_t c : cap) top = std::max<int>(top, c);

  for (int level = 1; level <= top; ++level) {
    const std::int64_t s = std::int64_t{1} << level, h = s / 2;
    const Size3 blocks{(n[0] + s - 1) / s, (n[1] + s - 1) / s, (n[2] + s - 1) / s};
    // Decide every block from the levels before this pass (read only), then apply.
    std::vector<std::int8_t> merge(static_cast<std::size_t>(blocks[0] * blocks[1] * blocks[2]),
                                   -1);  // -1: no; else cap
    tbb::parallel_for(std::int64_t{0}, blocks[2], [&](std::int64_t bk) {
      for (std::int64_t bj = 0; bj < blocks[1]; ++bj) {
        for (std::int64_t bi = 0; bi < blocks[0]; ++bi) {
          const std::int64_t i0 = bi * s, j0 = bj * s, k0 = bk * s;
          if (i0 + s > n[0] || j0 + s > n[1] || k0 + s > n[2]) continue;
          const Label label = grid.label(i0, j0, k0);
          if (label == kBackground) continue;
          int min_cap = OctreeOptions::kMaxLevel;
          bool ok = true;
          for (int c = 0; c < 8 && ok; ++c) {
            const std::size_t b = static_cast<std::size_t>(
                flat(n, i0 + h * (c & 1), j0 + h * ((c >> 1) & 1), k0 + h * (c >> 2)));
            ok = tree.level_[b] == level - 1 && grid.labels()[b] == label && cap[b] >= level;
            min_cap = std::min<int>(min_cap, cap[b]);
          }
          if (!ok) continue;
          // Cells sharing part of a face or an edge with the block: none finer than
          // level - 1 (corner-only contacts are skipped).
          for (std::int64_t k = k0 - 1; k <= k0 + s && ok; ++k) {
            const bool ko = k < k0 || k >= k0 + s;
            for (std::int64_t j = j0 - 1; j <= j0 + s && ok; ++j) {
              const bool jo = j < j0 || j >= j0 + s;
              for (std::int64_t i = i0 - 1; i <= i0 + s && ok; ++i) {
                const bool io = i < i0 || i >= i0 + s;
                const int outside = io + jo + ko;
                if (outside == 0) {  // the block's interior: jump over it
                  i = i0 + s - 1;
                  continue;
                }
                if (outside == 3) continue;
                if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
                const int l = tree.level_[static_cast<std::size_t>(flat(n, i, j, k))];
                ok = l < 0 || l >= level - 1;
              }
            }
          }
          if (ok) {
            merge[static_cast<std::size_t>(flat(blocks, bi, bj, bk))] =
                static_cast<std::int8_t>(min_cap);
          }
        }
      }
    });
    tbb::parallel_for(std::int64_t{0}, blocks[2], [&](std::int64_t bk) {
      for (std::int64_t bj = 0; bj < blocks[1]; ++bj) {
        for (std::int64_t bi = 0; bi < blocks[0]; ++bi) {
          const std::int8_t m = merge[static_cast<std::size_t>(flat(blocks, bi, bj, bk))];
          if (m < 0) continue;
          const std::int64_t i0 = bi * s, j0 = bj * s, k0 = bk * s;
          for (std::int64_t k = k0; k < k0 + s; ++k)
            for (std::int64_t j = j0; j < j0 + s; ++j)
              std::fill_n(tree.level_.begin() + flat(n, i0, j, k), s,
                          static_cast<std::int8_t>(level));
          cap[static_cast<std::size_t>(flat(n, i0, j0, k0))] = m;
        }
      }
    });
  }

  // Leaves in slice order of their lowest brick, slab by slab.
  std::vector<std::vector<OctreeCell>> per_slab(static_cast<std::size_t>(n[2]));
  tbb::parallel_for(std::int64_t{0}, n[2], [&](std::int64_t k) {
    auto& out = per_slab[static_cast<std::size_t>(k)];
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const int l = tree.level_[static_cast<std::size_t>(flat(n, i, j, k))];
        if (l < 0) continue;
        const std::int64_t mask = (std::int64_t{1} << l) - 1;
        if ((i & mask) || (j & mask) || (k & mask)) continue;
        out.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j),
                       static_cast<std::int32_t>(k), static_cast<std::int8_t>(l),
                       grid.label(i, j, k)});
      }
    }
  });
  std::size_t leaves = 0;
  for (const auto& s : per_slab) leaves += s.size();
  if (leaves == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "every brick is background: nothing to mesh");
  }
  tree.cells_.reserve(leaves);
  for (auto& s : per_slab) {
    tree.cells_.insert(tree.cells_.end(), s.begin(), s.end());
    s = {};
  }
  tree.report_.cells_by_level.assign(static_cast<std::size_t>(top) + 1, 0);
  for (const OctreeCell& c : tree.cells_) {
    ++tree.report_.cells_by_level[static_cast<std::size_t>(c.level)];
    tree.report_.bricks += c.size() * c.size() * c.size();
    tree.max_level_ = std::max<int>(tree.max_level_, c.level);
  }
  return tree;
}

}  // namespace voxmesh::voxel
