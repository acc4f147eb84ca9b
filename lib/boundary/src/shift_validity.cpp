#include "voxmesh/boundary/shift_validity.h"

#include <algorithm>
#include <cmath>

#include "voxmesh/mesh/topology.h"
#include "voxmesh/voxel/brick_mesher.h"

namespace voxmesh::boundary {

namespace {

// Puts node n back to its unshifted position; true when it had moved.
bool put_back(double* positions, const double* unshifted, Index n) {
  double* p = positions + 3 * static_cast<std::int64_t>(n);
  const double* q = unshifted + 3 * static_cast<std::int64_t>(n);
  const bool moved = p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
  p[0] = q[0], p[1] = q[1], p[2] = q[2];
  return moved;
}

// Warp of quad q (counter-clockwise from outside): > 0 when q3 stands outward of the
// plane q0 q1 q2, i.e. the inward diagonal is q0-q2; 0 within rounding of planar.
double quad_warp(const mesh::Mesh& m, const std::array<Index, 4>& q) {
  const double* p[4];
  for (int c = 0; c < 4; ++c) p[c] = m.point(q[c]);
  double a[3], b[3], c[3];
  for (int d = 0; d < 3; ++d) {
    a[d] = p[1][d] - p[0][d];
    b[d] = p[2][d] - p[0][d];
    c[d] = p[3][d] - p[0][d];
  }
  const double w = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                   a[2] * (b[0] * c[1] - b[1] * c[0]);
  const double scale = std::pow(a[0] * a[0] + a[1] * a[1] + a[2] * a[2], 1.5);
  return std::abs(w) <= 1e-12 * scale ? 0.0 : w;
}

}  // namespace

FlattenReport orient_boundary_quads(mesh::Mesh& mesh, int max_rounds) {
  FlattenReport r;
  const mesh::Attribute* unshifted = mesh.point_data.find(kUnshiftedPositionAttribute);
  if (unshifted == nullptr || unshifted->count() != mesh.num_points()) return r;
  // The hexahedron's other numbering: a quarter turn about its local z axis; the common
  // cut's central tet then joins the other four corners, so every face takes its other
  // diagonal.
  static constexpr int kTurn[8] = {1, 2, 3, 0, 5, 6, 7, 4};
  static constexpr int kCut[4] = {1, 3, 4, 6};
  for (;;) {
    const mesh::NodeCells incidence = mesh::node_cells(mesh);
    const mesh::FaceTable faces =
        mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundary);
    // Per hex: weights for keeping and for turning, and its warped boundary faces.
    struct Vote {
      double keep = 0, turn = 0;
      std::vector<std::pair<std::array<Index, 4>, bool>> faces;  // wants turn?
    };
    std::vector<std::pair<Index, Vote>> hexes;
    std::vector<Index> put_back_nodes;
    for (const mesh::Face& f : faces.faces) {
      const Index c = f.cell[0];
      const mesh::CellType t = mesh.cell_type(c);
      if (t != mesh::CellType::kHexahedron && t != mesh::CellType::kPyramid) continue;
      if (mesh::face_size(mesh, f) != 4) continue;
      const std::array<Index, 4> q = mesh::face_nodes(mesh, f, 0);
      const double w = quad_warp(mesh, q);
      if (w == 0) continue;
      const Index in0 = w > 0 ? q[0] : q[1], in1 = w > 0 ? q[2] : q[3];
      Index* v = mesh.cell_nodes(c);
      if (t == mesh::CellType::kPyramid) {
        // Cut along base nodes 0-2: rotate the base by one when that is not inward.
        const bool inward = (v[0] == in0 && v[2] == in1) || (v[0] == in1 && v[2] == in0);
        if (!inward) std::rotate(v, v + 1, v + 4);
        continue;
      }
      bool cut_inward = false;
      for (int a : kCut)
        for (int b : kCut)
          cut_inward |= a < b && ((v[a] == in0 && v[b] == in1) || (v[a] == in1 && v[b] == in0));
      if (hexes.empty() || hexes.back().first != c) hexes.push_back({c, Vote{}});
      Vote& vote = hexes.back().second;
      (cut_inward ? vote.keep : vote.turn) += std::abs(w);
      vote.faces.push_back({q, !cut_inward});
    }
    // Faces arrive by node, not by cell: merge the votes of each hex.
    std::stable_sort(hexes.begin(), hexes.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 0; i < hexes.size();) {
      std::size_t j = i + 1;
      Vote total = hexes[i].second;
      for (; j < hexes.size() && hexes[j].first == hexes[i].first; ++j) {
        total.keep += hexes[j].second.keep;
        total.turn += hexes[j].second.turn;
        total.faces.insert(total.faces.end(), hexes[j].second.faces.begin(),
                           hexes[j].second.faces.end());
      }
      const bool turn = total.turn > total.keep;
      if (turn) {
        Index* v = mesh.cell_nodes(hexes[i].first);
        Index old[8];
        std::copy(v, v + 8, old);
        for (int k = 0; k < 8; ++k) v[k] = old[kTurn[k]];
      }
      for (const auto& [q, wants_turn] : total.faces)
        if (wants_turn != turn) put_back_nodes.insert(put_back_nodes.end(), q.begin(), q.end());
      i = j;
    }
    if (put_back_nodes.empty()) break;
    if (r.rounds == max_rounds) {
      std::sort(put_back_nodes.begin(), put_back_nodes.end());
      r.conflicts_left =
          std::unique(put_back_nodes.begin(), put_back_nodes.end()) - put_back_nodes.begin();
      break;
    }
    ++r.rounds;
    std::int64_t moved = 0;
    for (Index n : put_back_nodes) moved += put_back(mesh.points.data(), unshifted->real.data(), n);
    r.nodes_put_back += moved;
    if (moved == 0) break;  // conflicts between unshifted (planar) faces cannot remain
  }
  return r;
}

FlattenReport flatten_hex_split_conflicts(const voxel::BrickGrid& grid,
                                          voxel::LatticeNodes& lattice,
                                          const std::vector<double>& unshifted, int max_rounds) {
  FlattenReport r;
  for (;;) {
    const std::vector<Index> conflicts = voxel::hex_split_conflict_nodes(grid, lattice);
    if (conflicts.empty()) break;
    if (r.rounds == max_rounds) {
      r.conflicts_left = static_cast<std::int64_t>(conflicts.size());
      break;
    }
    ++r.rounds;
    for (Index n : conflicts) {
      r.nodes_put_back += put_back(lattice.positions.data(), unshifted.data(), n);
    }
  }
  return r;
}

std::int64_t restore_unshifted_nodes(mesh::Mesh& mesh, const std::vector<std::int64_t>& cells) {
  const mesh::Attribute* a = mesh.point_data.find(kUnshiftedPositionAttribute);
  if (a == nullptr || a->type != mesh::AttributeType::kFloat64 || a->components != 3 ||
      a->count() != mesh.num_points()) {
    return 0;
  }
  std::int64_t moved = 0;
  for (std::int64_t c : cells) {
    const Index* v = mesh.cell_nodes(c);
    for (int i = 0; i < mesh.cell_size(c); ++i) {
      moved += put_back(mesh.points.data(), a->real.data(), v[i]);
    }
  }
  return moved;
}

}  // namespace voxmesh::boundary
