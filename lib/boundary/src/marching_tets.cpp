#include "voxmesh/boundary/marching_tets.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>

namespace voxmesh::boundary {

Status MarchingOptions::validate() const {
  if (!(snap >= 0 && snap <= 0.45)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "snap must be in [0, 0.45] (of an edge), got " + std::to_string(snap));
  }
  if (!(interior_floor > 0 && interior_floor <= 0.25)) {
    return Status::error(ErrorCode::kInvalidArgument, "interior floor must be in (0, 0.25], got " +
                                                          std::to_string(interior_floor));
  }
  return Status::ok();
}

namespace {

using Vec3 = std::array<double, 3>;
using Bary = std::array<double, 4>;

constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
constexpr int kFaceOpposite[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
constexpr int kEdgeLocal = 4;   // local ids 4..9: edge points
constexpr int kFaceLocal = 10;  // 10..13: face points (face opposite node i)
constexpr int kCellLocal = 14;  // the cell point
constexpr int kLocalPoints = 15;

constexpr int edge_index(int i, int j) {
  if (i > j) std::swap(i, j);
  return i == 0 ? j - 1 : (i == 1 ? j + 1 : 5);
}
constexpr int edge_point(int i, int j) { return kEdgeLocal + edge_index(i, j); }

struct Piece {
  std::array<int, 4> local;
  Label label;
};

// One tet with its cut data, in local numbering (see the header).
struct TetContext {
  std::array<Index, kLocalPoints> id{};  // global ids (-1: absent)
  std::array<Label, 4> label{};
  std::array<Vec3, kLocalPoints> pos{};   // actual positions (cell point: set when used)
  std::array<Bary, kLocalPoints> bary{};  // actual barycentric coordinates in the tet
};

double dist2(const Vec3& a, const Vec3& b) {
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return x * x + y * y + z * z;
}

double det3(const Vec3& a, const Vec3& b, const Vec3& c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

double volume6(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
  const Vec3 a{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
  const Vec3 b{p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
  const Vec3 c{p3[0] - p0[0], p3[1] - p0[1], p3[2] - p0[2]};
  return det3(a, b, c);
}

// Reference barycentric coordinates of the local points: edge points at midpoints, face
// and cell points at centroids. Every decomposition below is valid there, so it fixes
// the orientation of the pieces whatever the actual positions.
const std::array<Bary, kLocalPoints>& reference_bary() {
  static const std::array<Bary, kLocalPoints> ref = [] {
    std::array<Bary, kLocalPoints> r{};
    for (int i = 0; i < 4; ++i) r[i][i] = 1;
    for (int e = 0; e < 6; ++e) {
      r[kEdgeLocal + e][kEdges[e][0]] = 0.5;
      r[kEdgeLocal + e][kEdges[e][1]] = 0.5;
    }
    for (int f = 0; f < 4; ++f) {
      for (int k = 0; k < 3; ++k) r[kFaceLocal + f][kFaceOpposite[f][k]] = 1.0 / 3;
    }
    r[kCellLocal] = {0.25, 0.25, 0.25, 0.25};
    return r;
  }();
  return ref;
}

// Positive when the piece has the parent's orientation (barycentric coordinates 1-3 are
// affine coordinates of the parent, with positive Jacobian).
bool reference_positive(const std::array<int, 4>& l) {
  const auto& r = reference_bary();
  Vec3 a, b, c;
  for (int k = 0; k < 3; ++k) {
    a[k] = r[l[1]][k + 1] - r[l[0]][k + 1];
    b[k] = r[l[2]][k + 1] - r[l[0]][k + 1];
    c[k] = r[l[3]][k + 1] - r[l[0]][k + 1];
  }
  return det3(a, b, c) > 0;
}

// The diagonal of the quad (p, q, cq, cp) of a two-label face: p, q share a label, r is
// the lone node, cp lies on edge p-r and cq on q-r. Returns the diagonal's local ids,
// decided from the face's own data so both tets sharing the face agree.
std::array<int, 2> face_quad_diagonal(const TetContext& t, int p, int q, int cp, int cq, int r) {
  const Index P = t.id[p], Q = t.id[q], CP = t.id[cp], CQ = t.id[cq], R = t.id[r];
  const std::array<int, 2> through_p{p, cq}, through_q{q, cp};
  // An edge point snapped onto r turns the quad into the triangle p q r with the other
  // edge point on one of its edges: only the diagonal through that point avoids a
  // triangle with three corners on a line.
  if (CQ == R && CP != P && CP != R) return through_q;
  if (CP == R && CQ != Q && CQ != R) return through_p;
  const double d_p = dist2(t.pos[p], t.pos[cq]), d_q = dist2(t.pos[q], t.pos[cp]);
  constexpr double kTie = 1e-9;
  if (d_p < d_q * (1 - kTie)) return through_p;
  if (d_q < d_p * (1 - kTie)) return through_q;
  return std::min(P, CQ) <= std::min(Q, CP) ? through_p : through_q;
}

// The diagonal of an interface quad (a, b, c, d) inside a tet: shorter, ties by id.
std::array<int, 2> inner_quad_diagonal(const TetContext& t, int a, int b, int c, int d) {
  const double d_ac = dist2(t.pos[a], t.pos[c]), d_bd = dist2(t.pos[b], t.pos[d]);
  constexpr double kTie = 1e-9;
  if (d_ac < d_bd * (1 - kTie)) return {a, c};
  if (d_bd < d_ac * (1 - kTie)) return {b, d};
  return std::min(t.id[a], t.id[c]) <= std::min(t.id[b], t.id[d]) ? std::array<int, 2>{a, c}
                                                                  : std::array<int, 2>{b, d};
}

void pyramid(int apex, int a, int b, int c, int d, bool diagonal_ac, Label label,
             std::vector<Piece>& out) {
  if (diagonal_ac) {
    out.push_back({{apex, a, b, c}, label});
    out.push_back({{apex, a, c, d}, label});
  } else {
    out.push_back({{apex, a, b, d}, label});
    out.push_back({{apex, b, c, d}, label});
  }
}

bool same_edge(const std::array<int, 2>& e, int x, int y) {
  return (e[0] == x && e[1] == y) || (e[0] == y && e[1] == x);
}

// Prism with bottom v[0..2], top v[3..5] (lateral edges v[i]-v[i+3]); quad i is
// (B_i, B_i+1, T_i+1, T_i) with the given diagonal. False when the diagonals turn
// cyclically (no split into 3 tets without a new point).
bool split_prism(const std::array<int, 6>& v, const std::array<std::array<int, 2>, 3>& diagonal,
                 Label label, std::vector<Piece>& out) {
  auto B = [&](int i) { return v[(i % 3 + 3) % 3]; };
  auto T = [&](int i) { return v[3 + (i % 3 + 3) % 3]; };
  int d[3];  // 0: B_i - T_i+1, 1: B_i+1 - T_i
  for (int i = 0; i < 3; ++i) d[i] = same_edge(diagonal[i], B(i), T(i + 1)) ? 0 : 1;
  if (d[0] == d[1] && d[1] == d[2]) return false;
  for (int i = 0; i < 3; ++i) {
    const int prev = (i + 2) % 3, next = (i + 1) % 3;
    const bool next_ac = d[next] == 0;  // quad i+1 = (B_i+1, B_i+2, T_i+2, T_i+1)
    if (d[i] == 0 && d[prev] == 1) {    // both diagonals at B_i
      out.push_back({{B(i), T(i), T(i + 1), T(i + 2)}, label});
      pyramid(B(i), B(i + 1), B(i + 2), T(i + 2), T(i + 1), next_ac, label, out);
      return true;
    }
    if (d[i] == 1 && d[prev] == 0) {  // both diagonals at T_i
      out.push_back({{T(i), B(i), B(i + 1), B(i + 2)}, label});
      pyramid(T(i), B(i + 1), B(i + 2), T(i + 2), T(i + 1), next_ac, label, out);
      return true;
    }
  }
  return false;  // unreachable for non-constant d
}

int distinct_labels(const TetContext& t) {
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    bool seen = false;
    for (int j = 0; j < i; ++j) seen |= t.label[j] == t.label[i];
    n += !seen;
  }
  return n;
}

// The face opposite node o as triangles, labelled, per the face rules in the header.
void face_triangles(const TetContext& t, int o, std::vector<std::array<int, 3>>& tris,
                    std::vector<Label>& labels) {
  const int* v = kFaceOpposite[o];
  const Label l0 = t.label[v[0]], l1 = t.label[v[1]], l2 = t.label[v[2]];
  if (l0 == l1 && l1 == l2) {
    tris.push_back({v[0], v[1], v[2]});
    labels.push_back(l0);
    return;
  }
  if (l0 != l1 && l1 != l2 && l0 != l2) {
    const int f = kFaceLocal + o;
    for (int k = 0; k < 3; ++k) {
      const int p = v[k], q = v[(k + 1) % 3], r = v[(k + 2) % 3];
      tris.push_back({p, edge_point(p, q), f});
      tris.push_back({p, f, edge_point(p, r)});
      labels.push_back(t.label[p]);
      labels.push_back(t.label[p]);
    }
    return;
  }
  int r, p, q;  // r the lone node
  if (l1 == l2) {
    r = v[0], p = v[1], q = v[2];
  } else if (l0 == l2) {
    r = v[1], p = v[0], q = v[2];
  } else {
    r = v[2], p = v[0], q = v[1];
  }
  const int cp = edge_point(p, r), cq = edge_point(q, r);
  tris.push_back({r, cp, cq});
  labels.push_back(t.label[r]);
  const auto diag = face_quad_diagonal(t, p, q, cp, cq, r);
  if (diag[0] == p) {
    tris.push_back({p, q, cq});
    tris.push_back({p, cq, cp});
  } else {
    tris.push_back({p, q, cp});
    tris.push_back({q, cq, cp});
  }
  labels.push_back(t.label[p]);
  labels.push_back(t.label[p]);
}

void cone(const TetContext& t, std::vector<Piece>& out) {
  std::vector<std::array<int, 3>> tris;
  std::vector<Label> labels;
  for (int o = 0; o < 4; ++o) face_triangles(t, o, tris, labels);
  for (std::size_t k = 0; k < tris.size(); ++k) {
    out.push_back({{tris[k][0], tris[k][1], tris[k][2], kCellLocal}, labels[k]});
  }
}

// Two labels: the prism decomposition; false when a prism cannot be split.
bool two_label_pieces(const TetContext& t, bool flip_inner, std::vector<Piece>& out) {
  int count0 = 0;
  for (int i = 0; i < 4; ++i) count0 += t.label[i] == t.label[0];
  if (count0 == 1 || count0 == 3) {  // 1 vs 3
    int l = 0;
    if (count0 == 3) {
      for (int i = 1; i < 4; ++i) {
        if (t.label[i] != t.label[0]) l = i;
      }
    }
    int o[3], k = 0;
    for (int i = 0; i < 4; ++i) {
      if (i != l) o[k++] = i;
    }
    const int c[3] = {edge_point(l, o[0]), edge_point(l, o[1]), edge_point(l, o[2])};
    out.push_back({{l, c[0], c[1], c[2]}, t.label[l]});
    std::array<std::array<int, 2>, 3> diag;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      diag[i] = face_quad_diagonal(t, o[i], o[j], c[i], c[j], l);
    }
    return split_prism({o[0], o[1], o[2], c[0], c[1], c[2]}, diag, t.label[o[0]], out);
  }
  // 2 vs 2: a1 a2 | b1 b2, c_ij on edge a_i - b_j.
  int a[2] = {0, 0}, b[2] = {0, 0}, na = 0, nb = 0;
  for (int i = 0; i < 4; ++i) {
    if (t.label[i] == t.label[0]) {
      a[na++] = i;
    } else {
      b[nb++] = i;
    }
  }
  const int c11 = edge_point(a[0], b[0]), c12 = edge_point(a[0], b[1]);
  const int c21 = edge_point(a[1], b[0]), c22 = edge_point(a[1], b[1]);
  auto inner = inner_quad_diagonal(t, c11, c12, c22, c21);
  if (flip_inner) {  // the other diagonal of the interface quad
    inner = inner[0] == c11 || inner[0] == c22 ? std::array<int, 2>{c12, c21}
                                               : std::array<int, 2>{c11, c22};
  }
  // Side a: bottom (a1, c11, c12), top (a2, c21, c22).
  const std::array<std::array<int, 2>, 3> diag_a = {
      face_quad_diagonal(t, a[0], a[1], c11, c21, b[0]), inner,
      face_quad_diagonal(t, a[0], a[1], c12, c22, b[1])};
  if (!split_prism({a[0], c11, c12, a[1], c21, c22}, diag_a, t.label[a[0]], out)) return false;
  // Side b: bottom (b1, c11, c21), top (b2, c12, c22).
  const std::array<std::array<int, 2>, 3> diag_b = {
      face_quad_diagonal(t, b[0], b[1], c11, c12, a[0]), inner,
      face_quad_diagonal(t, b[0], b[1], c21, c22, a[1])};
  return split_prism({b[0], c11, c21, b[1], c12, c22}, diag_b, t.label[b[0]], out);
}

Bary floor_bary(Bary b, int n, double floor) {
  double sum = 0;
  for (int k = 0; k < n; ++k) sum += (b[k] = std::max(b[k], floor));
  for (int k = 0; k < n; ++k) b[k] /= sum;
  return b;
}

struct Counters {
  std::int64_t cone_tets = 0, prism_fallbacks = 0, degenerate = 0, cell_points = 0;
  std::array<std::int64_t, 5> by_labels{};
};

// Output of one block of input tets; cell points are numbered within the block first.
struct BlockOutput {
  std::vector<std::array<Index, 4>> tets;  // cell points as -(1 + block-local index)
  std::vector<Label> labels;
  std::vector<Vec3> cell_points;
  Counters counters;
};

struct CutData {
  const double* positions;  // #nodes x 3, after warping
  Index num_nodes;
  Vec3 node_pos(Index n) const {
    const double* p = positions + 3 * static_cast<std::size_t>(n);
    return {p[0], p[1], p[2]};
  }
  const mesh::Mesh* tets;
  const std::vector<Label>* node_labels;
  const std::vector<std::array<Index, 2>>* edges;
  std::vector<Index> edge_point_id;         // per cut edge: a node id (snapped) or a new point id
  std::vector<double> edge_fraction;        // effective fraction (0 or 1 when snapped)
  std::vector<std::array<Index, 3>> faces;  // three-label faces, sorted node ids
  std::vector<Index> face_point_id;
  std::vector<Vec3> new_points;  // edge points, then face points
  Index next_id = 0;             // first id after the edge and face points
};

std::int64_t find_edge(const std::vector<std::array<Index, 2>>& edges, Index u, Index v) {
  const std::array<Index, 2> key = u < v ? std::array<Index, 2>{u, v} : std::array<Index, 2>{v, u};
  auto it = std::lower_bound(edges.begin(), edges.end(), key);
  return it != edges.end() && *it == key ? it - edges.begin() : -1;
}

struct CutPlan {
  std::vector<double> positions;  // #nodes x 3, warped nodes moved onto their cut
  std::vector<Index> snapped_to;  // per cut edge: the node its point sits on, or -1
  std::vector<double> fraction;   // per cut edge, from its first node (0 / 1 if snapped)
  std::int64_t warped = 0, snapped = 0, clamped = 0;
};

constexpr double kWarpVolumeKept = 0.25;

Index find_root(std::vector<Index>& parent, Index x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Warping (isosurface stuffing, lattice cleaving): a node with a cut closer than
// options.snap moves onto the nearest such cut and every cut on its edges moves onto it.
// A node warps only when (1) its cut edges all lead to one other label (warping a node
// between three materials would pinch a layer between them), (2) the cut's edge keeps
// it on every image-border plane it lies on, (3) its connected component of same-label
// nodes keeps another node that has not warped (so no component is lost). Cuts between
// two nodes that did not warp are clamped to [snap, 1 - snap].
CutPlan plan_cuts(const mesh::Mesh& tets, const std::vector<Label>& labels,
                  const std::vector<std::array<Index, 2>>& edges,
                  const std::vector<double>& fractions, const std::vector<std::uint8_t>& planes,
                  const MarchingOptions& options) {
  CutPlan plan;
  plan.positions = tets.points;
  const Index n = static_cast<Index>(tets.num_points());
  const std::size_t num_edges = edges.size();
  plan.snapped_to.assign(num_edges, -1);
  plan.fraction = fractions;
  std::vector<std::int64_t> warp_order(static_cast<std::size_t>(n), -1);
  std::vector<Label> warp_label(static_cast<std::size_t>(n), 0);  // the side it warped to

  if (options.snap > 0) {
    // Cut edges per node (CSR).
    std::vector<std::int64_t> start(static_cast<std::size_t>(n) + 1, 0);
    for (const auto& e : edges) {
      ++start[static_cast<std::size_t>(e[0]) + 1];
      ++start[static_cast<std::size_t>(e[1]) + 1];
    }
    for (Index v = 0; v < n; ++v) start[v + 1] += start[v];
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    std::vector<std::int64_t> incident(static_cast<std::size_t>(start[n]));
    for (std::size_t k = 0; k < num_edges; ++k) {
      incident[static_cast<std::size_t>(fill[edges[k][0]]++)] = static_cast<std::int64_t>(k);
      incident[static_cast<std::size_t>(fill[edges[k][1]]++)] = static_cast<std::int64_t>(k);
    }
    // Components of same-label nodes (joined by uncut tet edges).
    std::vector<Index> parent(static_cast<std::size_t>(n));
    for (Index v = 0; v < n; ++v) parent[v] = v;
    for (std::int64_t c = 0; c < tets.num_cells(); ++c) {
      const Index* v = tets.cell_nodes(c);
      for (const auto& e : kEdges) {
        if (labels[v[e[0]]] != labels[v[e[1]]]) continue;
        const Index a = find_root(parent, v[e[0]]), b = find_root(parent, v[e[1]]);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    }
    // Tets per node, for the validity guard of a warp.
    std::vector<std::int64_t> tet_start(static_cast<std::size_t>(n) + 1, 0);
    for (std::int64_t c = 0; c < tets.num_cells(); ++c) {
      for (int k = 0; k < 4; ++k) ++tet_start[static_cast<std::size_t>(tets.cell_nodes(c)[k]) + 1];
    }
    for (Index v = 0; v < n; ++v) tet_start[v + 1] += tet_start[v];
    std::vector<std::int64_t> tet_fill(tet_start.begin(), tet_start.end() - 1);
    std::vector<std::int64_t> node_tets(static_cast<std::size_t>(tet_start[n]));
    for (std::int64_t c = 0; c < tets.num_cells(); ++c) {
      for (int k = 0; k < 4; ++k)
        node_tets[static_cast<std::size_t>(tet_fill[tets.cell_nodes(c)[k]]++)] = c;
    }
    std::vector<std::int64_t> unwarped(static_cast<std::size_t>(n), 0);
    for (Index v = 0; v < n; ++v) ++unwarped[find_root(parent, v)];

    auto pos = [&](Index v) { return plan.positions.data() + 3 * static_cast<std::size_t>(v); };
    for (Index u = 0; u < n; ++u) {
      const std::int64_t b = start[u], e = start[u + 1];
      if (b == e) continue;
      std::int64_t best = -1;
      double best_dist = 0, best_s = 0;
      for (std::int64_t k = b; k < e; ++k) {
        const std::size_t ei = static_cast<std::size_t>(incident[k]);
        const Index v = edges[ei][0] == u ? edges[ei][1] : edges[ei][0];
        if (warp_order[v] >= 0 && warp_label[v] == labels[u]) continue;  // snapped onto v
        const double s = edges[ei][0] == u ? fractions[ei] : 1 - fractions[ei];
        if (s >= options.snap) continue;
        if (!planes.empty() && (planes[u] & ~planes[v]) != 0) continue;
        const double* x = pos(u);
        const double* y = pos(v);
        const double len = std::sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) +
                                     (x[2] - y[2]) * (x[2] - y[2]));
        if (best < 0 || s * len < best_dist) {
          best = static_cast<std::int64_t>(ei);
          best_dist = s * len;
          best_s = s;
        }
      }
      if (best < 0) continue;
      const Index root = find_root(parent, u);
      if (unwarped[root] <= 1) continue;
      const std::size_t bi = static_cast<std::size_t>(best);
      const Index v = edges[bi][0] == u ? edges[bi][1] : edges[bi][0];
      double* x = pos(u);
      const double* y = pos(v);
      const Vec3 old{x[0], x[1], x[2]};
      for (int a = 0; a < 3; ++a) x[a] += best_s * (y[a] - x[a]);
      // Guard: every tet around u keeps a quarter of its lattice volume (warps of
      // neighbouring nodes towards each other would otherwise flatten or invert tets).
      bool valid = true;
      for (std::int64_t k = tet_start[u]; k < tet_start[u + 1] && valid; ++k) {
        const Index* c = tets.cell_nodes(node_tets[static_cast<std::size_t>(k)]);
        auto at = [&](int i) {
          const double* p = pos(c[i]);
          return Vec3{p[0], p[1], p[2]};
        };
        auto orig = [&](int i) {
          const double* p = tets.point(c[i]);
          return Vec3{p[0], p[1], p[2]};
        };
        valid = volume6(at(0), at(1), at(2), at(3)) >=
                kWarpVolumeKept * volume6(orig(0), orig(1), orig(2), orig(3));
      }
      if (!valid) {
        x[0] = old[0], x[1] = old[1], x[2] = old[2];
        continue;
      }
      --unwarped[root];
      warp_order[u] = plan.warped++;
      warp_label[u] = labels[v];
    }
  }

  const double lo = options.snap;
  for (std::size_t k = 0; k < num_edges; ++k) {
    const Index a = edges[k][0], b = edges[k][1];
    // A warped node takes the cuts on its edges to the label it warped towards.
    const std::int64_t wa = warp_order[a] >= 0 && warp_label[a] == labels[b] ? warp_order[a] : -1;
    const std::int64_t wb = warp_order[b] >= 0 && warp_label[b] == labels[a] ? warp_order[b] : -1;
    if (wa >= 0 || wb >= 0) {  // onto the node that warped first
      const bool onto_a = wa >= 0 && (wb < 0 || wa < wb);
      plan.snapped_to[k] = onto_a ? a : b;
      plan.fraction[k] = onto_a ? 0 : 1;
      ++plan.snapped;
      continue;
    }
    double f = fractions[k];
    if (f == 0 || f == 1) {  // exactly on a node (snap 0 only: otherwise clamped)
      if (lo == 0) {
        plan.snapped_to[k] = f == 0 ? a : b;
        ++plan.snapped;
        continue;
      }
    }
    const double c = std::clamp(f, lo, 1 - lo);
    if (c != f) ++plan.clamped;
    plan.fraction[k] = c;
  }
  return plan;
}

// Fills the context of input tet c (everything but the cell point).
void build_context(const CutData& d, std::int64_t c, TetContext& t) {
  const mesh::Mesh& m = *d.tets;
  const Index* n = m.cell_nodes(c);
  const Index num_nodes = static_cast<Index>(m.num_points());
  auto new_pos = [&](Index id) { return d.new_points[static_cast<std::size_t>(id - num_nodes)]; };
  t.id.fill(-1);
  for (int i = 0; i < 4; ++i) {
    t.id[i] = n[i];
    t.label[i] = (*d.node_labels)[n[i]];
    t.pos[i] = d.node_pos(n[i]);
    t.bary[i] = {};
    t.bary[i][i] = 1;
  }
  for (int e = 0; e < 6; ++e) {
    const int i = kEdges[e][0], j = kEdges[e][1];
    if (t.label[i] == t.label[j]) continue;
    const std::int64_t k = find_edge(*d.edges, n[i], n[j]);
    const Index id = d.edge_point_id[k];
    double f = d.edge_fraction[k];  // from the edge's smaller node
    if (n[i] > n[j]) f = 1 - f;     // from local node i
    t.id[kEdgeLocal + e] = id;
    t.bary[kEdgeLocal + e] = {};
    t.bary[kEdgeLocal + e][i] = 1 - f;
    t.bary[kEdgeLocal + e][j] = f;
    t.pos[kEdgeLocal + e] = id < num_nodes ? d.node_pos(id) : new_pos(id);
  }
  for (int o = 0; o < 4; ++o) {
    const int* v = kFaceOpposite[o];
    const Label a = t.label[v[0]], b = t.label[v[1]], l = t.label[v[2]];
    if (a == b || b == l || a == l) continue;
    std::array<Index, 3> key{n[v[0]], n[v[1]], n[v[2]]};
    std::sort(key.begin(), key.end());
    const auto it = std::lower_bound(d.faces.begin(), d.faces.end(), key);
    const Index id = d.face_point_id[static_cast<std::size_t>(it - d.faces.begin())];
    const int f = kFaceLocal + o;
    t.id[f] = id;
    t.pos[f] = new_pos(id);
    Bary mean{};
    for (int k = 0; k < 3; ++k) {
      const Bary& eb = t.bary[edge_point(v[k], v[(k + 1) % 3])];
      for (int x = 0; x < 4; ++x) mean[x] += eb[x] / 3;
    }
    t.bary[f] = mean;  // (before the floor: used only to place the cell point)
  }
}

// Decomposes tet c into output tets (global ids), appended to `out`.
void cut_tet(const CutData& d, std::int64_t c, double interior_floor, TetContext& t,
             std::vector<Piece>& pieces, BlockOutput& out) {
  const mesh::Mesh& m = *d.tets;
  const Index* n = m.cell_nodes(c);
  Label l0 = (*d.node_labels)[n[0]];
  bool uniform = true;
  for (int i = 1; i < 4; ++i) uniform &= (*d.node_labels)[n[i]] == l0;
  if (uniform) {
    ++out.counters.by_labels[1];
    out.tets.push_back({n[0], n[1], n[2], n[3]});
    out.labels.push_back(l0);
    return;
  }
  build_context(d, c, t);
  const int k = distinct_labels(t);
  ++out.counters.by_labels[k];
  const double parent6 = volume6(t.pos[0], t.pos[1], t.pos[2], t.pos[3]);
  const std::size_t first = out.tets.size();

  auto emit = [&](bool allow_failure) {
    for (const Piece& p : pieces) {
      std::array<int, 4> l = p.local;
      if (!reference_positive(l)) std::swap(l[1], l[2]);
      std::array<Index, 4> g;
      bool repeated = false;
      for (int x = 0; x < 4; ++x) {
        g[x] = l[x] == kCellLocal ? -static_cast<Index>(out.cell_points.size() + 1) : t.id[l[x]];
        for (int y = 0; y < x; ++y) repeated |= g[y] == g[x];
      }
      if (repeated) continue;
      const double v = volume6(t.pos[l[0]], t.pos[l[1]], t.pos[l[2]], t.pos[l[3]]);
      if (!(v > 1e-9 * parent6)) {
        if (allow_failure) return false;
        ++out.counters.degenerate;
      }
      out.tets.push_back(g);
      out.labels.push_back(p.label);
    }
    return true;
  };

  if (k == 2) {
    // 2 vs 2: the interface quad is inside the tet, so either of its diagonals will do.
    int same_as_first = 0;
    for (int i = 0; i < 4; ++i) same_as_first += t.label[i] == t.label[0];
    const bool two_vs_two = same_as_first == 2;
    for (int attempt = 0; attempt < (two_vs_two ? 2 : 1); ++attempt) {
      pieces.clear();
      if (two_label_pieces(t, attempt == 1, pieces)) {
        if (emit(true)) return;
        out.tets.resize(first);
        out.labels.resize(first);
      }
    }
    ++out.counters.prism_fallbacks;
  }
  // Cone from the cell point: the mean of the edge and face points, kept inside.
  Bary mean{};
  int count = 0;
  for (int x = kEdgeLocal; x < kCellLocal; ++x) {
    if (t.id[x] < 0) continue;
    for (int y = 0; y < 4; ++y) mean[y] += t.bary[x][y];
    ++count;
  }
  for (double& y : mean) y /= count;
  const Bary b = floor_bary(mean, 4, interior_floor);
  Vec3 p{0, 0, 0};
  for (int y = 0; y < 4; ++y) {
    for (int a = 0; a < 3; ++a) p[a] += b[y] * t.pos[y][a];
  }
  t.pos[kCellLocal] = p;
  pieces.clear();
  cone(t, pieces);
  ++out.counters.cone_tets;
  emit(false);
  out.cell_points.push_back(p);
}

}  // namespace

std::vector<std::array<Index, 2>> find_cut_edges(const mesh::Mesh& tets,
                                                 const std::vector<Label>& node_labels) {
  const std::int64_t n = tets.num_cells();
  constexpr std::int64_t kBlock = 1 << 14;
  const std::int64_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::array<Index, 2>>> per_block(static_cast<std::size_t>(blocks));
  tbb::parallel_for(std::int64_t{0}, blocks, [&](std::int64_t b) {
    auto& out = per_block[static_cast<std::size_t>(b)];
    for (std::int64_t c = b * kBlock; c < std::min(n, (b + 1) * kBlock); ++c) {
      const Index* v = tets.cell_nodes(c);
      for (const auto& e : kEdges) {
        Index x = v[e[0]], y = v[e[1]];
        if (node_labels[x] == node_labels[y]) continue;
        if (x > y) std::swap(x, y);
        out.push_back({x, y});
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  });
  std::vector<std::array<Index, 2>> all;
  for (auto& b : per_block) all.insert(all.end(), b.begin(), b.end());
  tbb::parallel_sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

Result<MarchingResult> march_tetrahedra(const mesh::Mesh& tets,
                                        const std::vector<Label>& node_labels,
                                        const std::vector<std::array<Index, 2>>& cut_edges,
                                        const std::vector<double>& fractions,
                                        const MarchingOptions& options,
                                        const std::vector<std::uint8_t>& node_planes) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const std::int64_t num_cells = tets.num_cells();
  const std::int64_t num_nodes = tets.num_points();
  if (tets.count_cells(mesh::CellType::kTetrahedron) != num_cells) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "marching tetrahedra needs a mesh of tetrahedra only");
  }
  if (static_cast<std::int64_t>(node_labels.size()) != num_nodes) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "node labels: " + std::to_string(node_labels.size()) + " for " +
                             std::to_string(num_nodes) + " nodes");
  }
  if (fractions.size() != cut_edges.size()) {
    return Status::error(ErrorCode::kInvalidArgument, "one cut fraction per cut edge expected");
  }
  for (double f : fractions) {
    if (!(f >= 0 && f <= 1)) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "cut fractions must be in [0, 1], got " + std::to_string(f));
    }
  }

  const std::size_t num_edges = cut_edges.size();
  MarchingResult result;
  MarchingReport& rep = result.report;
  CutPlan plan = plan_cuts(tets, node_labels, cut_edges, fractions, node_planes, options);
  rep.warped_nodes = plan.warped;
  rep.snapped_cuts = plan.snapped;
  rep.clamped_cuts = plan.clamped;

  CutData d;
  d.positions = plan.positions.data();
  d.num_nodes = static_cast<Index>(num_nodes);
  d.tets = &tets;
  d.node_labels = &node_labels;
  d.edges = &cut_edges;

  // Three-label faces.
  {
    constexpr std::int64_t kBlock = 1 << 14;
    const std::int64_t blocks = (num_cells + kBlock - 1) / kBlock;
    std::vector<std::vector<std::array<Index, 3>>> per_block(static_cast<std::size_t>(blocks));
    tbb::parallel_for(std::int64_t{0}, blocks, [&](std::int64_t b) {
      auto& out = per_block[static_cast<std::size_t>(b)];
      for (std::int64_t c = b * kBlock; c < std::min(num_cells, (b + 1) * kBlock); ++c) {
        const Index* v = tets.cell_nodes(c);
        for (const auto& f : kFaceOpposite) {
          const Label a = node_labels[v[f[0]]], x = node_labels[v[f[1]]], y = node_labels[v[f[2]]];
          if (a == x || x == y || a == y) continue;
          std::array<Index, 3> key{v[f[0]], v[f[1]], v[f[2]]};
          std::sort(key.begin(), key.end());
          out.push_back(key);
        }
      }
    });
    for (auto& b : per_block) d.faces.insert(d.faces.end(), b.begin(), b.end());
    tbb::parallel_sort(d.faces.begin(), d.faces.end());
    d.faces.erase(std::unique(d.faces.begin(), d.faces.end()), d.faces.end());
  }

  // Edge points: a node (snapped), or a new point.
  d.edge_point_id.assign(num_edges, -1);
  d.edge_fraction = std::move(plan.fraction);
  std::int64_t next = num_nodes;
  for (std::size_t e = 0; e < num_edges; ++e) {
    if (plan.snapped_to[e] >= 0) {
      d.edge_point_id[e] = plan.snapped_to[e];
      continue;
    }
    const double f = d.edge_fraction[e];
    d.edge_point_id[e] = static_cast<Index>(std::min<std::int64_t>(next, kMaxIndex));
    ++next;
    const Vec3 a = d.node_pos(cut_edges[e][0]), b = d.node_pos(cut_edges[e][1]);
    d.new_points.push_back(
        {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])});
  }
  // Face points: the mean of the face's three edge points, kept inside the face.
  d.face_point_id.resize(d.faces.size());
  for (std::size_t k = 0; k < d.faces.size(); ++k) {
    const auto& f = d.faces[k];
    Bary mean{};
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      const Index x = std::min(f[i], f[j]), y = std::max(f[i], f[j]);
      const std::int64_t e = find_edge(cut_edges, x, y);
      const double t = d.edge_fraction[static_cast<std::size_t>(e)];
      const int ix = x == f[i] ? i : j, iy = ix == i ? j : i;
      mean[ix] += (1 - t) / 3;
      mean[iy] += t / 3;
    }
    const Bary b = floor_bary(mean, 3, options.interior_floor);
    Vec3 p{0, 0, 0};
    for (int i = 0; i < 3; ++i) {
      const Vec3 q = d.node_pos(f[i]);
      for (int a = 0; a < 3; ++a) p[a] += b[i] * q[a];
    }
    d.face_point_id[k] = static_cast<Index>(std::min<std::int64_t>(next, kMaxIndex));
    ++next;
    d.new_points.push_back(p);
  }
  if (next > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge,
                         "marching tetrahedra: points exceed the 32-bit index limit");
  }
  d.next_id = static_cast<Index>(next);

  constexpr std::int64_t kBlock = 1 << 12;
  const std::int64_t num_blocks = (num_cells + kBlock - 1) / kBlock;
  std::vector<BlockOutput> blocks(static_cast<std::size_t>(num_blocks));
  tbb::parallel_for(std::int64_t{0}, num_blocks, [&](std::int64_t b) {
    BlockOutput& out = blocks[static_cast<std::size_t>(b)];
    TetContext t;
    std::vector<Piece> pieces;
    for (std::int64_t c = b * kBlock; c < std::min(num_cells, (b + 1) * kBlock); ++c) {
      cut_tet(d, c, options.interior_floor, t, pieces, out);
    }
  });

  // Assemble: cell points after the edge and face points, labels 0 dropped, unused nodes
  // removed (the used ones keep their order).
  Counters total;
  std::int64_t cell_points = 0, out_tets = 0;
  std::vector<std::int64_t> cell_base(blocks.size()), tet_base(blocks.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    cell_base[b] = cell_points;
    tet_base[b] = out_tets;
    cell_points += static_cast<std::int64_t>(blocks[b].cell_points.size());
    for (Label l : blocks[b].labels) out_tets += l != kBackground;
    const Counters& c = blocks[b].counters;
    total.cone_tets += c.cone_tets;
    total.prism_fallbacks += c.prism_fallbacks;
    total.degenerate += c.degenerate;
    for (int k = 0; k < 5; ++k) total.by_labels[k] += c.by_labels[k];
  }
  const std::int64_t all_points = static_cast<std::int64_t>(d.next_id) + cell_points;
  if (all_points > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge,
                         "marching tetrahedra: points exceed the 32-bit index limit");
  }
  mesh::Mesh& out = result.mesh;
  out.set_uniform(mesh::CellType::kTetrahedron);
  out.connectivity.resize(static_cast<std::size_t>(out_tets * 4));
  out.labels.resize(static_cast<std::size_t>(out_tets));
  std::vector<std::atomic<char>> used(static_cast<std::size_t>(all_points));
  for (auto& u : used) u.store(0, std::memory_order_relaxed);
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t b) {
    const BlockOutput& blk = blocks[b];
    std::int64_t o = tet_base[b];
    for (std::size_t k = 0; k < blk.tets.size(); ++k) {
      if (blk.labels[k] == kBackground) continue;
      for (int x = 0; x < 4; ++x) {
        Index v = blk.tets[k][x];
        if (v < 0) v = static_cast<Index>(d.next_id + cell_base[b] + (-v - 1));
        out.connectivity[static_cast<std::size_t>(4 * o + x)] = v;
        used[static_cast<std::size_t>(v)].store(1, std::memory_order_relaxed);
      }
      out.labels[static_cast<std::size_t>(o)] = blk.labels[k];
      ++o;
    }
  });
  std::vector<Index> new_id(static_cast<std::size_t>(all_points), -1);
  Index count = 0;
  for (std::int64_t p = 0; p < all_points; ++p) {
    if (used[static_cast<std::size_t>(p)].load(std::memory_order_relaxed)) {
      new_id[static_cast<std::size_t>(p)] = count++;
    }
  }
  out.points.resize(static_cast<std::size_t>(count) * 3);
  result.input_node.assign(static_cast<std::size_t>(count), -1);
  auto put = [&](std::int64_t p, const Vec3& x) {
    const Index id = new_id[static_cast<std::size_t>(p)];
    if (id < 0) return;
    for (int a = 0; a < 3; ++a) out.points[static_cast<std::size_t>(3 * id + a)] = x[a];
    if (p < num_nodes) result.input_node[static_cast<std::size_t>(id)] = static_cast<Index>(p);
  };
  for (std::int64_t p = 0; p < num_nodes; ++p) put(p, d.node_pos(static_cast<Index>(p)));
  for (std::size_t k = 0; k < d.new_points.size(); ++k) {
    put(num_nodes + static_cast<std::int64_t>(k), d.new_points[k]);
  }
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    for (std::size_t k = 0; k < blocks[b].cell_points.size(); ++k) {
      put(d.next_id + cell_base[b] + static_cast<std::int64_t>(k), blocks[b].cell_points[k]);
    }
  }
  tbb::parallel_for(std::size_t{0}, out.connectivity.size(), [&](std::size_t i) {
    out.connectivity[i] = new_id[static_cast<std::size_t>(out.connectivity[i])];
  });

  rep.input_tets = num_cells;
  rep.tets_by_labels = total.by_labels;
  rep.cut_edges = static_cast<std::int64_t>(num_edges);
  rep.face_points = static_cast<std::int64_t>(d.faces.size());
  rep.cell_points = cell_points;
  rep.cone_tets = total.cone_tets;
  rep.prism_fallbacks = total.prism_fallbacks;
  rep.degenerate_tets = total.degenerate;
  rep.output_tets = out_tets;
  return result;
}

}  // namespace voxmesh::boundary
