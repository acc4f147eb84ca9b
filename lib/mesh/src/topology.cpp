#include "voxmesh/mesh/topology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <numeric>

namespace voxmesh::mesh {

namespace {

constexpr Index kPad = std::numeric_limits<Index>::max();
constexpr std::int64_t kNodeGrain = 1 << 12;

// Runs body(begin, end) over node ranges in parallel.
template <class Body>
void for_node_ranges(std::int64_t n, Body&& body) {
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, kNodeGrain),
                    [&](const tbb::blocked_range<std::int64_t>& r) { body(r.begin(), r.end()); });
}

// In-place exclusive prefix sum of per-item counts into starts (size n + 1).
std::vector<std::int64_t> starts_from_counts(const std::vector<std::int32_t>& counts) {
  std::vector<std::int64_t> start(counts.size() + 1, 0);
  for (std::size_t i = 0; i < counts.size(); ++i) start[i + 1] = start[i] + counts[i];
  return start;
}

bool repeats_node(const Index* v, int n) {
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (v[i] == v[j]) return true;
  return false;
}

// Sorts 4 ids (a triangle's pad kPad stays last): a fixed network, no library sort.
void sort4(Index* a) {
  auto cs = [&](int i, int j) {
    if (a[j] < a[i]) std::swap(a[i], a[j]);
  };
  cs(0, 1);
  cs(2, 3);
  cs(0, 2);
  cs(1, 3);
  cs(1, 2);
}

// A face seen from one cell, keyed by its sorted node ids.
struct FaceRecord {
  std::array<Index, 4> key;  // sorted, triangles padded with kPad
  Index cell;
  std::int8_t local;
  std::int8_t sign;  // orientation class: the two windings of one face differ
};

// Orientation class of a cyclic node sequence: rotate the smallest id to the front and
// compare its two neighbours; reversing the cycle flips the result.
std::int8_t cycle_sign(const Index* f, int n) {
  int m = 0;
  for (int i = 1; i < n; ++i)
    if (f[i] < f[m]) m = i;
  return f[(m + 1) % n] < f[(m + n - 1) % n] ? 1 : -1;
}

// The faces whose smallest node is p, sorted by key then cell: the records of one face
// are adjacent. Only the faces of each incident cell that contain p are looked at, and
// `degenerate` (per cell) skips cells that repeat a node.
void faces_of_node(const Mesh& mesh, const NodeCells& inc, const std::vector<char>& degenerate,
                   Index p, std::vector<FaceRecord>& out) {
  out.clear();
  for (const Index* it = inc.begin(p); it != inc.end(p); ++it) {
    const Index c = *it;
    if (degenerate[c]) continue;
    const CellTypeInfo& info = cell_info(mesh.cell_type(c));
    if (info.num_faces == 0) continue;
    const Index* v = mesh.cell_nodes(c);
    int k = 0;
    while (v[k] != p) ++k;
    for (int f = 0; f < info.num_faces; ++f) {
      const LocalFace& lf = info.faces[f];
      bool has_p = false, p_lowest = true;
      for (int i = 0; i < lf.size; ++i) {
        has_p |= lf.nodes[i] == k;
        p_lowest &= v[lf.nodes[i]] >= p;
      }
      if (!has_p || !p_lowest) continue;
      Index fn[4] = {kPad, kPad, kPad, kPad};
      for (int i = 0; i < lf.size; ++i) fn[i] = v[lf.nodes[i]];
      FaceRecord r;
      r.sign = cycle_sign(fn, lf.size);
      sort4(fn);
      r.key = {fn[0], fn[1], fn[2], fn[3]};
      r.cell = c;
      r.local = static_cast<std::int8_t>(f);
      out.push_back(r);
    }
  }
  std::sort(out.begin(), out.end(), [](const FaceRecord& a, const FaceRecord& b) {
    if (a.key != b.key) return a.key < b.key;
    return a.cell < b.cell || (a.cell == b.cell && a.local < b.local);
  });
}

struct FaceCounts {
  std::int64_t faces = 0, boundary = 0, interface = 0, overshared = 0, misoriented = 0;
  void add(const FaceCounts& o) {
    faces += o.faces;
    boundary += o.boundary;
    interface += o.interface;
    overshared += o.overshared;
    misoriented += o.misoriented;
  }
};

