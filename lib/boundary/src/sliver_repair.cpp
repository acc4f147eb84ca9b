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
    const mesh::NodeCells incidence = mesh::node_cells(mesh);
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
      scan = scan_tets(mesh, bound_key);
      if (moved == 0) break;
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
