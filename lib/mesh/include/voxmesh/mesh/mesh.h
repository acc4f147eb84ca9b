// Mesh: data only. Points (double, physical mm in ITK's LPS frame), cells with a type,
// connectivity and a label each, and named per-node and per-cell attributes. Cells of
// one type (the common voxel case) need neither a type array nor offsets:
// `uniform_type` is set and offsets are implicit, which saves 9 bytes per cell on a
// 240 M-tet head.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/attribute.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/sets.h"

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

  // Per-node (count #points) and per-cell (count #cells) arrays.
  AttributeSet point_data;
  AttributeSet cell_data;

  // Tissue names by label (labels without cells are allowed and ignored by writers).
  LabelNames label_names;
  // Named node sets and element-face sets (sets.h); names unique within each list.
  std::vector<NodeSet> node_sets;
  std::vector<FaceSet> face_sets;

  std::int64_t num_points() const { return static_cast<std::int64_t>(points.size() / 3); }
  std::int64_t num_cells() const { return static_cast<std::int64_t>(labels.size()); }

  CellType cell_type(std::int64_t c) const { return uniform_type ? *uniform_type : cell_types[c]; }
  int cell_size(std::int64_t c) const { return num_cell_nodes(cell_type(c)); }
  std::int64_t cell_begin(std::int64_t c) const {
    return uniform_type ? c * num_cell_nodes(*uniform_type) : offsets[c];
  }
  const Index* cell_nodes(std::int64_t c) const { return connectivity.data() + cell_begin(c); }
  Index* cell_nodes(std::int64_t c) { return connectivity.data() + cell_begin(c); }
  const double* point(std::int64_t p) const { return points.data() + 3 * p; }

  // Start a uniform mesh of the given type (clears cells and cell data, keeps points).
  void set_uniform(CellType t);
  // Append a cell; switches a uniform mesh to mixed storage on the first other type.
  // Cell attributes are not extended: add them once the cells are complete.
  void add_cell(CellType t, const Index* nodes, Label label);
  // Number of cells of the given type.
  std::int64_t count_cells(CellType t) const;
  // Highest dimension of its cells (3 for a volume mesh, 2 for a surface), 0 when empty.
  int dimension() const;

  // Storage invariants: points a multiple of 3; uniform storage without types and
  // offsets, or mixed storage with #cells types and #cells+1 increasing offsets that
  // match each type's node count and end at the connectivity size; node ids in
  // [0, #points); every attribute with a unique non-empty name, components >= 1 and
  // exactly #points (#cells) entities; valid label names; node and face sets with unique
  // non-empty names, ascending unique members, node ids in range, faces of 3-D cells in
  // range with a local face the cell type has. kInvalidArgument naming the first violation.
  Status check_invariants() const;
};

}  // namespace voxmesh::mesh