// Groups the sorted records of one node into faces; emit(face) for each face kept.
template <class Emit>
void group_faces(const Mesh& mesh, const std::vector<FaceRecord>& recs, FaceSelection selection,
                 FaceCounts& counts, Emit&& emit) {
  for (std::size_t s = 0; s < recs.size();) {
    std::size_t e = s + 1;
    while (e < recs.size() && recs[e].key == recs[s].key) ++e;
    ++counts.faces;
    if (e - s > 2) {
      ++counts.overshared;
    } else {
      Face f{{recs[s].cell, -1}, {recs[s].local, -1}};
      bool keep = selection == FaceSelection::kAll;
      if (e - s == 1) {
        ++counts.boundary;
        keep = true;
      } else {
        f.cell[1] = recs[s + 1].cell;
        f.local[1] = recs[s + 1].local;
        counts.misoriented += recs[s].sign == recs[s + 1].sign;
        if (mesh.labels[f.cell[0]] != mesh.labels[f.cell[1]]) {
          ++counts.interface;
          keep |= selection == FaceSelection::kBoundaryAndInterface;
        }
      }
      if (keep) emit(f);
    }
    s = e;
  }
}

}  // namespace

NodeCells node_cells(const Mesh& mesh) {
  const std::int64_t np = mesh.num_points(), nc = mesh.num_cells();
  std::vector<std::atomic<std::int32_t>> count(static_cast<std::size_t>(np));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nc, 1 << 14), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      const Index* v = mesh.cell_nodes(c);
      for (int i = 0, n = mesh.cell_size(c); i < n; ++i)
        count[v[i]].fetch_add(1, std::memory_order_relaxed);
    }
  });
  NodeCells inc;
  inc.start.assign(static_cast<std::size_t>(np) + 1, 0);
  for (std::int64_t p = 0; p < np; ++p) {
    inc.start[p + 1] = inc.start[p] + count[p].load(std::memory_order_relaxed);
    count[p].store(0, std::memory_order_relaxed);  // reused as the fill cursor
  }
  inc.cells.resize(static_cast<std::size_t>(inc.start.back()));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nc, 1 << 14), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      const Index* v = mesh.cell_nodes(c);
      for (int i = 0, n = mesh.cell_size(c); i < n; ++i) {
        const std::int32_t k = count[v[i]].fetch_add(1, std::memory_order_relaxed);
        inc.cells[inc.start[v[i]] + k] = static_cast<Index>(c);
      }
    }
  });
  // The fill order depends on the threads; sorting each node's list makes it canonical.
  for_node_ranges(np, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t p = b; p < e; ++p) {
      std::sort(inc.cells.begin() + inc.start[p], inc.cells.begin() + inc.start[p + 1]);
    }
  });
  return inc;
}

FaceTable build_faces(const Mesh& mesh, const NodeCells& inc, FaceSelection selection) {
  const std::int64_t np = mesh.num_points(), nc = mesh.num_cells();
  std::vector<char> degenerate(static_cast<std::size_t>(nc), 0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nc, 1 << 14), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      degenerate[c] = cell_info(mesh.cell_type(c)).num_faces > 0 &&
                      repeats_node(mesh.cell_nodes(c), mesh.cell_size(c));
    }
  });
  // Fixed node chunks, each filled by one task and concatenated in chunk order: the
  // result does not depend on the threads. (A selection keeps few faces; kAll holds the
  // chunks and the table at once for a moment: 2 x 12 bytes per face.)
  const std::int64_t chunks = (np + kNodeGrain - 1) / kNodeGrain;
  std::vector<std::vector<Face>> chunk_faces(static_cast<std::size_t>(chunks));
  std::vector<FaceCounts> chunk_counts(static_cast<std::size_t>(chunks));
  tbb::parallel_for(std::int64_t{0}, chunks, [&](std::int64_t k) {
    std::vector<FaceRecord> recs;
    std::vector<Face>& out = chunk_faces[static_cast<std::size_t>(k)];
    FaceCounts& counts = chunk_counts[static_cast<std::size_t>(k)];
    const std::int64_t end = std::min(np, (k + 1) * kNodeGrain);
    for (std::int64_t p = k * kNodeGrain; p < end; ++p) {
      faces_of_node(mesh, inc, degenerate, static_cast<Index>(p), recs);
      group_faces(mesh, recs, selection, counts, [&](const Face& f) { out.push_back(f); });
    }
  });
  FaceTable table;
  FaceCounts totals;
  std::size_t total_faces = 0;
  for (std::int64_t k = 0; k < chunks; ++k) {
    totals.add(chunk_counts[static_cast<std::size_t>(k)]);
    total_faces += chunk_faces[static_cast<std::size_t>(k)].size();
  }
  table.faces.reserve(total_faces);
  for (auto& c : chunk_faces) {
    table.faces.insert(table.faces.end(), c.begin(), c.end());
    c = {};
  }
  table.num_faces = totals.faces;
  table.num_boundary = totals.boundary;
  table.num_interface = totals.interface;
  table.overshared = totals.overshared;
  table.misoriented = totals.misoriented;
  for (char d : degenerate) table.degenerate_cells += d;
  return table;
}

