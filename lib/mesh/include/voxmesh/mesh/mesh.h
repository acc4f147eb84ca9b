// Mesh: data only. Points (double, physical mm), cells with a type, connectivity and
// a label each. Cells of one type (the common voxel case) need neither a type array
// nor offsets: `uniform_type` is set and offsets are implicit, which saves 9 bytes
// per cell on a 240 M-tet head.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::mesh {

class Mesh {
 public:
  // points: #points x 3, row-major (x, y, z).
  std::vector<double> points;
  // connectivity: node ids of all cells, concatenated, VTK local order.
  std::vector<Index> connectivity;
  // labels: #cells.
  std::vector<Label> labels;

  // Mixed meshes: one type per cell and offsets (#cells + 1, offsets[0] = 0).
  // Uniform meshes leave both empty and set uniform_type.
  std::optional<CellType> uniform_type;
  std::vector<CellType> cell_types;
  std::vector<std::int64_t> offsets;

  std::int64_t num_points() const { return static_cast<std::int64_t>(points.size() / 3); }
  std::int64_t num_cells() const { return static_cast<std::int64_t>(labels.size()); }

  CellType cell_type(std::int64_t c) const { return uniform_type ? *uniform_type : cell_types[c]; }
  int cell_size(std::int64_t c) const { return num_cell_nodes(cell_type(c)); }
  std::int64_t cell_begin(std::int64_t c) const {
    return uniform_type ? c * num_cell_nodes(*uniform_type) : offsets[c];
  }
  const Index* cell_nodes(std::int64_t c) const { return connectivity.data() + cell_begin(c); }
  const double* point(std::int64_t p) const { return points.data() + 3 * p; }

  // Start a uniform mesh of the given type (clears cells, keeps points).
  void set_uniform(CellType t);
  // Append a cell; switches a uniform mesh to mixed storage on the first other type.
  void add_cell(CellType t, const Index* nodes, Label label);
  // Number of cells of each type present (indexed by CellType value).
  std::int64_t count_cells(CellType t) const;
};

}  // namespace voxmesh::mesh
