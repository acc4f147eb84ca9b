#include "voxmesh/boundary/shift_validity.h"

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

}  // namespace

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
