#include "voxmesh/boundary/sliver_repair.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "boundary_graph.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::boundary {

Status SliverRepairOptions::validate() const {
  if (!(below_deg > 0 && below_deg < 60)) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "sliver repair bound must be in (0, 60) degrees, got " + std::to_string(below_deg));
  }
  if (!(max_dihedral_deg > 90 && max_dihedral_deg <= 180)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "sliver repair largest-angle bound must be in (90, 180] degrees, got " +
                             std::to_string(max_dihedral_deg));
  }
  if (max_passes < 1 || max_passes > 100) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "sliver repair passes must be in [1, 100], got " + std::to_string(max_passes));
  }
  return Status::ok();
}

namespace {

using detail::dot;
using detail::NodeRole;
using detail::Vec3;

// Bad tets (smallest-angle key above bound_key) and the largest key over all tets.
struct TetScan {
  std::vector<std::int64_t> bad;
  double worst_key = -2;
};

TetScan scan_tets(const mesh::Mesh& mesh, double bound_key) {
  const std::int64_t cells = mesh.num_cells();
  std::vector<double> key(static_cast<std::size_t>(cells), -2);
  tbb::parallel_for(std::int64_t{0}, cells, [&](std::int64_t c) {
    if (mesh.cell_type(c) == mesh::CellType::kTetrahedron) {
      key[c] = detail::keys_with(mesh, c, -1, nullptr).max_key;
    }
  });
  TetScan scan;
  for (std::int64_t c = 0; c < cells; ++c) {
    scan.worst_key = std::max(scan.worst_key, key[c]);
    if (key[c] > bound_key) scan.bad.push_back(c);
  }
  return scan;
}

Vec3 sub(const double* a, const double* b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// Removes the component of s along the unit vector u (keep_along false) or keeps only it.
Vec3 project(Vec3 s, const Vec3& u, bool keep_along) {
  const double along = dot(s, u);
  for (int d = 0; d < 3; ++d) s[d] = keep_along ? along * u[d] : s[d] - along * u[d];
  return s;
}

// Flips (topological repair): the old tets and their replacement cover the same region
// and keep its outer faces, so conformity, labels, boundaries and interfaces stay; only
// tets of one label inside it are re-split. Two kinds, both for the bad tets:
//   2-3: the two tets across an inner face become three around the edge joining their far
//        nodes;
//   edge removal (3-2 and its generalisation, Shewchuk's n -> 2n-4): the n = 3..7 tets
//        around an inner edge ab become, for a triangulation of the ring of their far
//        nodes, the tets joining each ring triangle to a and to b; every triangulation is
//        tried (at most 42).
// A flip is taken when the worst smallest angle of the new tets is strictly better than
// that of the old, no new tet is inverted, the volume is the same, and no largest angle
// grows beyond max(cap, the old tets' largest).
struct FlipCandidate {
  double worst_key = 0;  // of the new tets
  std::vector<std::int64_t> old_cells;
  std::vector<std::array<Index, 4>> tets;
};

constexpr int kMaxRing = 7;

quality::TetKeys keys_of(const mesh::Mesh& mesh, const std::array<Index, 4>& t) {
  return quality::tet_keys(mesh.point(t[0]), mesh.point(t[1]), mesh.point(t[2]), mesh.point(t[3]));
}

// The triangulations of a convex n-gon (vertices 0..n-1), n in [3, kMaxRing].
using Triangulation = std::vector<std::array<int, 3>>;
std::vector<Triangulation> polygon_triangulations(const std::vector<int>& poly) {
  if (poly.size() < 3) return {Triangulation{}};
  std::vector<Triangulation> out;
  // The triangle on the edge (first, last) has apex poly[k]; the two sides recurse.
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
    const std::vector<int> left(poly.begin(), poly.begin() + static_cast<std::ptrdiff_t>(k) + 1);
    const std::vector<int> right(poly.begin() + static_cast<std::ptrdiff_t>(k), poly.end());
    for (const Triangulation& l : polygon_triangulations(left)) {
      for (const Triangulation& r : polygon_triangulations(right)) {
        Triangulation t = l;
        t.insert(t.end(), r.begin(), r.end());
        t.push_back({poly.front(), poly[k], poly.back()});
        out.push_back(std::move(t));
      }
    }
  }
  return out;
}

const std::vector<Triangulation>& ring_triangulations(int n) {
  static const std::array<std::vector<Triangulation>, kMaxRing + 1> table = [] {
    std::array<std::vector<Triangulation>, kMaxRing + 1> t;
    for (int m = 3; m <= kMaxRing; ++m) {
      std::vector<int> poly(static_cast<std::size_t>(m));
      for (int i = 0; i < m; ++i) poly[i] = i;
      t[m] = polygon_triangulations(poly);
    }
    return t;
  }();
  return table[n];
}

// The cells around node p that also hold node q (and node r when r >= 0).
void cells_with(const mesh::Mesh& mesh, const mesh::NodeCells& incidence, Index p, Index q, Index r,
                std::vector<std::int64_t>& out) {
  out.clear();
  for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) {
    const Index* t = mesh.cell_nodes(*c);
    bool has_q = false, has_r = r < 0;
    for (int k = 0; k < 4; ++k) {
      has_q |= t[k] == q;
      has_r |= t[k] == r;
    }
    if (has_q && has_r) out.push_back(*c);
  }
}

