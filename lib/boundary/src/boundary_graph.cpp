#include "boundary_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::boundary::detail {

namespace {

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

}  // namespace

BoundaryGraph build_boundary_graph(const mesh::Mesh& mesh, const mesh::NodeCells& incidence,
                                   const BorderPlanes& planes) {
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

  BoundaryGraph g;
  g.role.assign(static_cast<std::size_t>(n), NodeRole::kInterior);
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
    g.role[p] = NodeRole::kFixed;
    if (non_tet[p]) continue;
    if (np.count == 1) {
      g.role[p] = NodeRole::kSurface;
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
      if (distinct == 3) g.role[p] = NodeRole::kCurve;  // else a corner of four materials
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
      if (g.role[p] == NodeRole::kSurface || (g.role[p] == NodeRole::kCurve && curve_edge)) {
        adjacent[p].push_back(q);
      }
    }
    i = j;
  }
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (std::int64_t p = 0; p < n; ++p) {
    if (g.role[p] == NodeRole::kCurve && adjacent[p].size() != 2) g.role[p] = NodeRole::kFixed;
    if (g.role[p] != NodeRole::kSurface && g.role[p] != NodeRole::kCurve) adjacent[p].clear();
    g.start[p + 1] = g.start[p] + static_cast<std::int64_t>(adjacent[p].size());
  }
  g.neighbours.reserve(static_cast<std::size_t>(g.start[n]));
  for (auto& list : adjacent) g.neighbours.insert(g.neighbours.end(), list.begin(), list.end());
  g.triangles = std::move(triangles);
  g.non_tet = std::move(non_tet);

  // Border planes (the direction a node may move in).
  g.freedom.assign(static_cast<std::size_t>(n), Freedom::kFree);
  g.direction.assign(static_cast<std::size_t>(n), Vec3{0, 0, 0});
  for (std::int64_t p = 0; p < n && !planes.node_planes.empty(); ++p) {
    const std::uint8_t bits = planes.node_planes[p];
    if (bits == 0 || (g.role[p] != NodeRole::kSurface && g.role[p] != NodeRole::kCurve)) continue;
    int axes[3], count = 0;
    for (int a = 0; a < 3; ++a) {
      if (bits & (3u << (2 * a))) axes[count++] = a;
    }
    if (g.role[p] == NodeRole::kCurve || count == 3) {
      g.role[p] = NodeRole::kFixed;
    } else if (count == 1) {
      g.freedom[p] = Freedom::kPlane;
      g.direction[p] = planes.axis_normal[axes[0]];
      ++g.border_nodes;
    } else {
      Vec3 t = cross(planes.axis_normal[axes[0]], planes.axis_normal[axes[1]]);
      const double len = std::sqrt(dot(t, t));
      if (len < 1e-12) {
        g.role[p] = NodeRole::kFixed;
        continue;
      }
      for (double& v : t) v /= len;
      g.freedom[p] = Freedom::kLine;
      g.direction[p] = t;
      ++g.border_nodes;
    }
  }
  return g;
}

Status check_input(const mesh::Mesh& mesh, const BorderPlanes& planes, const char* what) {
  if (mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         std::string(what) + " needs a volume mesh (3-D cells)");
  }
  const std::int64_t n = mesh.num_points();
  if (!planes.node_planes.empty() && static_cast<std::int64_t>(planes.node_planes.size()) != n) {
    return Status::error(ErrorCode::kInvalidArgument,
                         std::string(what) + ": " + std::to_string(planes.node_planes.size()) +
                             " border-plane masks for " + std::to_string(n) + " points");
  }
  return Status::ok();
}

void surface_normals(const mesh::Mesh& mesh, const BoundaryGraph& g,
                     const std::vector<std::int32_t>& slot, std::vector<Vec3>& normal) {
  std::fill(normal.begin(), normal.end(), Vec3{0, 0, 0});
  for (const auto& tri : g.triangles) {
    const double *a = mesh.point(tri[0]), *b = mesh.point(tri[1]), *c = mesh.point(tri[2]);
    const Vec3 nt =
        cross({b[0] - a[0], b[1] - a[1], b[2] - a[2]}, {c[0] - a[0], c[1] - a[1], c[2] - a[2]});
    for (const Index v : tri) {
      const std::int32_t m = slot[v];
      if (m < 0) continue;
      for (int d = 0; d < 3; ++d) normal[m][d] += nt[d];
    }
  }
}

Vec3 constrain_to_border(const BoundaryGraph& g, Index p, Vec3 s) {
  const Vec3& d = g.direction[p];
  if (g.freedom[p] == Freedom::kPlane) {
    const double along = dot(s, d);
    for (int k = 0; k < 3; ++k) s[k] -= along * d[k];
  } else if (g.freedom[p] == Freedom::kLine) {
    const double along = dot(s, d);
    for (int k = 0; k < 3; ++k) s[k] = along * d[k];
  }
  return s;
}

double key_of_angle(double deg) {
  const double c = std::cos(deg * 3.14159265358979323846 / 180.0);
  return c >= 0 ? c * c : -c * c;
}

}  // namespace voxmesh::boundary::detail
