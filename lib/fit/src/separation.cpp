#include "voxmesh/fit/separation.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <set>
#include <string>

#include "score_geometry.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::fit {

namespace {

using score_detail::Vec3;

Status bad_options(const std::string& m) {
  return Status::error(ErrorCode::kInvalidArgument, "separation options: " + m);
}

Vec3 node_at(const mesh::Mesh& mesh, Index p) { return Eigen::Map<const Vec3>(mesh.point(p)); }

// One structure's geometry at the start of a round: point location in its cells and
// distances to its boundary triangles (with the nodes of each triangle's face). Both read
// the node positions of that moment (the locator reads the mesh when queried: queries end
// before any node moves).
struct StructureGeometry {
  std::unique_ptr<score_detail::CellLocator> inside;
  std::unique_ptr<score_detail::TriangleDistance> surface;
  std::vector<std::array<Index, 4>> faces;  // per triangle of `surface`
};

// A node of one structure inside another: how deep, the nearest point of the other's
// boundary and the triangle it lies on.
struct Hit {
  double depth = 0;  // 0: not inside (or not deeper than the tolerance)
  Vec3 nearest = Vec3::Zero();
  std::int32_t triangle = -1;
};

// The nodes of structure i inside structure j.
std::vector<Hit> find_inside(const mesh::Mesh& mesh, const std::vector<Index>& nodes,
                             const StructureGeometry& j, const SeparationOptions& o) {
  std::vector<Hit> out(nodes.size());
  if (!j.inside) return out;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 256), [&](const auto& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const Vec3 p = node_at(mesh, nodes[k]);
      if (!p.allFinite() || !j.inside->contains(p)) continue;  // contains checks its box first
      Hit h;
      h.depth = j.surface->closest(p, &h.nearest, &h.triangle);
      if (h.depth > o.tolerance_mm) out[k] = h;
    }
  });
  return out;
}

}  // namespace

Status SeparationOptions::validate() const {
  if (!(std::isfinite(clearance_mm) && clearance_mm >= 0)) {
    return bad_options("clearance must be finite and >= 0 mm");
  }
  if (!(std::isfinite(tolerance_mm) && tolerance_mm > 0)) {
    return bad_options("tolerance must be finite and positive");
  }
  if (!(std::isfinite(max_depth_mm) && max_depth_mm > tolerance_mm)) {
    return bad_options("max depth must be finite and larger than the tolerance");
  }
  if (!(floor_scaled_jacobian >= 0 && floor_scaled_jacobian <= 1)) {
    return bad_options("floor scaled Jacobian must be in [0, 1]");
  }
  if (max_rounds < 1) return bad_options("max rounds must be >= 1");
  if (carry_rings < 0) return bad_options("carry rings must be >= 0");
  return Status::ok();
}

nlohmann::json SeparationStructure::to_json() const {
  return {{"label", label},
          {"moved_nodes", moved_nodes},
          {"blocked_nodes", blocked_nodes},
          {"too_deep_nodes", too_deep_nodes},
          {"max_move_mm", max_move_mm}};
}

nlohmann::json SeparationReport::to_json() const {
  nlohmann::json s = nlohmann::json::array();
  for (const auto& x : structures) s.push_back(x.to_json());
  return {{"rounds", rounds},
          {"inside_before", inside_before},
          {"inside_after", inside_after},
          {"max_depth_before_mm", max_depth_before_mm},
          {"max_depth_after_mm", max_depth_after_mm},
          {"structures", s},
          {"seconds", seconds}};
}

