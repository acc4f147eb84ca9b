#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "voxmesh/order/renumber.h"

namespace voxmesh::order {
namespace {

// CSR of an undirected graph from edges.
mesh::Graph graph(int n, const std::vector<std::pair<Index, Index>>& edges) {
  std::vector<std::vector<Index>> adj(static_cast<std::size_t>(n));
  for (auto [a, b] : edges) {
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  mesh::Graph g;
  g.start.push_back(0);
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    g.adjacency.insert(g.adjacency.end(), a.begin(), a.end());
    g.start.push_back(static_cast<std::int64_t>(g.adjacency.size()));
  }
  return g;
}

std::int64_t graph_bandwidth(const std::vector<std::pair<Index, Index>>& edges,
                             const std::vector<Index>& new_of_old) {
  std::int64_t b = 0;
  for (auto [x, y] : edges) b = std::max<std::int64_t>(b, std::abs(new_of_old[x] - new_of_old[y]));
  return b;
}

bool is_permutation(std::vector<Index> p) {
  std::sort(p.begin(), p.end());
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p[i] != static_cast<Index>(i)) return false;
  return true;
}

TEST(ReverseCuthillMcKee, ScrambledPathBecomesBandwidthOne) {
  const int n = 50;
  std::vector<Index> label(n);
  std::iota(label.begin(), label.end(), 0);
  std::shuffle(label.begin(), label.end(), std::mt19937(5));
  std::vector<std::pair<Index, Index>> edges;
  for (int i = 0; i + 1 < n; ++i) edges.push_back({label[i], label[i + 1]});
  const auto p = reverse_cuthill_mckee(graph(n, edges));
  ASSERT_TRUE(is_permutation(p));
  EXPECT_EQ(graph_bandwidth(edges, p), 1);
}

TEST(ReverseCuthillMcKee, GridStripAndDisconnectedComponents) {
  // A 3 x 20 grid graph (bandwidth 3 at best) plus an isolated vertex and a triangle.
  const int w = 3, h = 20, n = w * h + 4;
  std::vector<std::pair<Index, Index>> edges;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w) edges.push_back({y * w + x, y * w + x + 1});
      if (y + 1 < h) edges.push_back({y * w + x, (y + 1) * w + x});
    }
  edges.push_back({w * h + 1, w * h + 2});
  edges.push_back({w * h + 2, w * h + 3});
  edges.push_back({w * h + 3, w * h + 1});
  const auto p = reverse_cuthill_mckee(graph(n, edges));
  ASSERT_TRUE(is_permutation(p));
  EXPECT_LE(graph_bandwidth(edges, p), 4);
  // Deterministic.
  EXPECT_EQ(p, reverse_cuthill_mckee(graph(n, edges)));
}

TEST(ReverseCuthillMcKee, EmptyGraph) {
  mesh::Graph g;
  g.start = {0};
  EXPECT_TRUE(reverse_cuthill_mckee(g).empty());
}

}  // namespace
}  // namespace voxmesh::order
