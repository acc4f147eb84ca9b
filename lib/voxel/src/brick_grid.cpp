#include "voxmesh/voxel/brick_grid.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace voxmesh::voxel {

Status BrickOptions::validate() const {
  if (e_min < 1) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "brick edge e_min must be an integer >= 1 (got " + std::to_string(e_min) + ")");
  }
  return Status::ok();
}

Label BrickGrid::label_clamped(std::int64_t i, std::int64_t j, std::int64_t k) const {
  i = std::clamp<std::int64_t>(i, 0, size_[0] - 1);
  j = std::clamp<std::int64_t>(j, 0, size_[1] - 1);
  k = std::clamp<std::int64_t>(k, 0, size_[2] - 1);
  return labels_[brick_index(i, j, k)];
}

namespace {

// Majority label of a small set of voxel labels; ties: tissue over background, then
// the smallest label. `scratch` is sorted in place.
Label majority(std::vector<Label>& scratch) {
  std::sort(scratch.begin(), scratch.end());
  Label best = kBackground;
  std::size_t best_count = 0;
  for (std::size_t s = 0; s < scratch.size();) {
    std::size_t e = s;
    while (e < scratch.size() && scratch[e] == scratch[s]) ++e;
    std::size_t count = e - s;
    // Runs arrive in increasing label order, so '>' keeps the smallest label on ties;
    // background (label 0, first run) loses a tie against any tissue.
    if (count > best_count || (count == best_count && best == kBackground)) {
      best = scratch[s];
      best_count = count;
    }
    s = e;
  }
  return best;
}

}  // namespace

Result<BrickGrid> BrickGrid::create(const image::LabelImage& image, const BrickOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  BrickGrid grid;
  grid.geometry_ = image.geometry();
  grid.e_min_ = options.e_min;
  const auto& n = image.size();
  std::int64_t lattice_nodes = 1;
  for (int a = 0; a < 3; ++a) {
    grid.size_[a] = (n[a] + options.e_min - 1) / options.e_min;
    lattice_nodes *= grid.size_[a] + 1;
  }
  // Node ids are 32-bit; a lattice beyond that cannot be numbered.
  auto fits = checked_index(lattice_nodes, "number of lattice nodes");
  if (!fits) return fits.status();

  if (options.e_min == 1) {
    grid.labels_ = image.labels();
    return grid;
  }
  grid.labels_.assign(static_cast<std::size_t>(grid.num_bricks()), kBackground);
  const int e = options.e_min;
  tbb::parallel_for(std::int64_t{0}, grid.size_[2], [&](std::int64_t bk) {
    std::vector<Label> scratch;
    scratch.reserve(static_cast<std::size_t>(e) * e * e);
    for (std::int64_t bj = 0; bj < grid.size_[1]; ++bj) {
      for (std::int64_t bi = 0; bi < grid.size_[0]; ++bi) {
        scratch.clear();
        for (std::int64_t k = bk * e; k < std::min<std::int64_t>((bk + 1) * e, n[2]); ++k)
          for (std::int64_t j = bj * e; j < std::min<std::int64_t>((bj + 1) * e, n[1]); ++j)
            for (std::int64_t i = bi * e; i < std::min<std::int64_t>((bi + 1) * e, n[0]); ++i)
              scratch.push_back(image.at(i, j, k));
        grid.labels_[grid.brick_index(bi, bj, bk)] = majority(scratch);
      }
    }
  });
  return grid;
}

}  // namespace voxmesh::voxel
