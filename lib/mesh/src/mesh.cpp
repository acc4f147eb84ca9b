#include "voxmesh/mesh/mesh.h"

namespace voxmesh::mesh {

void Mesh::set_uniform(CellType t) {
  uniform_type = t;
  cell_types.clear();
  offsets.clear();
  connectivity.clear();
  labels.clear();
}

void Mesh::add_cell(CellType t, const Index* nodes, Label label) {
  if (labels.empty() && !uniform_type && cell_types.empty()) uniform_type = t;
  if (uniform_type && *uniform_type != t) {
    // Switch to mixed storage: materialise types and offsets of existing cells.
    CellType old = *uniform_type;
    int n = num_cell_nodes(old);
    cell_types.assign(labels.size(), old);
    offsets.resize(labels.size() + 1);
    for (std::size_t c = 0; c <= labels.size(); ++c) offsets[c] = static_cast<std::int64_t>(c) * n;
    uniform_type.reset();
  }
  connectivity.insert(connectivity.end(), nodes, nodes + num_cell_nodes(t));
  labels.push_back(label);
  if (!uniform_type) {
    if (offsets.empty()) offsets.push_back(0);
    cell_types.push_back(t);
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
}

std::int64_t Mesh::count_cells(CellType t) const {
  if (uniform_type) return *uniform_type == t ? num_cells() : 0;
  std::int64_t n = 0;
  for (CellType c : cell_types) n += (c == t);
  return n;
}

}  // namespace voxmesh::mesh
