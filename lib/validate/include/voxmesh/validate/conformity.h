// The project's own invariant checks on a volume mesh, independent of how it was made.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/validate/offenders.h"

namespace voxmesh::validate {

struct ConformityReport {
  std::int64_t faces = 0;  // distinct faces
  std::int64_t boundary_faces = 0;
  std::int64_t invalid_node_ids = 0;       // connectivity entries outside [0, #points)
  std::int64_t degenerate_cells = 0;       // a node repeated within a cell
  std::int64_t overshared_faces = 0;       // a face shared by more than two cells
  std::int64_t misoriented_faces = 0;      // two cells give a shared face the same orientation
  std::int64_t boundary_faces_inside = 0;  // hanging nodes / mismatched face splits
  std::int64_t unused_nodes = 0;
  std::int64_t duplicate_nodes = 0;  // nodes with identical coordinates
  // Nodes with a NaN or infinite coordinate. When there are any, the geometric checks
  // (duplicates, faces) are not run: their counts stay 0.
  std::int64_t nonfinite_nodes = 0;
  bool ok() const {
    return invalid_node_ids == 0 && degenerate_cells == 0 && overshared_faces == 0 &&
           misoriented_faces == 0 && boundary_faces_inside == 0 && unused_nodes == 0 &&
           duplicate_nodes == 0 && nonfinite_nodes == 0;
  }
  // One line per failed invariant; empty when ok().
  std::vector<std::string> problems() const;
  // The same failures with their first offenders (ids and positions), in the order of
  // problems(). Offenders: invalid_node_ids, degenerate_cells, overshared_faces,
  // misoriented_faces (the cells that hold such a face), boundary_faces_inside (the
  // cell whose face it is) are cells; unused_nodes, duplicate_nodes (every node of a
  // duplicated position) and nonfinite_nodes are nodes.
  std::vector<Finding> findings;
};

// Checks conformity: every face is shared by at most two cells with opposite
// orientations, and no boundary face has mesh on its outer side (which catches hanging
// nodes and neighbours that split a shared quad along different diagonals). Also
// unused and duplicate nodes, and non-finite coordinates. Built on mesh/topology.h (incidence and
// boundary faces only): about 20 bytes per tet.
ConformityReport check_conformity(const mesh::Mesh& mesh);

}  // namespace voxmesh::validate
