#include "voxmesh/boundary/boundary_smoothing.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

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
  if (max_halvings < 0 || max_halvings > 20) {
    return bad("smoothing halvings must be in [0, 20], got " + std::to_string(max_halvings));
  }
  return Status::ok();
}

namespace {

using Vec3 = std::array<double, 3>;

enum class Role : std::uint8_t { kInterior, kSurface, kCurve, kFixed };

// Distinct pair ids seen at a node; more than kMaxPairs makes it fixed whatever they are.
constexpr int kMaxPairs = 4;
struct PairsAtNode {
  std::int32_t id[kMaxPairs];
  std::int8_t count = 0;  // kMaxPairs + 1: overflow
  void add(std::int32_t pair) {
    for (int i = 0; i < std::min<int>(count, kMaxPairs); ++i) {
      if (id[i] == pair) return;
    }
    if (count < kMaxPairs) {
      id[count++] = pair;
    } else {
      count = kMaxPairs + 1;
    }
  }
};

struct EdgeOfPair {
  Index a, b;  // a < b
  std::int32_t pair;
  bool operator<(const EdgeOfPair& o) const {
    return a != o.a ? a < o.a : b != o.b ? b < o.b : pair < o.pair;
  }
  bool operator==(const EdgeOfPair& o) const { return a == o.a && b == o.b && pair == o.pair; }
};

// The smoothing graph: per node its role and the neighbours its umbrella averages.
struct SmoothingGraph {
  std::vector<Role> role;
  std::vector<std::int64_t> start;  // CSR over the neighbours
  std::vector<Index> neighbours;
  // The boundary and interface triangles, each wound so that its normal points from the
  // smaller label of its pair to the larger (the outside counting as label 0): summed
  // around a surface node they give its normal.
  std::vector<std::array<Index, 3>> triangles;
  std::vector<std::int32_t> pair;  // #points: a surface node's pair id, else -1
  std::int32_t num_pairs = 0;
};

SmoothingGraph build_graph(const mesh::Mesh& mesh, const mesh::NodeCells& incidence) {
  const std::int64_t n = mesh.num_points();
  const mesh::FaceTable table =
      mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundaryAndInterface);
  std::map<std::array<Label, 2>, std::int32_t> pair_ids;
  std::vector<std::array<Label, 2>> pairs;
  std::vector<PairsAtNode> node_pairs(static_cast<std::size_t>(n));
  std::vector<EdgeOfPair> edges;
  edges.reserve(table.faces.size() * 3);
  std::vector<std::array<Index, 3>> triangles;
  triangles.reserve(table.faces.size());
  for (const mesh::Face& face : table.faces) {
    const Label a = mesh.labels[face.cell[0]];
    const Label b = face.boundary() ? Label{0} : mesh.labels[face.cell[1]];
    const std::array<Label, 2> pair =
        a < b ? std::array<Label, 2>{a, b} : std::array<Label, 2>{b, a};
    auto [it, inserted] = pair_ids.emplace(pair, static_cast<std::int32_t>(pairs.size()));
    if (inserted) pairs.push_back(pair);
    const std::int32_t id = it->second;
    // face_nodes winds outward from cell[0]: from a towards b when a is the smaller.
    const auto nodes = mesh::face_nodes(mesh, face, a < b ? 0 : 1);
    const int k = nodes[3] < 0 ? 3 : 4;
    if (k == 3) triangles.push_back({nodes[0], nodes[1], nodes[2]});
    for (int i = 0; i < k; ++i) {
      node_pairs[nodes[i]].add(id);
      const Index u = nodes[i], v = nodes[(i + 1) % k];
      edges.push_back({std::min(u, v), std::max(u, v), id});
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  SmoothingGraph g;
  g.role.assign(static_cast<std::size_t>(n), Role::kInterior);
  g.pair.assign(static_cast<std::size_t>(n), -1);
  g.num_pairs = static_cast<std::int32_t>(pairs.size());
  // Nodes of cells other than tets stay fixed (the guard measures tets only).
  std::vector<char> non_tet(static_cast<std::size_t>(n), 0);
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (mesh.cell_type(c) == mesh::CellType::kTetrahedron) continue;
    const Index* nodes = mesh.cell_nodes(c);
    for (int i = 0; i < mesh.cell_size(c); ++i) non_tet[nodes[i]] = 1;
  }
  for (std::int64_t p = 0; p < n; ++p) {
    const PairsAtNode& np = node_pairs[p];
    if (np.count == 0) continue;
    g.role[p] = Role::kFixed;
    if (non_tet[p]) continue;
    if (np.count == 1) {
      g.role[p] = Role::kSurface;
      g.pair[p] = np.id[0];
    } else if (np.count == 3) {
      Label materials[6];
      int distinct = 0;
      for (int i = 0; i < 3; ++i) {
        for (const Label l : pairs[np.id[i]]) {
          if (std::find(materials, materials + distinct, l) == materials + distinct) {
            materials[distinct++] = l;
          }
        }
      }
      if (distinct == 3) g.role[p] = Role::kCurve;  // else a corner of four materials
    }
  }

  // Neighbours: a surface node's are its boundary-face edges (all of its one pair); a
  // curve node's are along edges of three or more pairs, and there must be two.
  std::vector<std::vector<Index>> adjacent(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].a == edges[i].a && edges[j].b == edges[i].b) ++j;
    const bool curve_edge = j - i >= 3;
    for (const Index p : {edges[i].a, edges[i].b}) {
      const Index q = p == edges[i].a ? edges[i].b : edges[i].a;
      if (g.role[p] == Role::kSurface || (g.role[p] == Role::kCurve && curve_edge)) {
        adjacent[p].push_back(q);
      }
    }
    i = j;
  }
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (std::int64_t p = 0; p < n; ++p) {
    if (g.role[p] == Role::kCurve && adjacent[p].size() != 2) g.role[p] = Role::kFixed;
    if (g.role[p] != Role::kSurface && g.role[p] != Role::kCurve) adjacent[p].clear();
    g.start[p + 1] = g.start[p] + static_cast<std::int64_t>(adjacent[p].size());
  }
  g.neighbours.reserve(static_cast<std::size_t>(g.start[n]));
  for (auto& list : adjacent) g.neighbours.insert(g.neighbours.end(), list.begin(), list.end());
  g.triangles = std::move(triangles);
  return g;
}

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// The key (quality/metrics.h) of a dihedral angle: decreasing in the angle.
double key_of_angle(double deg) {
  const double c = std::cos(deg * 3.14159265358979323846 / 180.0);
  return c >= 0 ? c * c : -c * c;
}

