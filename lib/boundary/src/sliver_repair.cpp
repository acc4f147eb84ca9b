#include "voxmesh/boundary/sliver_repair.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <tuple>
#include <unordered_map>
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
  if (!(leave_surface >= 0 && leave_surface <= 0.5)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "sliver repair leave-surface fraction must be in [0, 0.5], got " +
                             std::to_string(leave_surface));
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
// `removed` (removed from the mesh by the caller). Flipped cells are marked in `touched`
// (#cells at the start of the pass) and their nodes in `locked` (#points): their
// incidence is stale until rebuilt. Needs uniform tets.
FlipPass flip_bad_tets(mesh::Mesh& mesh, const mesh::NodeCells& incidence,
                       const std::vector<std::int64_t>& bad, double cap_key,
                       std::vector<std::int64_t>& removed, std::vector<char>& touched,
                       std::vector<char>& locked) {
  FlipPass out;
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
      for (int v = 0; v < 4; ++v) locked[mesh.cell_nodes(o)[v]] = 1;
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

// Edge collapse (for the needles flips cannot reach: a short edge, mostly between two
// nodes of one curve where three materials meet): node b merges into its neighbour a, the
// tets holding both vanish, the others take a for b. Taken only when
//   - b's material pairs (label pairs of the interface and boundary faces around it, the
//     outside counting as label 0) are among a's, and b's border planes among a's, so b
//     merges along its own surface, curve or corner;
//   - the interfaces keep their combinatorics: the boundary and interface triangles of the
//     region around a and b, with b renamed a and the triangles through both dropped, are
//     exactly those after the collapse, with the same labels on either side (so no layer
//     is squeezed out and no component lost);
//   - no tet repeats (the link condition) and no face is in three tets;
//   - every new tet is positive, the worst smallest angle of the region strictly better,
//     and no largest angle grows beyond max(cap, the region's largest).
struct FaceSides {
  std::array<Index, 3> nodes;  // sorted
  Label inside, outside;       // labels on either side (outside: 0 for the exterior)
};

bool operator<(const FaceSides& x, const FaceSides& y) {
  return std::tie(x.nodes, x.inside, x.outside) < std::tie(y.nodes, y.inside, y.outside);
}

std::array<Index, 3> sorted_face(const std::array<Index, 4>& t, int opposite) {
  std::array<Index, 3> f{t[(opposite + 1) % 4], t[(opposite + 2) % 4], t[(opposite + 3) % 4]};
  std::sort(f.begin(), f.end());
  return f;
}

// The interface and boundary triangles of the region `tets` (labels `labels`): faces held
// by two region tets of different labels, and faces held once, whose other side is
// `outer(face)` (a label, 0 outside, or -1 when it cannot be told). Pairs sorted. False on
// a face held three times or an unknown side.
template <class Outer>
bool region_interfaces(const std::vector<std::array<Index, 4>>& tets,
                       const std::vector<Label>& labels, const Outer& outer,
                       std::vector<FaceSides>& out) {
  std::vector<std::pair<std::array<Index, 3>, Label>> faces;
  for (std::size_t i = 0; i < tets.size(); ++i) {
    for (int k = 0; k < 4; ++k) faces.emplace_back(sorted_face(tets[i], k), labels[i]);
  }
  std::sort(faces.begin(), faces.end());
  out.clear();
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i;
    while (j < faces.size() && faces[j].first == faces[i].first) ++j;
    if (j - i > 2) return false;
    Label x = faces[i].second, y;
    if (j - i == 2) {
      y = faces[i + 1].second;
    } else {
      const long side = outer(faces[i].first);
      if (side < 0) return false;
      y = static_cast<Label>(side);
    }
    if (x != y) out.push_back({faces[i].first, std::min(x, y), std::max(x, y)});
    i = j;
  }
  std::sort(out.begin(), out.end());
  return true;
}

struct CollapseCandidate {
  double worst_key = 0;
  Index from = -1, into = -1;
};

