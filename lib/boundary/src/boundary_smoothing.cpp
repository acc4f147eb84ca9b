#include "voxmesh/boundary/boundary_smoothing.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "boundary_graph.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::boundary {

Status BoundarySmoothingOptions::validate() const {
  auto bad = [](const std::string& what) {
    return Status::error(ErrorCode::kInvalidArgument, what);
  };
  if (iterations < 0 || iterations > 1000) {
    return bad("smoothing iterations must be in [0, 1000], got " + std::to_string(iterations));
  }
  if (!(lambda > 0 && lambda <= 1)) {
    return bad("smoothing lambda must be in (0, 1], got " + std::to_string(lambda));
  }
  if (!(pass_band > 0 && pass_band < 1)) {
    return bad("smoothing pass band must be in (0, 1), got " + std::to_string(pass_band));
  }
  if (!(min_dihedral_deg >= 0 && min_dihedral_deg < 60)) {
    return bad("smoothing dihedral bound must be in [0, 60) degrees, got " +
               std::to_string(min_dihedral_deg));
  }
  if (!(max_dihedral_deg > 90 && max_dihedral_deg <= 180)) {
    return bad("smoothing largest-angle bound must be in (90, 180] degrees, got " +
               std::to_string(max_dihedral_deg));
  }
  if (max_halvings < 0 || max_halvings > 20) {
    return bad("smoothing halvings must be in [0, 20], got " + std::to_string(max_halvings));
  }
  return Status::ok();
}

namespace {

using detail::dot;
using detail::Freedom;
using detail::NodeRole;
using detail::Vec3;

std::vector<LabelVolume> label_volumes(const mesh::Mesh& mesh) {
  std::vector<double> volume(static_cast<std::size_t>(kMaxLabel) + 1, 0.0);
  std::vector<char> present(volume.size(), 0);
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (mesh.cell_type(c) != mesh::CellType::kTetrahedron) continue;
    const Index* t = mesh.cell_nodes(c);
    present[mesh.labels[c]] = 1;
    volume[mesh.labels[c]] +=
        quality::tet_keys(mesh.point(t[0]), mesh.point(t[1]), mesh.point(t[2]), mesh.point(t[3]))
            .volume6 /
        6.0;
  }
  std::vector<LabelVolume> out;
  for (std::size_t l = 0; l < volume.size(); ++l) {
    if (present[l]) out.push_back({static_cast<Label>(l), volume[l], volume[l]});
  }
  return out;
}

}  // namespace