// The smallest-dihedral key and 6x volume of tet c with node `moved` at `at`.
quality::TetKeys keys_with(const mesh::Mesh& mesh, std::int64_t c, Index moved, const double* at) {
  const Index* t = mesh.cell_nodes(c);
  const double* p[4];
  for (int i = 0; i < 4; ++i) p[i] = t[i] == moved ? at : mesh.point(t[i]);
  return quality::tet_keys(p[0], p[1], p[2], p[3]);
}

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
  if (mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "boundary smoothing needs a volume mesh (3-D cells)");
  }
  const std::int64_t n = mesh.num_points();
  if (!planes.node_planes.empty() && static_cast<std::int64_t>(planes.node_planes.size()) != n) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "border planes: " + std::to_string(planes.node_planes.size()) +
                             " node masks for " + std::to_string(n) + " points");
  }
  const auto t0 = std::chrono::steady_clock::now();
  BoundarySmoothingReport rep;
  rep.iterations = options.iterations;
  rep.lambda = options.lambda;
  rep.mu = options.mu();
  rep.volumes = label_volumes(mesh);
  if (options.iterations > 0) {
    const mesh::NodeCells incidence = mesh::node_cells(mesh);
    SmoothingGraph g = build_graph(mesh, incidence);

    // Border planes: the direction a node may move in (kPlane: remove the normal, kLine:
    // keep only the component along the edge of two planes).
    enum class Freedom : std::uint8_t { kFree, kPlane, kLine };
    std::vector<Freedom> freedom(static_cast<std::size_t>(n), Freedom::kFree);
    std::vector<Vec3> direction(static_cast<std::size_t>(n), Vec3{0, 0, 0});
    for (std::int64_t p = 0; p < n && !planes.node_planes.empty(); ++p) {
      const std::uint8_t bits = planes.node_planes[p];
      if (bits == 0 || (g.role[p] != Role::kSurface && g.role[p] != Role::kCurve)) continue;
      int axes[3], count = 0;
      for (int a = 0; a < 3; ++a) {
        if (bits & (3u << (2 * a))) axes[count++] = a;
      }
      if (g.role[p] == Role::kCurve || count == 3) {
        g.role[p] = Role::kFixed;
      } else if (count == 1) {
        freedom[p] = Freedom::kPlane;
        direction[p] = planes.axis_normal[axes[0]];
        ++rep.border_nodes;
      } else {
        Vec3 t = cross(planes.axis_normal[axes[0]], planes.axis_normal[axes[1]]);
        const double len = std::sqrt(dot(t, t));
        if (len < 1e-12) {
          g.role[p] = Role::kFixed;
          continue;
        }
        for (double& v : t) v /= len;
        freedom[p] = Freedom::kLine;
        direction[p] = t;
        ++rep.border_nodes;
      }
    }

    std::vector<Index> movers;
    for (std::int64_t p = 0; p < n; ++p) {
      if (g.role[p] == Role::kSurface) ++rep.surface_nodes;
      if (g.role[p] == Role::kCurve) ++rep.curve_nodes;
      if (g.role[p] == Role::kFixed) ++rep.fixed_nodes;
      if (g.role[p] == Role::kSurface || g.role[p] == Role::kCurve) {
        movers.push_back(static_cast<Index>(p));
      }
    }

    // The guard's floor per tet around a mover: the key of min(bound, its start angle).
    const double bound_key = key_of_angle(options.min_dihedral_deg);
    std::vector<double> floor_key;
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
      const quality::TetKeys k = keys_with(mesh, c, -1, nullptr);
      worst_before = std::max(worst_before, k.max_key);
      floor_key[c] = std::max(bound_key, k.max_key);
    }
    rep.min_dihedral_before_deg =
        watched.empty() ? 0 : quality::dihedral_deg_from_key(worst_before);

    // Colours: movers of one colour share no tet, so the guard of each reads no position
    // another of its colour writes, and a colour is moved in parallel with the same
    // result for every thread count. Greedy, in id order.
    std::vector<std::int32_t> colour(static_cast<std::size_t>(n), -1);
    std::vector<std::vector<Index>> by_colour;
    {
      std::vector<char> taken_colour;
      for (const Index p : movers) {
        taken_colour.assign(by_colour.size() + 1, 0);
        for (const Index* c = incidence.begin(p); c != incidence.end(p); ++c) {
          const Index* t = mesh.cell_nodes(*c);
          for (int k = 0; k < 4; ++k) {
            if (colour[t[k]] >= 0) taken_colour[colour[t[k]]] = 1;
          }
        }
        const auto free_colour = static_cast<std::int32_t>(
            std::find(taken_colour.begin(), taken_colour.end(), 0) - taken_colour.begin());
        if (free_colour == static_cast<std::int32_t>(by_colour.size())) by_colour.emplace_back();
        colour[p] = free_colour;
        by_colour[free_colour].push_back(p);
      }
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
        // Surface normals at the start of the step (area-weighted triangle normals).
        std::fill(normal.begin(), normal.end(), Vec3{0, 0, 0});
        for (const auto& tri : g.triangles) {
          const double *a = mesh.point(tri[0]), *b = mesh.point(tri[1]), *c = mesh.point(tri[2]);
          const Vec3 nt = cross({b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                                {c[0] - a[0], c[1] - a[1], c[2] - a[2]});
          for (const Index v : tri) {
            const std::int32_t m = mover_index[v];
            if (m < 0) continue;
            for (int d = 0; d < 3; ++d) normal[m][d] += nt[d];
          }
        }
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
          if (g.role[p] == Role::kSurface) {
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
          if (freedom[p] == Freedom::kPlane) {
            const double along = dot(s, direction[p]);
            for (int d = 0; d < 3; ++d) s[d] -= along * direction[p][d];
          } else if (freedom[p] == Freedom::kLine) {
            const double along = dot(s, direction[p]);
            for (int d = 0; d < 3; ++d) s[d] = along * direction[p][d];
          }
          step[i] = s;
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
        // Applied colour by colour under the guard, each against the current positions.
        for (const std::vector<Index>& group : by_colour) {
          tbb::parallel_for(std::size_t{0}, group.size(), [&](std::size_t gi) {
            const Index p = group[gi];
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
                const quality::TetKeys k = keys_with(mesh, *c, p, at);
                ok = k.volume6 > 0 && k.max_key <= floor_key[*c];
              }
              if (ok) {
                for (int d = 0; d < 3; ++d) x[d] = at[d];
                outcome[i] = h == 0 ? 0 : 1;
                if (shrinking) lambda_taken[i] = static_cast<float>(scale);
                break;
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
      worst_after = std::max(worst_after, keys_with(mesh, c, -1, nullptr).max_key);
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