// One pass of collapses of the edges of bad tets, after the flips of the same pass (their
// `touched` cells and `locked` nodes are left alone). Collapsed tets are listed in
// `removed`; merged nodes keep their (now unused) points. The nodes of collapsed regions
// are marked in `frozen` (#points) and locked, their cells touched.
std::int64_t collapse_bad_edges(mesh::Mesh& mesh, const mesh::NodeCells& incidence,
                                const std::vector<std::int64_t>& bad, const BorderPlanes& planes,
                                double cap_key, std::vector<std::int64_t>& removed,
                                std::vector<char>& touched, std::vector<char>& locked,
                                std::vector<char>& frozen) {
  std::int64_t collapses = 0;
  std::vector<std::int64_t> region, around;
  std::vector<std::array<Index, 4>> old_tets, new_tets;
  std::vector<Label> old_labels, new_labels;
  std::vector<FaceSides> before, after;
  auto tet_of = [&](std::int64_t c) {
    const Index* t = mesh.cell_nodes(c);
    return std::array<Index, 4>{t[0], t[1], t[2], t[3]};
  };
  // The label on the far side of a face of the region that holds neither a nor b: the
  // other tet holding it, 0 when none, -1 when that tet was changed in this pass.
  auto outside_of = [&](const std::array<Index, 3>& f, Index a, Index b) -> long {
    if (f[0] == a || f[1] == a || f[2] == a || f[0] == b || f[1] == b || f[2] == b) return 0;
    cells_with(mesh, incidence, f[0], f[1], f[2], around);
    for (const std::int64_t o : around) {
      if (std::find(region.begin(), region.end(), o) != region.end()) continue;
      return touched[o] ? -1 : static_cast<long>(mesh.labels[o]);
    }
    return 0;
  };
  // The material pairs around node v in the region's interfaces (before).
  auto pairs_at = [&](Index v, std::vector<std::array<Label, 2>>& out) {
    out.clear();
    for (const FaceSides& f : before) {
      if (f.nodes[0] == v || f.nodes[1] == v || f.nodes[2] == v)
        out.push_back({f.inside, f.outside});
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
  std::vector<std::array<Label, 2>> pairs_a, pairs_b;
  for (const std::int64_t c : bad) {
    if (touched[c]) continue;
    const std::array<Index, 4> t = tet_of(c);
    CollapseCandidate best;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        if (i == j) continue;
        const Index a = t[i], b = t[j];  // b merges into a
        if (locked[a] || locked[b]) continue;
        if (!planes.node_planes.empty() && (planes.node_planes[b] & ~planes.node_planes[a]) != 0) {
          continue;
        }
        region.assign(incidence.begin(a), incidence.end(a));
        region.insert(region.end(), incidence.begin(b), incidence.end(b));
        std::sort(region.begin(), region.end());
        region.erase(std::unique(region.begin(), region.end()), region.end());
        bool ok = true;
        old_tets.clear();
        old_labels.clear();
        new_tets.clear();
        new_labels.clear();
        double old_worst = -2, old_largest = 2;
        for (const std::int64_t o : region) {
          ok = ok && !touched[o];
          const std::array<Index, 4> ot = tet_of(o);
          old_tets.push_back(ot);
          old_labels.push_back(mesh.labels[o]);
          const quality::TetKeys k = keys_of(mesh, ot);
          old_worst = std::max(old_worst, k.max_key);
          old_largest = std::min(old_largest, k.min_key);
          if (std::find(ot.begin(), ot.end(), a) != ot.end() &&
              std::find(ot.begin(), ot.end(), b) != ot.end()) {
            continue;  // collapses
          }
          std::array<Index, 4> nt = ot;
          std::replace(nt.begin(), nt.end(), b, a);
          new_tets.push_back(nt);
          new_labels.push_back(mesh.labels[o]);
        }
        if (!ok) continue;
        // Quality and orientation first (cheap), then the combinatorics.
        double worst = -2;
        for (const auto& nt : new_tets) {
          const quality::TetKeys k = keys_of(mesh, nt);
          if (!(k.volume6 > 0) || k.min_key < std::min(cap_key, old_largest)) {
            ok = false;
            break;
          }
          worst = std::max(worst, k.max_key);
        }
        if (!ok || !(worst < old_worst - 1e-12) || (best.from >= 0 && worst >= best.worst_key)) {
          continue;
        }
        std::vector<std::array<Index, 4>> sorted_tets = new_tets;
        for (auto& st : sorted_tets) std::sort(st.begin(), st.end());
        std::sort(sorted_tets.begin(), sorted_tets.end());
        if (std::adjacent_find(sorted_tets.begin(), sorted_tets.end()) != sorted_tets.end())
          continue;
        auto outer_before = [&](const std::array<Index, 3>& f) { return outside_of(f, a, b); };
        if (!region_interfaces(old_tets, old_labels, outer_before, before)) continue;
        pairs_at(a, pairs_a);
        pairs_at(b, pairs_b);
        if (!std::includes(pairs_a.begin(), pairs_a.end(), pairs_b.begin(), pairs_b.end()))
          continue;
        // b off the mesh's outer boundary (no pair with the outside, label 0): then the
        // region's outer faces all stay, and positive tets over them tile exactly the old
        // region. On the outer boundary a collapse would move the boundary, which no
        // local test can keep clear of another part of the mesh across a thin gap.
        if (!pairs_b.empty() && pairs_b.front()[0] == 0) continue;
        // Before, renamed: b -> a, triangles through both dropped.
        std::vector<FaceSides> renamed;
        for (FaceSides f : before) {
          const bool has_a = std::find(f.nodes.begin(), f.nodes.end(), a) != f.nodes.end();
          const bool has_b = std::find(f.nodes.begin(), f.nodes.end(), b) != f.nodes.end();
          if (has_a && has_b) continue;
          std::replace(f.nodes.begin(), f.nodes.end(), b, a);
          std::sort(f.nodes.begin(), f.nodes.end());
          renamed.push_back(f);
        }
        std::sort(renamed.begin(), renamed.end());
        auto outer_after = [&](const std::array<Index, 3>& f) { return outside_of(f, a, a); };
        if (!region_interfaces(new_tets, new_labels, outer_after, after)) continue;
        if (after.size() != renamed.size() ||
            !std::equal(
                after.begin(), after.end(), renamed.begin(), [](const auto& x, const auto& y) {
                  return x.nodes == y.nodes && x.inside == y.inside && x.outside == y.outside;
                })) {
          continue;
        }
        best = {worst, b, a};
      }
    }
    if (best.from < 0) continue;
    const Index a = best.into, b = best.from;
    region.assign(incidence.begin(a), incidence.end(a));
    region.insert(region.end(), incidence.begin(b), incidence.end(b));
    std::sort(region.begin(), region.end());
    region.erase(std::unique(region.begin(), region.end()), region.end());
    for (const std::int64_t o : region) {
      touched[o] = 1;
      Index* nodes = mesh.cell_nodes(o);
      for (int k = 0; k < 4; ++k) locked[nodes[k]] = frozen[nodes[k]] = 1;
      if (std::find(nodes, nodes + 4, a) != nodes + 4 &&
          std::find(nodes, nodes + 4, b) != nodes + 4) {
        removed.push_back(o);
      } else {
        std::replace(nodes, nodes + 4, b, a);
      }
    }
    ++collapses;
  }
  return collapses;
}

