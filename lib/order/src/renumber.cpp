#include "voxmesh/order/renumber.h"

#include <algorithm>
#include <cstdint>

namespace voxmesh::order {

namespace {

// BFS levels from `root` over unvisited-in-`done` vertices; returns the vertices of the
// last level and the number of levels (the eccentricity + 1).
struct Sweep {
  std::vector<Index> last_level;
  int levels = 0;
};

Sweep bfs_levels(const mesh::Graph& g, Index root, std::vector<std::int32_t>& mark,
                 std::int32_t stamp) {
  Sweep s;
  std::vector<Index> level{root}, next;
  mark[root] = stamp;
  while (!level.empty()) {
    ++s.levels;
    next.clear();
    for (Index v : level) {
      for (auto k = g.start[v]; k < g.start[v + 1]; ++k) {
        const Index w = g.adjacency[k];
        if (mark[w] != stamp) {
          mark[w] = stamp;
          next.push_back(w);
        }
      }
    }
    if (next.empty()) s.last_level = level;
    level.swap(next);
  }
  return s;
}

// George-Liu: move to a minimum-degree vertex of the last BFS level while that makes
// the level structure deeper.
Index pseudo_peripheral(const mesh::Graph& g, Index start, std::vector<std::int32_t>& mark,
                        std::int32_t& stamp) {
  Index root = start;
  Sweep s = bfs_levels(g, root, mark, ++stamp);
  for (int guard = 0; guard < 16; ++guard) {
    Index best = s.last_level.front();
    for (Index v : s.last_level) {
      if (g.degree(v) < g.degree(best) || (g.degree(v) == g.degree(best) && v < best)) best = v;
    }
    Sweep t = bfs_levels(g, best, mark, ++stamp);
    if (t.levels <= s.levels) break;
    root = best;
    s = std::move(t);
  }
  return root;
}

}  // namespace

std::vector<Index> reverse_cuthill_mckee(const mesh::Graph& g) {
  const std::int64_t n = g.num_vertices();
  std::vector<Index> order;
  order.reserve(static_cast<std::size_t>(n));
  std::vector<char> placed(static_cast<std::size_t>(n), 0);
  std::vector<std::int32_t> mark(static_cast<std::size_t>(n), 0);
  std::int32_t stamp = 0;
  std::vector<Index> neighbours;
  for (Index seed = 0; seed < n; ++seed) {
    if (placed[seed]) continue;
    const Index root = pseudo_peripheral(g, seed, mark, stamp);
    std::size_t head = order.size();
    order.push_back(root);
    placed[root] = 1;
    while (head < order.size()) {
      const Index v = order[head++];
      neighbours.clear();
      for (auto k = g.start[v]; k < g.start[v + 1]; ++k) {
        const Index w = g.adjacency[k];
        if (!placed[w]) neighbours.push_back(w);
      }
      std::sort(neighbours.begin(), neighbours.end(), [&](Index a, Index b) {
        return g.degree(a) < g.degree(b) || (g.degree(a) == g.degree(b) && a < b);
      });
      for (Index w : neighbours) {
        placed[w] = 1;
        order.push_back(w);
      }
    }
  }
  std::vector<Index> new_of_old(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    new_of_old[order[static_cast<std::size_t>(i)]] = static_cast<Index>(n - 1 - i);
  }
  return new_of_old;
}

}  // namespace voxmesh::order