Result<SeparationReport> separate_structures(mesh::Mesh* mesh, const std::vector<Label>& labels,
                                             const SeparationOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (mesh == nullptr) return Status::error(ErrorCode::kInvalidArgument, "separation: no mesh");
  if (Status s = options.validate(); !s) return s;
  if (labels.size() < 2) {
    return Status::error(ErrorCode::kInvalidArgument, "separation: needs two structures or more");
  }
  if (std::set<Label>(labels.begin(), labels.end()).size() != labels.size()) {
    return Status::error(ErrorCode::kInvalidArgument, "separation: a label is given twice");
  }
  if (Status s = mesh->check_invariants(); !s) return s;

  const int n = static_cast<int>(labels.size());
  const std::int64_t np = mesh->num_points();
  std::vector<std::vector<std::int64_t>> cells(n);
  std::vector<std::vector<Index>> nodes(n);
  std::vector<int> owner(static_cast<std::size_t>(np), -1);
  for (int i = 0; i < n; ++i) {
    cells[i] = score_detail::cells_of_label(*mesh, labels[i]);
    for (const std::int64_t c : cells[i]) {
      const Index* v = mesh->cell_nodes(c);
      for (int k = 0; k < mesh->cell_size(c); ++k) {
        if (owner[v[k]] >= 0 && owner[v[k]] != i) {
          return Status::error(ErrorCode::kInvalidArgument,
                               "separation: labels " + std::to_string(labels[owner[v[k]]]) +
                                   " and " + std::to_string(labels[i]) +
                                   " share a node (they must be separate bodies)");
        }
        if (owner[v[k]] < 0) nodes[i].push_back(v[k]);
        owner[v[k]] = i;
      }
    }
  }
  const mesh::NodeCells inc = mesh::node_cells(*mesh);
  const std::vector<double> start = mesh->points;

  const auto build_geometry = [&]() {
    std::vector<StructureGeometry> g(n);
    tbb::parallel_for(0, n, [&](int i) {
      if (cells[i].empty()) return;
      g[i].inside = std::make_unique<score_detail::CellLocator>(*mesh, cells[i]);
      g[i].surface = std::make_unique<score_detail::TriangleDistance>(
          score_detail::boundary_triangles(*mesh, cells[i], nullptr, &g[i].faces));
    });
    return g;
  };
  // A cell acceptable: not inverted, scaled Jacobian >= min(its value before, floor).
  std::vector<double> floor_of(static_cast<std::size_t>(mesh->num_cells()), 0.0);
  const auto acceptable_cell = [&](Index c) {
    const score_detail::CellQuality q = score_detail::cell_quality(*mesh, c);
    if (q.kind == 0) return true;
    return !q.inverted && !(std::isfinite(q.sj) && q.sj < floor_of[c]);
  };

  SeparationReport report;
  std::vector<char> moved(static_cast<std::size_t>(np), 0);
  // Per node, at the last measurement: deepest inside another structure (0: not inside).
  std::vector<double> depth(static_cast<std::size_t>(np), 0.0);
  // Per node, the displacement wanted this round (the largest request).
  std::vector<Vec3> want(static_cast<std::size_t>(np), Vec3::Zero());
  for (int round = 0;; ++round) {
    const std::vector<StructureGeometry> geometry = build_geometry();
    std::fill(depth.begin(), depth.end(), 0.0);
    std::vector<Index> movers;
    const auto request = [&](Index v, const Vec3& d) {
      if (d.squaredNorm() <= want[v].squaredNorm()) return;
      if (want[v].squaredNorm() == 0) movers.push_back(v);
      want[v] = d;
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (i == j) continue;
        const std::vector<Hit> hits = find_inside(*mesh, nodes[i], geometry[j], options);
        for (std::size_t k = 0; k < hits.size(); ++k) {
          const Hit& h = hits[k];
          if (h.depth <= 0) continue;
          const Index p = nodes[i][k];
          depth[p] = std::max(depth[p], h.depth);
          if (h.depth > options.max_depth_mm) continue;
          const Vec3 x = node_at(*mesh, p);
          const Vec3 out = (h.nearest - x) / h.depth;  // unit, out of j
          if (i > j) {
            // i gives way: its node onto j's surface, the clearance beyond.
            request(p, h.nearest - x + options.clearance_mm * out);
          } else {
            // j gives way: the face of j above the node past it, by the clearance.
            const Vec3 d = x - h.nearest - options.clearance_mm * out;
            for (const Index v : geometry[j].faces[h.triangle]) {
              if (v >= 0) request(v, d);
            }
          }
        }
      }
    }
    // The nodes around the wanted ones follow, half as far per ring of cells (a smooth
    // bump instead of single nodes: the cells between them keep their shape).
    std::vector<Index> ring = movers;
    for (int r = 0; r < options.carry_rings && !ring.empty(); ++r) {
      std::vector<std::pair<Index, Vec3>> next;
      for (const Index v : ring) {
        for (const Index* c = inc.begin(v); c != inc.end(v); ++c) {
          const Index* w = mesh->cell_nodes(*c);
          for (int e = 0; e < mesh->cell_size(*c); ++e) {
            if (owner[w[e]] == owner[v]) next.emplace_back(w[e], 0.5 * want[v]);
          }
        }
      }
      const std::size_t before = movers.size();
      for (const auto& [u, d] : next) request(u, d);
      ring.assign(movers.begin() + static_cast<std::ptrdiff_t>(before), movers.end());
    }
    std::int64_t count = 0;
    double deepest = 0;
    for (std::int64_t p = 0; p < np; ++p) {
      count += depth[p] > 0 ? 1 : 0;
      deepest = std::max(deepest, depth[p]);
    }
    if (round == 0) {
      report.inside_before = count;
      report.max_depth_before_mm = deepest;
    }
    report.inside_after = count;
    report.max_depth_after_mm = deepest;
    if (count == 0 || round == options.max_rounds || movers.empty()) {
      for (const Index v : movers) want[v] = Vec3::Zero();
      break;
    }

    // The floors of the cells around the nodes to move, at the round's start.
    std::sort(movers.begin(), movers.end());
    for (const Index v : movers) {
      for (const Index* c = inc.begin(v); c != inc.end(v); ++c) {
        floor_of[*c] =
            std::min(score_detail::cell_quality(*mesh, *c).sj, options.floor_scaled_jacobian);
      }
    }
    // All moves at once (neighbouring nodes of one interface move alike, so the cells
    // between them keep their shape; one node at a time would shear them against the
    // floors), then the step of every moved node of a failing cell halved, down to 1/8,
    // then none, until every cell around a moved node passes (at worst all back).
    std::vector<Vec3> from(movers.size()), to(movers.size());
    std::vector<double> step(movers.size(), 1.0);
    std::vector<std::int64_t> mover_of_node(static_cast<std::size_t>(np), -1);
    for (std::size_t m = 0; m < movers.size(); ++m) {
      mover_of_node[movers[m]] = static_cast<std::int64_t>(m);
      from[m] = node_at(*mesh, movers[m]);
      to[m] = from[m] + want[movers[m]];
      want[movers[m]] = Vec3::Zero();
    }
    const auto place = [&](std::size_t m) {
      Eigen::Map<Vec3>(mesh->points.data() + 3 * static_cast<std::size_t>(movers[m])) =
          from[m] + step[m] * (to[m] - from[m]);
    };
    std::vector<Index> check;
    for (std::size_t m = 0; m < movers.size(); ++m) {
      place(m);
      check.insert(check.end(), inc.begin(movers[m]), inc.end(movers[m]));
    }
    while (!check.empty()) {
      std::sort(check.begin(), check.end());
      check.erase(std::unique(check.begin(), check.end()), check.end());
      std::vector<char> fails(check.size(), 0);
      tbb::parallel_for(std::size_t{0}, check.size(),
                        [&](std::size_t k) { fails[k] = acceptable_cell(check[k]) ? 0 : 1; });
      std::vector<std::size_t> changed;
      for (std::size_t k = 0; k < check.size(); ++k) {
        if (!fails[k]) continue;
        const Index* v = mesh->cell_nodes(check[k]);
        for (int e = 0; e < mesh->cell_size(check[k]); ++e) {
          const std::int64_t m = mover_of_node[v[e]];
          if (m < 0 || step[m] == 0) continue;
          step[m] = step[m] > 0.125 ? 0.5 * step[m] : 0.0;
          changed.push_back(static_cast<std::size_t>(m));
        }
      }
      std::sort(changed.begin(), changed.end());
      changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
      check.clear();
      for (const std::size_t m : changed) {
        place(m);
        check.insert(check.end(), inc.begin(movers[m]), inc.end(movers[m]));
      }
    }
    std::int64_t steps = 0;
    for (std::size_t m = 0; m < movers.size(); ++m) {
      if (step[m] == 0) continue;
      moved[movers[m]] = 1;
      ++steps;
    }
    report.rounds = round + 1;
    if (steps == 0) break;
  }

  for (int i = 0; i < n; ++i) {
    SeparationStructure s;
    s.label = labels[i];
    for (const Index p : nodes[i]) {
      if (moved[p]) {
        ++s.moved_nodes;
        const Vec3 d = node_at(*mesh, p) - Eigen::Map<const Vec3>(start.data() + 3 * p);
        s.max_move_mm = std::max(s.max_move_mm, d.norm());
      }
      if (depth[p] > 0) {
        ++s.blocked_nodes;
        s.too_deep_nodes += depth[p] > options.max_depth_mm ? 1 : 0;
      }
    }
    report.structures.push_back(s);
  }
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace voxmesh::fit