std::array<Index, 4> face_nodes(const Mesh& mesh, const Face& face, int side) {
  const Index c = face.cell[0];
  const LocalFace& lf = cell_info(mesh.cell_type(c)).faces[face.local[0]];
  const Index* v = mesh.cell_nodes(c);
  std::array<Index, 4> out{-1, -1, -1, -1};
  for (int i = 0; i < lf.size; ++i) out[i] = v[lf.nodes[i]];
  if (side == 1) std::reverse(out.begin(), out.begin() + lf.size);
  return out;
}

int face_size(const Mesh& mesh, const Face& face) {
  return cell_info(mesh.cell_type(face.cell[0])).faces[face.local[0]].size;
}

namespace {

// Neighbours q > p of node p over cell edges, ascending and distinct.
void upper_neighbours(const Mesh& mesh, const NodeCells& inc, Index p, std::vector<Index>& out) {
  out.clear();
  for (const Index* it = inc.begin(p); it != inc.end(p); ++it) {
    const CellTypeInfo& info = cell_info(mesh.cell_type(*it));
    const Index* v = mesh.cell_nodes(*it);
    for (int e = 0; e < info.num_edges; ++e) {
      const Index a = v[info.edges[e][0]], b = v[info.edges[e][1]];
      if (a == p && b > p) out.push_back(b);
      if (b == p && a > p) out.push_back(a);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace

std::vector<std::array<Index, 2>> unique_edges(const Mesh& mesh, const NodeCells& inc) {
  const std::int64_t np = mesh.num_points();
  std::vector<std::int32_t> count(static_cast<std::size_t>(np), 0);
  for_node_ranges(np, [&](std::int64_t b, std::int64_t e) {
    std::vector<Index> nb;
    for (std::int64_t p = b; p < e; ++p) {
      upper_neighbours(mesh, inc, static_cast<Index>(p), nb);
      count[p] = static_cast<std::int32_t>(nb.size());
    }
  });
  const std::vector<std::int64_t> start = starts_from_counts(count);
  std::vector<std::array<Index, 2>> edges(static_cast<std::size_t>(start.back()));
  for_node_ranges(np, [&](std::int64_t b, std::int64_t e) {
    std::vector<Index> nb;
    for (std::int64_t p = b; p < e; ++p) {
      upper_neighbours(mesh, inc, static_cast<Index>(p), nb);
      for (std::size_t k = 0; k < nb.size(); ++k)
        edges[start[p] + k] = {static_cast<Index>(p), nb[k]};
    }
  });
  return edges;
}

namespace {

// CSR of a symmetric graph from its undirected edges (a != b, each once).
template <class Edges>
Graph graph_from_edges(std::int64_t n, const Edges& edges) {
  Graph g;
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (const auto& e : edges) {
    ++g.start[e[0] + 1];
    ++g.start[e[1] + 1];
  }
  std::partial_sum(g.start.begin(), g.start.end(), g.start.begin());
  g.adjacency.resize(static_cast<std::size_t>(g.start.back()));
  std::vector<std::int64_t> fill(g.start.begin(), g.start.end() - 1);
  for (const auto& e : edges) {
    g.adjacency[fill[e[0]]++] = e[1];
    g.adjacency[fill[e[1]]++] = e[0];
  }
  for_node_ranges(n, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t v = b; v < e; ++v)
      std::sort(g.adjacency.begin() + g.start[v], g.adjacency.begin() + g.start[v + 1]);
  });
  return g;
}

}  // namespace

Graph node_graph(const Mesh& mesh, const NodeCells& incidence) {
  return graph_from_edges(mesh.num_points(), unique_edges(mesh, incidence));
}

Graph dual_graph(const Mesh& mesh, const FaceTable& faces) {
  std::vector<std::array<Index, 2>> pairs;
  pairs.reserve(faces.faces.size());
  for (const Face& f : faces.faces) {
    if (!f.boundary() && f.cell[0] != f.cell[1]) pairs.push_back({f.cell[0], f.cell[1]});
  }
  return graph_from_edges(mesh.num_cells(), pairs);
}

}  // namespace voxmesh::mesh