// Judges replacing `old` (same label, none touched in this pass) by `tets`; keeps the
// better one in `best`.
void judge_flip(const mesh::Mesh& mesh, const std::vector<std::int64_t>& old,
                const std::vector<std::array<Index, 4>>& tets, double cap_key,
                FlipCandidate& best) {
  double old_worst = -2, old_largest = 2, old_volume = 0;
  for (const std::int64_t c : old) {
    const quality::TetKeys k = detail::keys_with(mesh, c, -1, nullptr);
    old_worst = std::max(old_worst, k.max_key);
    old_largest = std::min(old_largest, k.min_key);
    old_volume += k.volume6;
  }
  double worst = -2, volume = 0;
  for (const auto& t : tets) {
    const quality::TetKeys k = keys_of(mesh, t);
    if (!(k.volume6 > 0) || k.min_key < std::min(cap_key, old_largest)) return;
    worst = std::max(worst, k.max_key);
    volume += k.volume6;
  }
  // Positive tets of the same total volume over the same outer faces: the same region.
  if (std::abs(volume - old_volume) > 1e-9 * old_volume) return;
  if (!(worst < old_worst - 1e-12) || (!best.tets.empty() && worst >= best.worst_key)) return;
  best.worst_key = worst;
  best.old_cells = old;
  best.tets = tets;
}

// The far nodes of the tets around edge (a, b) in ring order, when they close one ring of
// distinct nodes; else empty.
std::vector<Index> edge_ring(const mesh::Mesh& mesh, const std::vector<std::int64_t>& around,
                             Index a, Index b) {
  std::vector<std::array<Index, 2>> pairs;
  for (const std::int64_t o : around) {
    std::array<Index, 2> pr{-1, -1};
    int m = 0;
    for (int k = 0; k < 4; ++k) {
      const Index v = mesh.cell_nodes(o)[k];
      if (v != a && v != b && m < 2) pr[m++] = v;
    }
    if (m != 2) return {};
    pairs.push_back(pr);
  }
  std::vector<Index> ring{pairs[0][0], pairs[0][1]};
  std::vector<char> used(pairs.size(), 0);
  used[0] = 1;
  while (ring.size() < pairs.size()) {
    bool found = false;
    for (std::size_t k = 0; k < pairs.size() && !found; ++k) {
      if (used[k] || (pairs[k][0] != ring.back() && pairs[k][1] != ring.back())) continue;
      const Index next = pairs[k][0] == ring.back() ? pairs[k][1] : pairs[k][0];
      if (std::find(ring.begin(), ring.end(), next) != ring.end()) return {};
      ring.push_back(next);
      used[k] = 1;
      found = true;
    }
    if (!found) return {};
  }
  // The last tet closes the ring.
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!used[k]) {
      const bool closes = (pairs[k][0] == ring.back() && pairs[k][1] == ring.front()) ||
                          (pairs[k][1] == ring.back() && pairs[k][0] == ring.front());
      return closes ? ring : std::vector<Index>{};
    }
  }
  return {};
}

