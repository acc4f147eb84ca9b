#include "voxmesh/templates/hex_split.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/templates/surface_tags.h"

namespace voxmesh::templates {
namespace {

using mesh::CellFace;
using mesh::CellType;
using Tet = std::array<int, 4>;

// Reference-cube corners of the VTK hexahedron (mesh/cell_type.h).
constexpr int kRef[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                            {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

int corner_at(int x, int y, int z) {
  for (int c = 0; c < 8; ++c)
    if (kRef[c][0] == x && kRef[c][1] == y && kRef[c][2] == z) return c;
  return -1;
}

// Sign of the tet's volume in the reference cube.
int ref_orientation(const Tet& t) {
  int a[3], b[3], c[3];
  for (int d = 0; d < 3; ++d) {
    a[d] = kRef[t[1]][d] - kRef[t[0]][d];
    b[d] = kRef[t[2]][d] - kRef[t[0]][d];
    c[d] = kRef[t[3]][d] - kRef[t[0]][d];
  }
  const int det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                  a[2] * (b[0] * c[1] - b[1] * c[0]);
  return det > 0 ? 1 : det < 0 ? -1 : 0;
}

Tet positive(Tet t) {
  if (ref_orientation(t) < 0) std::swap(t[1], t[2]);
  return t;
}

// The hex local face (0..5) that holds the three local corners, or -1.
int hex_face_of(int a, int b, int c) {
  const auto& hex = mesh::cell_info(CellType::kHexahedron);
  for (int f = 0; f < hex.num_faces; ++f) {
    int hits = 0;
    for (int k = 0; k < 4; ++k) {
      const int n = hex.faces[f].nodes[k];
      hits += (n == a) + (n == b) + (n == c);
    }
    if (hits == 3) return f;
  }
  return -1;
}

// tet5 splits: central tet on corners {1, 3, 4, 6} (odd reference parity) or {0, 2, 5, 7}.
std::array<Tet, 5> tet5_split(bool central_on_odd) {
  const std::array<Tet, 5> odd = {Tet{1, 3, 4, 6}, Tet{0, 1, 3, 4}, Tet{2, 1, 3, 6},
                                  Tet{5, 1, 4, 6}, Tet{7, 3, 4, 6}};
  const std::array<Tet, 5> even = {Tet{0, 2, 5, 7}, Tet{1, 0, 2, 5}, Tet{3, 0, 2, 7},
                                   Tet{4, 0, 5, 7}, Tet{6, 2, 5, 7}};
  std::array<Tet, 5> out = central_on_odd ? odd : even;
  for (auto& t : out) t = positive(t);
  return out;
}

// Kuhn's 6 tets around the diagonal from corner c to its opposite: the monotone paths
// along the three axes in each of the 6 orders.
std::array<Tet, 6> kuhn_split(int c) {
  const int opp = corner_at(1 - kRef[c][0], 1 - kRef[c][1], 1 - kRef[c][2]);
  static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                        {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::array<Tet, 6> out;
  for (int o = 0; o < 6; ++o) {
    int p[3] = {kRef[c][0], kRef[c][1], kRef[c][2]};
    p[kOrders[o][0]] = 1 - p[kOrders[o][0]];
    const int a = corner_at(p[0], p[1], p[2]);
    p[kOrders[o][1]] = 1 - p[kOrders[o][1]];
    const int b = corner_at(p[0], p[1], p[2]);
    out[o] = positive(Tet{c, a, b, opp});
  }
  return out;
}

// Colours 0/1 of the nodes along hex edges; false when the graph has an odd cycle.
bool two_colour(const mesh::Mesh& m, std::vector<signed char>* colour, Index* bad_cell) {
  const auto& hex = mesh::cell_info(CellType::kHexahedron);
  const std::int64_t n = m.num_points();
  std::vector<std::vector<Index>> adj(static_cast<std::size_t>(n));
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    for (int e = 0; e < hex.num_edges; ++e) {
      adj[v[hex.edges[e][0]]].push_back(v[hex.edges[e][1]]);
      adj[v[hex.edges[e][1]]].push_back(v[hex.edges[e][0]]);
    }
  }
  colour->assign(static_cast<std::size_t>(n), -1);
  std::queue<Index> queue;
  for (Index s = 0; s < n; ++s) {
    if ((*colour)[s] >= 0) continue;
    (*colour)[s] = 0;
    queue.push(s);
    while (!queue.empty()) {
      const Index p = queue.front();
      queue.pop();
      for (Index q : adj[p]) {
        if ((*colour)[q] < 0) {
          (*colour)[q] = static_cast<signed char>(1 - (*colour)[p]);
          queue.push(q);
        } else if ((*colour)[q] == (*colour)[p]) {
          *bad_cell = -1;
          return false;
        }
      }
    }
  }
  return true;
}

// A node order for tet6 when the ids are not monotone along the grid (multi-block layer
// meshes): orient every edge so that each hex's four parallel edges of a class point the
// same way (a sign per hex and class, solved by union-find with parity over the shared
// edges), then rank the nodes by a topological order of the oriented edges. In each hex
// the lowest-ranked corner then reaches every other corner along its edges, so the
// smallest-rank diagonal rule gives Kuhn splits. Empty when the signs conflict or the
// orientation has a cycle (a closed ring: there the ids already work).
std::vector<Index> grid_ranks(const mesh::Mesh& m) {
  static constexpr int kClassEdges[3][4][2] = {{{0, 1}, {3, 2}, {4, 5}, {7, 6}},
                                               {{0, 3}, {1, 2}, {4, 7}, {5, 6}},
                                               {{0, 4}, {1, 5}, {2, 6}, {3, 7}}};
  const std::int64_t nc = m.num_cells();
  // Union-find over 3 nc variables with parity (sign relative to the root).
  std::vector<std::int64_t> parent(static_cast<std::size_t>(3 * nc));
  std::vector<signed char> parity(static_cast<std::size_t>(3 * nc), 0);
  for (std::int64_t i = 0; i < 3 * nc; ++i) parent[i] = i;
  std::function<std::int64_t(std::int64_t)> find = [&](std::int64_t x) {
    if (parent[x] == x) return x;
    const std::int64_t r = find(parent[x]);
    parity[x] = static_cast<signed char>(parity[x] ^ parity[parent[x]]);
    parent[x] = r;
    return r;
  };
  // First variable (and its direction) seen for each undirected edge.
  std::map<std::pair<Index, Index>, std::pair<std::int64_t, int>> first;
  for (std::int64_t c = 0; c < nc; ++c) {
    const Index* v = m.cell_nodes(c);
    for (int k = 0; k < 3; ++k)
      for (const auto& e : kClassEdges[k]) {
        const Index a = v[e[0]], b = v[e[1]];
        const int dir = a < b ? 0 : 1;  // 0: local direction is a -> b with a < b
        const auto key = std::make_pair(std::min(a, b), std::max(a, b));
        const std::int64_t var = 3 * c + k;
        auto it = first.find(key);
        if (it == first.end()) {
          first[key] = {var, dir};
          continue;
        }
        // sign(var) ^ dir == sign(other) ^ other_dir
        const std::int64_t ra = find(var), rb = find(it->second.first);
        const int want = dir ^ it->second.second;
        if (ra == rb) {
          if ((parity[var] ^ parity[it->second.first]) != want) return {};
        } else {
          parent[ra] = rb;
          parity[ra] = static_cast<signed char>(parity[var] ^ parity[it->second.first] ^ want);
        }
      }
  }
  // Oriented edges: local low -> high, flipped where the variable's sign is 1.
  const std::int64_t n = m.num_points();
  std::vector<std::vector<Index>> out(static_cast<std::size_t>(n));
  std::vector<int> indegree(static_cast<std::size_t>(n), 0);
  for (const auto& [key, var_dir] : first) {
    find(var_dir.first);
    const int sign = parity[var_dir.first];
    // The first variable's local direction went key.first -> key.second iff dir == 0.
    const bool forward = (var_dir.second ^ sign) == 0;
    const Index from = forward ? key.first : key.second, to = forward ? key.second : key.first;
    out[from].push_back(to);
    ++indegree[to];
  }
  std::vector<Index> rank(static_cast<std::size_t>(n), -1);
  std::queue<Index> ready;
  for (Index p = 0; p < n; ++p)
    if (indegree[p] == 0) ready.push(p);
  Index next = 0;
  while (!ready.empty()) {
    const Index p = ready.front();
    ready.pop();
    rank[p] = next++;
    for (Index q : out[p])
      if (--indegree[q] == 0) ready.push(q);
  }
  if (next != n) return {};
  return rank;
}

// The Kuhn corner of a hex whose quads are cut through their smallest-key corner, or -1.
int kuhn_corner(const Index* v, const std::vector<Index>& key) {
  const auto& hex = mesh::cell_info(CellType::kHexahedron);
  auto k = [&](int local) { return key.empty() ? v[local] : key[v[local]]; };
  std::array<std::array<int, 2>, 6> diagonal;
  for (int f = 0; f < 6; ++f) {
    int best = 0;
    for (int j = 1; j < 4; ++j)
      if (k(hex.faces[f].nodes[j]) < k(hex.faces[f].nodes[best])) best = j;
    diagonal[f] = {hex.faces[f].nodes[best], hex.faces[f].nodes[(best + 2) % 4]};
  }
  for (int corner = 0; corner < 8; ++corner) {
    const int opp = corner_at(1 - kRef[corner][0], 1 - kRef[corner][1], 1 - kRef[corner][2]);
    bool ok = true;
    for (int f = 0; f < 6 && ok; ++f) {
      const int want =
          std::count(hex.faces[f].nodes, hex.faces[f].nodes + 4, corner) ? corner : opp;
      ok = diagonal[f][0] == want || diagonal[f][1] == want;
    }
    if (ok) return corner;
  }
  return -1;
}
}  // namespace

Result<mesh::Mesh> split_hexahedra(const mesh::Mesh& hexes, voxel::ElementType type) {
  if (type == voxel::ElementType::kHex) return hexes;
  for (std::int64_t c = 0; c < hexes.num_cells(); ++c)
    if (hexes.cell_type(c) != CellType::kHexahedron)
      return Status::error(ErrorCode::kInvalidArgument,
                           "split_hexahedra: cell " + std::to_string(c) + " is a " +
                               mesh::cell_type_name(hexes.cell_type(c)) + ", not a hexahedron");
  const bool tet5 = type == voxel::ElementType::kTet5;
  const int per = tet5 ? 5 : 6;
  std::vector<signed char> colour;
  if (tet5) {
    Index bad = -1;
    if (!two_colour(hexes, &colour, &bad))
      return Status::error(ErrorCode::kInvalidArgument,
                           "tet5 split: the hex edge graph is not bipartite (not a structured "
                           "grid, or a closed ring with an odd cell count); use tet6");
  }
  const std::array<Tet, 5> split_odd = tet5_split(true), split_even = tet5_split(false);
  std::array<std::array<Tet, 6>, 8> kuhn;
  for (int c = 0; c < 8; ++c) kuhn[c] = kuhn_split(c);
  const auto& tet = mesh::cell_info(CellType::kTetrahedron);
  // tet6: quads cut through their smallest node id; where that admits no Kuhn split
  // somewhere, through their smallest rank in the grid's edge orientation instead (both
  // rules are the same from both sides of a quad, so the split conforms).
  std::vector<Index> order;
  if (!tet5)
    for (std::int64_t c = 0; c < hexes.num_cells(); ++c)
      if (kuhn_corner(hexes.cell_nodes(c), {}) < 0) {
        order = grid_ranks(hexes);  // empty when it fails: the ids stay, and the error below
        break;
      }

  mesh::Mesh out;
  out.points = hexes.points;
  out.point_data = hexes.point_data;
  out.label_names = hexes.label_names;
  out.node_sets = hexes.node_sets;
  out.set_uniform(CellType::kTetrahedron);
  out.connectivity.reserve(static_cast<std::size_t>(hexes.num_cells() * per * 4));
  out.labels.reserve(static_cast<std::size_t>(hexes.num_cells() * per));
  // (hex, hex face) -> the tet faces on it, in the order of the cells.
  std::vector<std::array<std::array<CellFace, 2>, 6>> on_face(
      static_cast<std::size_t>(hexes.num_cells()));
  std::vector<std::array<int, 6>> on_face_count(static_cast<std::size_t>(hexes.num_cells()),
                                                std::array<int, 6>{});
  for (std::int64_t c = 0; c < hexes.num_cells(); ++c) {
    const Index* v = hexes.cell_nodes(c);
    const Tet* tets = nullptr;
    if (tet5) {
      // Colour-1 corners: {1, 3, 4, 6} or {0, 2, 5, 7} in a bipartite grid.
      tets = colour[v[1]] == 1 ? split_odd.data() : split_even.data();
    } else {
      const int found = kuhn_corner(v, order);
      if (found < 0)
        return Status::error(ErrorCode::kInvalidArgument,
                             "tet6 split: hexahedron " + std::to_string(c) +
                                 " has face diagonals that admit no Kuhn split (the node "
                                 "numbering and the grid's edge orientation both failed)");
      tets = kuhn[found].data();
    }
    for (int t = 0; t < per; ++t) {
      const Index id = static_cast<Index>(out.num_cells());
      Index nodes[4];
      for (int k = 0; k < 4; ++k) nodes[k] = v[tets[t][k]];
      out.add_cell(CellType::kTetrahedron, nodes, hexes.labels[c]);
      for (int f = 0; f < tet.num_faces; ++f) {
        const int hf = hex_face_of(tets[t][tet.faces[f].nodes[0]], tets[t][tet.faces[f].nodes[1]],
                                   tets[t][tet.faces[f].nodes[2]]);
        if (hf < 0) continue;
        int& count = on_face_count[c][hf];
        if (count < 2) on_face[c][hf][count] = CellFace{id, static_cast<std::int8_t>(f)};
        ++count;
      }
    }
  }
  for (const auto& a : hexes.cell_data) {
    mesh::Attribute b = a;
    b.real.clear();
    b.integer.clear();
    for (std::int64_t c = 0; c < hexes.num_cells(); ++c)
      for (int t = 0; t < per; ++t)
        for (int k = 0; k < a.components; ++k) {
          if (a.type == mesh::AttributeType::kFloat64)
            b.real.push_back(a.real[c * a.components + k]);
          else
            b.integer.push_back(a.integer[c * a.components + k]);
        }
    out.cell_data.set(std::move(b));
  }
  for (const auto& set : hexes.face_sets) {
    mesh::FaceSet s{set.name, {}};
    for (const CellFace& f : set.faces) {
      if (on_face_count[f.cell][f.local] != 2)
        return Status::error(ErrorCode::kInternal,
                             "split_hexahedra: a quad is not covered by two triangles");
      s.faces.push_back(on_face[f.cell][f.local][0]);
      s.faces.push_back(on_face[f.cell][f.local][1]);
    }
    std::sort(s.faces.begin(), s.faces.end(), [](const CellFace& a, const CellFace& b) {
      return a.cell != b.cell ? a.cell < b.cell : a.local < b.local;
    });
    out.face_sets.push_back(std::move(s));
  }
  return out;
}

Result<std::int64_t> align_hex_numbering(mesh::Mesh* m) {
  for (std::int64_t c = 0; c < m->num_cells(); ++c)
    if (m->cell_type(c) != CellType::kHexahedron)
      return Status::error(
          ErrorCode::kInvalidArgument,
          "align_hex_numbering: cell " + std::to_string(c) + " is not a hexahedron");
  // New local corner k is old corner kTurn[k] (a quarter turn about local z).
  static constexpr int kTurn[8] = {1, 2, 3, 0, 5, 6, 7, 4};
  static constexpr bool kViewCorner[8] = {false, true, false, true, true, false, true, false};
  const auto& hex = mesh::cell_info(CellType::kHexahedron);
  // Old local face -> new local face of the same corners.
  int face_map[6] = {0, 0, 0, 0, 0, 0};
  for (int f = 0; f < 6; ++f)
    for (int g = 0; g < 6; ++g) {
      int hits = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) hits += kTurn[hex.faces[g].nodes[b]] == hex.faces[f].nodes[a];
      if (hits == 4) face_map[f] = g;
    }
  // Per cell: the sum over its warped boundary faces of how far (mm, along the outward
  // normal) the current view's diagonal lies outside the other one.
  std::vector<double> outward(static_cast<std::size_t>(m->num_cells()), 0.0);
  const std::vector<BoundaryFace> faces = boundary_faces(*m);
  std::vector<double> face_outward(faces.size(), 0.0);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const BoundaryFace& b = faces[i];
    const Index* v = m->cell_nodes(b.face.cell);
    const int* fn = hex.faces[b.face.local].nodes;
    // Corners 0, 2 of the face form one diagonal, 1, 3 the other.
    const int view_first = kViewCorner[fn[0]] ? 0 : 1;
    double mid_view = 0, mid_other = 0, scale = 0;
    for (int d = 0; d < 3; ++d) {
      const double a = 0.5 * (m->point(v[fn[view_first]])[d] + m->point(v[fn[view_first + 2]])[d]);
      const double o =
          0.5 * (m->point(v[fn[1 - view_first]])[d] + m->point(v[fn[3 - view_first]])[d]);
      mid_view += a * b.normal[d];
      mid_other += o * b.normal[d];
      const double e = m->point(v[fn[0]])[d] - m->point(v[fn[2]])[d];
      scale += e * e;
    }
    const double gap = mid_view - mid_other;
    if (std::abs(gap) <= 1e-9 * std::sqrt(scale)) continue;  // planar
    face_outward[i] = gap;
    outward[b.face.cell] += gap;
  }
  std::vector<char> turned(static_cast<std::size_t>(m->num_cells()), 0);
  for (std::int64_t c = 0; c < m->num_cells(); ++c) {
    if (outward[c] <= 0) continue;
    Index* v = m->cell_nodes(c);
    Index old[8];
    std::copy(v, v + 8, old);
    for (int k = 0; k < 8; ++k) v[k] = old[kTurn[k]];
    turned[c] = 1;
  }
  std::int64_t left = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const double gap = turned[faces[i].face.cell] ? -face_outward[i] : face_outward[i];
    if (gap > 0) ++left;
  }
  for (auto& set : m->face_sets) {
    for (auto& f : set.faces)
      if (turned[f.cell]) f.local = static_cast<std::int8_t>(face_map[f.local]);
    std::sort(set.faces.begin(), set.faces.end(), [](const CellFace& a, const CellFace& b) {
      return a.cell != b.cell ? a.cell < b.cell : a.local < b.local;
    });
  }
  return left;
}

}  // namespace voxmesh::templates