Result<BoundarySmoothingReport> smooth_boundary(mesh::Mesh& mesh,
                                                const BoundarySmoothingOptions& options,
                                                const BorderPlanes& planes) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VOXMESH_RETURN_IF_ERROR(detail::check_input(mesh, planes, "boundary smoothing"));
  const std::int64_t n = mesh.num_points();
  const auto t0 = std::chrono::steady_clock::now();
  BoundarySmoothingReport rep;
  rep.iterations = options.iterations;
  rep.lambda = options.lambda;
  rep.mu = options.mu();
  rep.volumes = label_volumes(mesh);
  if (options.iterations > 0) {
    const mesh::NodeCells incidence = mesh::node_cells(mesh);
    detail::BoundaryGraph g = detail::build_boundary_graph(mesh, incidence, planes);
    const std::vector<Freedom>& freedom = g.freedom;
    rep.border_nodes = g.border_nodes;

    std::vector<Index> movers;
    for (std::int64_t p = 0; p < n; ++p) {
      if (g.role[p] == NodeRole::kSurface) ++rep.surface_nodes;
      if (g.role[p] == NodeRole::kCurve) ++rep.curve_nodes;
      if (g.role[p] == NodeRole::kFixed) ++rep.fixed_nodes;
      if (g.role[p] == NodeRole::kSurface || g.role[p] == NodeRole::kCurve) {
        movers.push_back(static_cast<Index>(p));
      }
    }

    // The guard's floor per tet around a mover: the key of min(bound, its start angle).
    const double bound_key = detail::key_of_angle(options.min_dihedral_deg);
    std::vector<double> floor_key;
    // And of the largest angle: the key of max(cap, its start angle), a lower bound.
    const double cap_key = detail::key_of_angle(options.max_dihedral_deg);
    std::vector<double> ceiling_key(static_cast<std::size_t>(mesh.num_cells()), -1.0);
    std::vector<std::int64_t> watched;  // the tets around movers, ascending
    {
      std::vector<char> mark(static_cast<std::size_t>(mesh.num_cells()), 0);
      for (const Index p : movers) {
        for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) mark[*c] = 1;
      }
      for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
        if (mark[c]) watched.push_back(c);
      }
    }
    floor_key.assign(static_cast<std::size_t>(mesh.num_cells()), 1.0);
    double worst_before = -2;  // the largest key: the smallest angle
    for (const std::int64_t c : watched) {
      const quality::TetKeys k = detail::keys_with(mesh, c, -1, nullptr);
      worst_before = std::max(worst_before, k.max_key);
      floor_key[c] = std::max(bound_key, k.max_key);
      ceiling_key[c] = std::min(cap_key, k.min_key);
    }
    rep.min_dihedral_before_deg =
        watched.empty() ? 0 : quality::dihedral_deg_from_key(worst_before);

    // Schedule: movers in id order (slice order for voxel meshes, so neighbours are
    // near in memory) cut into chunks of consecutive ids; the even chunks are moved in
    // parallel, then the odd ones, each chunk sequentially. Valid when no tet holds
    // movers of two chunks of the same parity, i.e. no tet spans a whole chunk: checked,
    // with fewer (longer) chunks until it holds (two chunks always do). So the guard of a
    // node reads no position another thread writes, and the result is the same for every
    // thread count. (Greedy colouring needs ~30-60 colours here and a sweep of the whole
    // surface per colour: measured 2x slower on the 2 mm sphere phantom, the guard being
    // bound by memory access.)
    std::vector<std::vector<Index>> chunks;
    {
      std::vector<std::int32_t> chunk_of(static_cast<std::size_t>(n), -1);
      std::int64_t count = std::max<std::int64_t>(
          2, std::min<std::int64_t>(256, static_cast<std::int64_t>(movers.size()) / 2000));
      for (;; count = std::max<std::int64_t>(2, count / 2)) {
        const std::int64_t m = static_cast<std::int64_t>(movers.size());
        for (std::int64_t i = 0; i < m; ++i)
          chunk_of[movers[i]] = static_cast<std::int32_t>(i * count / m);
        bool valid = true;
        for (std::size_t w = 0; w < watched.size() && valid && count > 2; ++w) {
          const Index* t = mesh.cell_nodes(watched[w]);
          std::int32_t lo = std::numeric_limits<std::int32_t>::max(), hi = -1;
          for (int k = 0; k < 4; ++k) {
            const std::int32_t ck = chunk_of[t[k]];
            if (ck < 0) continue;
            lo = std::min(lo, ck);
            hi = std::max(hi, ck);
          }
          valid = hi < 0 || hi - lo < 2;
        }
        if (valid) break;
      }
      chunks.resize(static_cast<std::size_t>(count));
      for (const Index p : movers) chunks[chunk_of[p]].push_back(p);
    }
    std::vector<std::int32_t> mover_index(static_cast<std::size_t>(n), -1);
    for (std::size_t i = 0; i < movers.size(); ++i) {
      mover_index[movers[i]] = static_cast<std::int32_t>(i);
    }

    const std::vector<double> start_points = mesh.points;
    std::vector<Vec3> step(movers.size()), normal(movers.size());
    // Per mover and step: 0 taken whole, 1 shortened, 2 refused; and the fraction of its
    // lambda step a mover took, which caps its mu step: where the guard refuses the
    // shrinking step (a convex surface pulled in flattens its tets), an inflating step
    // taken whole would push the node out further every iteration.
    std::vector<std::uint8_t> outcome(movers.size(), 0);
    std::vector<float> lambda_taken(movers.size(), 1.0f);
    for (int it = 0; it < options.iterations; ++it) {
      for (const double factor : {options.lambda, rep.mu}) {
        const bool shrinking = factor > 0;
        // Surface normals at the start of the step.
        detail::surface_normals(mesh, g, mover_index, normal);
        // Jacobi: every displacement from the positions at the start of the step. Only the
        // umbrella's component across the surface (along a curve's normal plane) is kept:
        // the tangential part would only slide nodes along the surface, towards the
        // denser side of an irregular triangulation, and drift features with it.
        tbb::parallel_for(std::size_t{0}, movers.size(), [&](std::size_t i) {
          const Index p = movers[i];
          const double* x = mesh.point(p);
          Vec3 mean{0, 0, 0};
          const std::int64_t deg = g.start[p + 1] - g.start[p];
          for (std::int64_t e = g.start[p]; e < g.start[p + 1]; ++e) {
            const double* y = mesh.point(g.neighbours[e]);
            for (int d = 0; d < 3; ++d) mean[d] += y[d];
          }
          Vec3 s;
          for (int d = 0; d < 3; ++d) s[d] = factor * (mean[d] / static_cast<double>(deg) - x[d]);
          if (g.role[p] == NodeRole::kSurface) {
            const double len2 = dot(normal[i], normal[i]);
            const double along = len2 > 0 ? dot(s, normal[i]) / len2 : 0.0;
            for (int d = 0; d < 3; ++d) s[d] = along * normal[i][d];
          } else {  // a curve: remove the component along its tangent
            const double* y0 = mesh.point(g.neighbours[g.start[p]]);
            const double* y1 = mesh.point(g.neighbours[g.start[p] + 1]);
            const Vec3 t{y1[0] - y0[0], y1[1] - y0[1], y1[2] - y0[2]};
            const double len2 = dot(t, t);
            const double along = len2 > 0 ? dot(s, t) / len2 : 0.0;
            for (int d = 0; d < 3; ++d) s[d] -= along * t[d];
          }
          step[i] = detail::constrain_to_border(g, p, s);
        });
        // Volume: the area-weighted mean of the normal steps over each surface is removed
        // from its nodes' steps, so that no surface moves as a whole (to first order no
        // label gains or loses volume). Uniform umbrellas on the irregular triangulations
        // of cut tets are biased: measured on the 2 mm sphere phantom, 20 iterations
        // without this thinned its one-voxel CSF by 2.5 %.
        {
          std::vector<double> shift_sum(static_cast<std::size_t>(g.num_pairs), 0.0);
          std::vector<double> area_sum(static_cast<std::size_t>(g.num_pairs), 0.0);
          for (std::size_t i = 0; i < movers.size(); ++i) {
            const std::int32_t pr = g.pair[movers[i]];
            const double len = std::sqrt(dot(normal[i], normal[i]));
            if (pr < 0 || len == 0 || freedom[movers[i]] != Freedom::kFree) continue;
            shift_sum[pr] += dot(step[i], normal[i]);  // |normal| x (step . unit normal)
            area_sum[pr] += len;
          }
          for (std::size_t i = 0; i < movers.size(); ++i) {
            const std::int32_t pr = g.pair[movers[i]];
            const double len = std::sqrt(dot(normal[i], normal[i]));
            if (pr < 0 || len == 0 || area_sum[pr] == 0 || freedom[movers[i]] != Freedom::kFree) {
              continue;
            }
            const double mean_shift = shift_sum[pr] / area_sum[pr];
            for (int d = 0; d < 3; ++d) step[i][d] -= mean_shift * normal[i][d] / len;
          }
        }
        // Applied chunk by chunk (even, then odd) under the guard, each node against the
        // current positions.
        for (const std::size_t parity : {std::size_t{0}, std::size_t{1}}) {
          tbb::parallel_for(std::size_t{0}, (chunks.size() + 1 - parity) / 2, [&](std::size_t ci) {
            for (const Index p : chunks[2 * ci + parity]) {
              const std::int32_t i = mover_index[p];
              double* x = mesh.points.data() + 3 * static_cast<std::int64_t>(p);
              double scale = shrinking ? 1.0 : static_cast<double>(lambda_taken[i]);
              outcome[i] = 2;
              if (shrinking) lambda_taken[i] = 0.0f;
              for (int h = 0; h <= options.max_halvings && scale > 0; ++h, scale *= 0.5) {
                const double at[3] = {x[0] + scale * step[i][0], x[1] + scale * step[i][1],
                                      x[2] + scale * step[i][2]};
                bool ok = true;
                for (const Index* c = incidence.begin(p); c != incidence.end(p) && ok; ++c) {
                  const quality::TetKeys k = detail::keys_with(mesh, *c, p, at);
                  ok = k.volume6 > 0 && k.max_key <= floor_key[*c] && k.min_key >= ceiling_key[*c];
                }
                if (ok) {
                  for (int d = 0; d < 3; ++d) x[d] = at[d];
                  outcome[i] = h == 0 ? 0 : 1;
                  if (shrinking) lambda_taken[i] = static_cast<float>(scale);
                  break;
                }
              }
            }
          });
        }
        for (const std::uint8_t o : outcome) {
          ++(o == 0 ? rep.moves : o == 1 ? rep.shortened_moves : rep.refused_moves);
        }
      }
    }

    double sum = 0;
    for (const Index p : movers) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d) {
        const double e = mesh.points[3 * p + d] - start_points[3 * p + d];
        d2 += e * e;
      }
      sum += std::sqrt(d2);
      rep.max_displacement_mm = std::max(rep.max_displacement_mm, std::sqrt(d2));
    }
    if (!movers.empty()) rep.mean_displacement_mm = sum / static_cast<double>(movers.size());
    double worst_after = -2;
    for (const std::int64_t c : watched) {
      worst_after = std::max(worst_after, detail::keys_with(mesh, c, -1, nullptr).max_key);
    }
    rep.min_dihedral_after_deg = watched.empty() ? 0 : quality::dihedral_deg_from_key(worst_after);
  }
  const std::vector<LabelVolume> after = label_volumes(mesh);
  for (std::size_t i = 0; i < rep.volumes.size() && i < after.size(); ++i) {
    rep.volumes[i].after_mm3 = after[i].after_mm3;
    const double before = rep.volumes[i].before_mm3;
    if (before > 0) {
      rep.max_volume_change =
          std::max(rep.max_volume_change, std::abs(after[i].after_mm3 - before) / before);
    }
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace voxmesh::boundary