struct FlipPass {
  std::int64_t two_three = 0, edge_removals = 0;
};

// One pass of flips over the bad tets, each old tet flipped at most once per pass. New
// tets go into the old tets' slots and, when more, at the end; freed slots are listed in
// `removed` (removed from the mesh by the caller). Needs uniform tets.
FlipPass flip_bad_tets(mesh::Mesh& mesh, const mesh::NodeCells& incidence,
                       const std::vector<std::int64_t>& bad, double cap_key,
                       std::vector<std::int64_t>& removed) {
  FlipPass out;
  std::vector<char> touched(static_cast<std::size_t>(mesh.num_cells()), 0);
  std::vector<std::int64_t> around, pair(2);
  std::vector<std::array<Index, 4>> tets;
  for (const std::int64_t c : bad) {
    if (touched[c]) continue;
    const std::array<Index, 4> t{mesh.cell_nodes(c)[0], mesh.cell_nodes(c)[1],
                                 mesh.cell_nodes(c)[2], mesh.cell_nodes(c)[3]};
    const Label label = mesh.labels[c];
    FlipCandidate best;
    // 2-3 across the face opposite local node i: t with each of the face's nodes replaced
    // in turn by the neighbour's far node e (t's orientation).
    for (int i = 0; i < 4; ++i) {
      const Index a = t[(i + 1) % 4], b = t[(i + 2) % 4], f = t[(i + 3) % 4];
      cells_with(mesh, incidence, a, b, f, around);
      if (around.size() != 2) continue;
      const std::int64_t n = around[0] == c ? around[1] : around[0];
      if (touched[n] || mesh.labels[n] != label) continue;
      Index e = -1;
      for (int k = 0; k < 4; ++k) {
        const Index v = mesh.cell_nodes(n)[k];
        if (v != a && v != b && v != f) e = v;
      }
      tets.clear();
      for (int j = 0; j < 4; ++j) {
        if (j == i) continue;
        tets.push_back(t);
        tets.back()[j] = e;
      }
      pair[0] = c;
      pair[1] = n;
      judge_flip(mesh, pair, tets, cap_key, best);
    }
    // Edge removal of edge (t[i], t[j]) when 3..kMaxRing tets of this label close a ring
    // around it.
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        const Index a = t[i], b = t[j];
        cells_with(mesh, incidence, a, b, -1, around);
        if (around.size() < 3 || around.size() > kMaxRing) continue;
        bool ok = true;
        for (const std::int64_t o : around) ok = ok && !touched[o] && mesh.labels[o] == label;
        if (!ok) continue;
        const std::vector<Index> ring = edge_ring(mesh, around, a, b);
        if (ring.empty()) continue;
        for (const Triangulation& tri : ring_triangulations(static_cast<int>(ring.size()))) {
          tets.clear();
          for (const auto& [u, v, w] : tri) {
            std::array<Index, 4> ta{ring[u], ring[v], ring[w], a}, tb{ring[v], ring[u], ring[w], b};
            if (keys_of(mesh, ta).volume6 < 0) {
              std::swap(ta[0], ta[1]);
              std::swap(tb[0], tb[1]);
            }
            tets.push_back(ta);
            tets.push_back(tb);
          }
          judge_flip(mesh, around, tets, cap_key, best);
        }
      }
    }
    if (best.tets.empty()) continue;
    const std::size_t old_n = best.old_cells.size(), new_n = best.tets.size();
    for (std::size_t k = 0; k < old_n; ++k) {
      const std::int64_t o = best.old_cells[k];
      touched[o] = 1;
      if (k < new_n) {
        std::copy(best.tets[k].begin(), best.tets[k].end(), mesh.cell_nodes(o));
      } else {
        removed.push_back(o);
      }
    }
    for (std::size_t k = old_n; k < new_n; ++k) {
      mesh.connectivity.insert(mesh.connectivity.end(), best.tets[k].begin(), best.tets[k].end());
      mesh.labels.push_back(label);
    }
    ++(old_n == 2 && new_n == 3 ? out.two_three : out.edge_removals);
  }
  return out;
}

