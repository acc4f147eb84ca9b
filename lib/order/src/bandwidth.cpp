#include "voxmesh/order/bandwidth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>

namespace voxmesh::order {

std::int64_t bandwidth(const mesh::Mesh& mesh) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, mesh.num_cells()), std::int64_t{0},
      [&](const tbb::blocked_range<std::int64_t>& r, std::int64_t best) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          const Index* v = mesh.cell_nodes(c);
          const int n = mesh.cell_size(c);
          auto [lo, hi] = std::minmax_element(v, v + n);
          best = std::max<std::int64_t>(best, std::int64_t{*hi} - *lo + 1);
        }
        return best;
      },
      [](std::int64_t a, std::int64_t b) { return std::max(a, b); });
}

}  // namespace voxmesh::order