// Drops the points no cell uses (after collapses), renumbering the rest in order.
void remove_unused_points(mesh::Mesh& mesh) {
  std::vector<Index> new_id(static_cast<std::size_t>(mesh.num_points()), -1);
  for (const Index v : mesh.connectivity) new_id[v] = 0;
  Index next = 0;
  for (std::int64_t p = 0; p < mesh.num_points(); ++p) {
    if (new_id[p] < 0) continue;
    std::copy_n(mesh.points.begin() + 3 * p, 3, mesh.points.begin() + 3 * next);
    new_id[p] = next++;
  }
  mesh.points.resize(static_cast<std::size_t>(3 * next));
  for (Index& v : mesh.connectivity) v = new_id[v];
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
    // Collapses also drop points, so they need no per-node data either.
    const bool collapses =
        options.collapses && flips && mesh.point_data.empty() && mesh.node_sets.empty();
    std::vector<std::int64_t> removed;
    detail::BoundaryGraph g = detail::build_boundary_graph(mesh, incidence, planes);
    // Nodes of collapsed regions, whose roles, neighbours and triangles in g are stale:
    // they no longer move until g is rebuilt (4 s on a 20 M-tet mesh, so once at most).
    std::vector<char> frozen(static_cast<std::size_t>(n), 0);
    auto movable = [&](Index p) {
      if (g.non_tet[p] || frozen[p]) return false;
      return g.role[p] == NodeRole::kInterior || g.role[p] == NodeRole::kSurface ||
             g.role[p] == NodeRole::kCurve;
    };
    std::vector<std::int32_t> slot(static_cast<std::size_t>(n), -1);
    std::vector<Vec3> normal;
    // Where surface and curve nodes were before they first left their surface or curve.
    std::unordered_map<Index, Vec3> anchor_of;
    // Two rounds at most: when bad tets are left with frozen nodes after the first, g is
    // rebuilt, the nodes thawed, and the passes start again.
    for (int round = 0, pass = 0; round < 2; ++round, pass = 0) {
      if (round == 1) {
        bool stale = false;
        for (const std::int64_t c : scan.bad) {
          const Index* t = mesh.cell_nodes(c);
          for (int k = 0; k < 4; ++k) stale = stale || frozen[t[k]];
        }
        if (!stale) break;
        g = detail::build_boundary_graph(mesh, incidence, planes);
        std::fill(frozen.begin(), frozen.end(), 0);
      }
      for (; pass < options.max_passes && !scan.bad.empty(); ++pass) {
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
            cap /=
                3.0 * static_cast<double>(std::max<std::int64_t>(1, g.start[p + 1] - g.start[p]));
          }
          // Second attempt, when no move within the surface or curve helps: the node may
          // leave it, to within `leave_radius` of where it was before its first such move.
          bool leave = false;
          double leave_radius = 0;
          Vec3 anchor{x[0], x[1], x[2]};
          if (g.role[p] == NodeRole::kSurface || g.role[p] == NodeRole::kCurve) {
            for (std::int64_t e = g.start[p]; e < g.start[p + 1]; ++e) {
              const Vec3 d = sub(mesh.point(g.neighbours[e]), x);
              leave_radius += std::sqrt(dot(d, d));
            }
            leave_radius *= options.leave_surface / static_cast<double>(std::max<std::int64_t>(
                                                        1, g.start[p + 1] - g.start[p]));
            if (const auto it = anchor_of.find(p); it != anchor_of.end()) anchor = it->second;
          }
          auto constrain = [&](Vec3 s) {
            if (!leave) {
              if (g.role[p] == NodeRole::kSurface) s = project(s, unit, false);
              if (g.role[p] == NodeRole::kCurve) s = project(s, unit, true);
            }
            s = detail::constrain_to_border(g, p, s);
            const double len = std::sqrt(dot(s, s));
            if (!leave && cap > 0 && len > cap) {
              for (double& v : s) v *= cap / len;
            }
            if (leave) {
              // Clamp to the ball around the anchor (border planes: the anchor is in them).
              Vec3 r{x[0] + s[0] - anchor[0], x[1] + s[1] - anchor[1], x[2] + s[2] - anchor[2]};
              const double rl = std::sqrt(dot(r, r));
              if (rl > leave_radius) {
                for (int d = 0; d < 3; ++d) s[d] = anchor[d] + r[d] * leave_radius / rl - x[d];
              }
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

          const Vec3* best = nullptr;
          const int attempts = leave_radius > 0 ? 2 : 1;
          for (int attempt = 0; attempt < attempts && best == nullptr; ++attempt) {
            leave = attempt == 1;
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
          }
          if (best == nullptr) continue;  // only strict improvements are kept as best
          if (leave) {
            anchor_of.emplace(p, anchor);
            ++rep.off_surface_moves;
          }
          for (int d = 0; d < 3; ++d) x[d] += (*best)[d];
          ++moved;
          ++(g.role[p] == NodeRole::kInterior  ? rep.interior_moves
             : g.role[p] == NodeRole::kSurface ? rep.surface_moves
                                               : rep.curve_moves);
        }
        for (const Index p : work) slot[p] = -1;
        // Relocation never makes a tet bad, so the bad ones are among the last ones.
        scan.bad.erase(std::remove_if(scan.bad.begin(), scan.bad.end(),
                                      [&](std::int64_t c) {
                                        return detail::keys_with(mesh, c, -1, nullptr).max_key <=
                                               bound_key;
                                      }),
                       scan.bad.end());
        // Flips, then collapses, sharing one pass (cells changed in it are left alone by
        // the rest of it), one compaction and one rebuild of the incidence.
        std::int64_t changed = 0;
        if (flips) {
          std::vector<char> touched(static_cast<std::size_t>(mesh.num_cells()), 0);
          std::vector<char> locked(static_cast<std::size_t>(n), 0);
          const FlipPass f =
              flip_bad_tets(mesh, incidence, scan.bad, cap_key, removed, touched, locked);
          rep.flips_2_3 += f.two_three;
          rep.edge_removals += f.edge_removals;
          changed = f.two_three + f.edge_removals;
          if (collapses) {
            const std::int64_t merged = collapse_bad_edges(
                mesh, incidence, scan.bad, planes, cap_key, removed, touched, locked, frozen);
            rep.collapses += merged;
            changed += merged;
          }
          if (changed > 0) {
            remove_tets(mesh, removed);
            incidence = mesh::node_cells(mesh);
            scan = scan_tets(mesh, bound_key);
          }
        }
        if (moved == 0 && changed == 0) break;
      }
    }
    scan = scan_tets(mesh, bound_key);
    for (const std::int64_t c : scan.bad) {
      const Index* t = mesh.cell_nodes(c);
      if (!movable(t[0]) && !movable(t[1]) && !movable(t[2]) && !movable(t[3])) ++rep.bad_fixed;
    }
  }
  if (rep.collapses > 0) remove_unused_points(mesh);
  rep.bad_after = static_cast<std::int64_t>(scan.bad.size());
  rep.min_dihedral_after_deg =
      mesh.num_cells() > 0 ? quality::dihedral_deg_from_key(scan.worst_key) : 0;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace voxmesh::boundary