// Removes the listed tets (uniform tet storage, no cell data).
void remove_tets(mesh::Mesh& mesh, std::vector<std::int64_t>& removed) {
  if (removed.empty()) return;
  std::sort(removed.begin(), removed.end());
  std::int64_t out = 0;
  std::size_t r = 0;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (r < removed.size() && removed[r] == c) {
      ++r;
      continue;
    }
    if (out != c) {
      std::copy_n(mesh.connectivity.begin() + 4 * c, 4, mesh.connectivity.begin() + 4 * out);
      mesh.labels[out] = mesh.labels[c];
    }
    ++out;
  }
  mesh.connectivity.resize(static_cast<std::size_t>(4 * out));
  mesh.labels.resize(static_cast<std::size_t>(out));
  removed.clear();
}

}  // namespace

Result<SliverRepairReport> repair_slivers(mesh::Mesh& mesh, const SliverRepairOptions& options,
                                          const BorderPlanes& planes) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VOXMESH_RETURN_IF_ERROR(detail::check_input(mesh, planes, "sliver repair"));
  const std::int64_t n = mesh.num_points();
  const auto t0 = std::chrono::steady_clock::now();
  SliverRepairReport rep;
  rep.below_deg = options.below_deg;
  const double bound_key = detail::key_of_angle(options.below_deg);
  const double cap_key = detail::key_of_angle(options.max_dihedral_deg);
  TetScan scan = scan_tets(mesh, bound_key);
  rep.bad_before = static_cast<std::int64_t>(scan.bad.size());
  rep.min_dihedral_before_deg =
      mesh.num_cells() > 0 ? quality::dihedral_deg_from_key(scan.worst_key) : 0;

  if (!scan.bad.empty()) {
    mesh::NodeCells incidence = mesh::node_cells(mesh);
    // Flips re-split cells, so they need plain tet storage without per-cell data.
    const bool flips = options.flips && mesh.uniform_type == mesh::CellType::kTetrahedron &&
                       mesh.cell_data.empty() && mesh.face_sets.empty();
    std::vector<std::int64_t> removed;
    const detail::BoundaryGraph g = detail::build_boundary_graph(mesh, incidence, planes);
    auto movable = [&](Index p) {
      if (g.non_tet[p]) return false;
      return g.role[p] == NodeRole::kInterior || g.role[p] == NodeRole::kSurface ||
             g.role[p] == NodeRole::kCurve;
    };
    std::vector<std::int32_t> slot(static_cast<std::size_t>(n), -1);
    std::vector<Vec3> normal;
    for (int pass = 0; pass < options.max_passes && !scan.bad.empty(); ++pass) {
      ++rep.passes;
      // The movable nodes of the bad tets, ascending.
      std::vector<Index> work;
      for (const std::int64_t c : scan.bad) {
        const Index* t = mesh.cell_nodes(c);
        for (int k = 0; k < 4; ++k) {
          if (movable(t[k])) work.push_back(t[k]);
        }
      }
      std::sort(work.begin(), work.end());
      work.erase(std::unique(work.begin(), work.end()), work.end());
      // Surface normals of the nodes among them, from the current positions (used for
      // the surface nodes).
      normal.resize(work.size());
      for (std::size_t i = 0; i < work.size(); ++i) slot[work[i]] = static_cast<std::int32_t>(i);
      detail::surface_normals(mesh, g, slot, normal);

      std::int64_t moved = 0;
      std::vector<Vec3> candidates;
      std::vector<double> key_before, largest_before;  // smallest / largest angle keys
      for (std::size_t wi = 0; wi < work.size(); ++wi) {
        const Index p = work[wi];
        double* x = mesh.points.data() + 3 * static_cast<std::int64_t>(p);
        // The node's own constraint: the unit vector a move is projected off (surface:
        // its normal) or onto (curve: its tangent).
        Vec3 unit{0, 0, 0};
        if (g.role[p] == NodeRole::kSurface) {
          const double len = std::sqrt(dot(normal[wi], normal[wi]));
          if (len == 0) continue;
          for (int d = 0; d < 3; ++d) unit[d] = normal[wi][d] / len;
        } else if (g.role[p] == NodeRole::kCurve) {
          const Vec3 t =
              sub(mesh.point(g.neighbours[g.start[p] + 1]), mesh.point(g.neighbours[g.start[p]]));
          const double len = std::sqrt(dot(t, t));
          if (len == 0) continue;
          for (int d = 0; d < 3; ++d) unit[d] = t[d] / len;
        }
        // Surface nodes move at most a third of their mean surface edge, so the surface
        // moves by O(step^2 / radius) only.
        double cap = 0;
        if (g.role[p] == NodeRole::kSurface) {
          for (std::int64_t e = g.start[p]; e < g.start[p + 1]; ++e) {
            const Vec3 d = sub(mesh.point(g.neighbours[e]), x);
            cap += std::sqrt(dot(d, d));
          }
          cap /= 3.0 * static_cast<double>(std::max<std::int64_t>(1, g.start[p + 1] - g.start[p]));
        }
        auto constrain = [&](Vec3 s) {
          if (g.role[p] == NodeRole::kSurface) s = project(s, unit, false);
          if (g.role[p] == NodeRole::kCurve) s = project(s, unit, true);
          s = detail::constrain_to_border(g, p, s);
          const double len = std::sqrt(dot(s, s));
          if (cap > 0 && len > cap) {
            for (double& v : s) v *= cap / len;
          }
          return s;
        };
        // The state around the node now.
        int bad0 = 0;
        double worst0 = -2;
        key_before.clear();
        largest_before.clear();
        for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) {
          const quality::TetKeys keys = detail::keys_with(mesh, *c, -1, nullptr);
          const double k = keys.max_key;
          key_before.push_back(k);
          largest_before.push_back(keys.min_key);
          worst0 = std::max(worst0, k);
          if (k > bound_key) ++bad0;
        }
        if (bad0 == 0) continue;  // repaired by an earlier move

        candidates.clear();
        {
          Vec3 centroid{0, 0, 0};
          double count = 0;
          if (g.role[p] == NodeRole::kInterior) {
            for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) {
              const Index* t = mesh.cell_nodes(*c);
              for (int k = 0; k < 4; ++k) {
                if (t[k] == p) continue;
                for (int d = 0; d < 3; ++d) centroid[d] += mesh.point(t[k])[d];
                count += 1;
              }
            }
          } else {
            for (std::int64_t e = g.start[p]; e < g.start[p + 1]; ++e) {
              for (int d = 0; d < 3; ++d) centroid[d] += mesh.point(g.neighbours[e])[d];
              count += 1;
            }
          }
          if (count > 0) {
            Vec3 s;
            for (int d = 0; d < 3; ++d) s[d] = centroid[d] / count - x[d];
            s = constrain(s);
            for (const double f : {1.0, 0.5, 0.25}) {
              candidates.push_back({f * s[0], f * s[1], f * s[2]});
            }
          }
        }
        for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) {
          if (key_before[c - incidence.begin(p)] <= bound_key) continue;
          const Index* t = mesh.cell_nodes(*c);
          const double* q[3];
          int m = 0;
          double edge_sum = 0;
          for (int a = 0; a < 4; ++a) {
            if (t[a] != p) q[m++] = mesh.point(t[a]);
            for (int b = a + 1; b < 4; ++b) {
              const Vec3 e = sub(mesh.point(t[a]), mesh.point(t[b]));
              edge_sum += std::sqrt(dot(e, e));
            }
          }
          Vec3 away = detail::cross(sub(q[1], q[0]), sub(q[2], q[0]));
          const double len = std::sqrt(dot(away, away));
          if (len == 0) continue;
          if (dot(away, sub(x, q[0])) < 0) {
            for (double& v : away) v = -v;
          }
          const double h = edge_sum / 6.0;
          Vec3 s = constrain({away[0] / len * h, away[1] / len * h, away[2] / len * h});
          for (const double f : {0.3, 0.15, 0.05})
            candidates.push_back({f * s[0], f * s[1], f * s[2]});
          // Down the gradient of this tet's smallest-angle key (central differences), the
          // steepest way up for its worst angle, whatever its shape.
          Vec3 grad{0, 0, 0};
          const double dh = 1e-4 * h;
          for (int d = 0; d < 3; ++d) {
            double plus[3] = {x[0], x[1], x[2]}, minus[3] = {x[0], x[1], x[2]};
            plus[d] += dh;
            minus[d] -= dh;
            grad[d] = (detail::keys_with(mesh, *c, p, plus).max_key -
                       detail::keys_with(mesh, *c, p, minus).max_key) /
                      (2 * dh);
          }
          Vec3 down = constrain({-grad[0], -grad[1], -grad[2]});
          const double glen = std::sqrt(dot(down, down));
          if (glen > 0) {
            for (const double f : {0.2, 0.1, 0.05, 0.02}) {
              candidates.push_back(
                  {f * h * down[0] / glen, f * h * down[1] / glen, f * h * down[2] / glen});
            }
          }
        }

        int best_bad = bad0;
        double best_worst = worst0;
        const Vec3* best = nullptr;
        for (const Vec3& s : candidates) {
          if (dot(s, s) == 0) continue;
          const double at[3] = {x[0] + s[0], x[1] + s[1], x[2] + s[2]};
          int bad = 0;
          double worst = -2;
          bool ok = true;
          for (const Index* c = incidence.begin(p); c != incidence.end(p) && ok; ++c) {
            const double before = key_before[c - incidence.begin(p)];
            const quality::TetKeys k = detail::keys_with(mesh, *c, p, at);
            ok = k.volume6 > 0 && k.max_key <= std::max(bound_key, worst0) &&
                 (before > bound_key || k.max_key <= bound_key) &&
                 k.min_key >= std::min(cap_key, largest_before[c - incidence.begin(p)]);
            worst = std::max(worst, k.max_key);
            if (k.max_key > bound_key) ++bad;
          }
          if (!ok) continue;
          if (bad < best_bad || (bad == best_bad && worst < best_worst - 1e-12)) {
            best_bad = bad;
            best_worst = worst;
            best = &s;
          }
        }
        if (best == nullptr) continue;  // only strict improvements are kept as best
        for (int d = 0; d < 3; ++d) x[d] += (*best)[d];
        ++moved;
        ++(g.role[p] == NodeRole::kInterior  ? rep.interior_moves
           : g.role[p] == NodeRole::kSurface ? rep.surface_moves
                                             : rep.curve_moves);
      }
      for (const Index p : work) slot[p] = -1;
      std::int64_t flipped = 0;
      if (flips) {
        scan = scan_tets(mesh, bound_key);
        const FlipPass f = flip_bad_tets(mesh, incidence, scan.bad, cap_key, removed);
        rep.flips_2_3 += f.two_three;
        rep.edge_removals += f.edge_removals;
        flipped = f.two_three + f.edge_removals;
        if (flipped > 0) {
          remove_tets(mesh, removed);
          incidence = mesh::node_cells(mesh);
        }
      }
      scan = scan_tets(mesh, bound_key);
      if (moved == 0 && flipped == 0) break;
    }
    for (const std::int64_t c : scan.bad) {
      const Index* t = mesh.cell_nodes(c);
      if (!movable(t[0]) && !movable(t[1]) && !movable(t[2]) && !movable(t[3])) ++rep.bad_fixed;
    }
  }
  rep.bad_after = static_cast<std::int64_t>(scan.bad.size());
  rep.min_dihedral_after_deg =
      mesh.num_cells() > 0 ? quality::dihedral_deg_from_key(scan.worst_key) : 0;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace voxmesh::boundary
