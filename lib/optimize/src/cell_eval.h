// Per-cell measures in double used by the optimiser's passes (snapshots, regions, the
// acceptance tests of rounds and projections): validity at every corner and Gauss point,
// and one quality number per cell with its type's target.
#pragma once

#include <cstdint>

#include "voxmesh/mesh/mesh.h"
#include "voxmesh/optimize/optimize.h"

namespace voxmesh::optimize::detail {

struct CellEval {
  int inverted_corners = 0;  // corners (a tet's 4 corners share one det) with det <= 0
  int inverted_gauss = 0;    // hexahedra: Gauss points with det <= 0
  double min_det = 0;        // over all samples (mm^3, element_jacobians.h scaling)
  // Hexahedra: scaled Jacobian, min over corners and Gauss points. Tetrahedra: smallest
  // dihedral angle (degrees; 0 when inverted). Wedges and pyramids: scaled Jacobian at
  // the corners.
  double quality = 0;
  bool inverted() const { return inverted_corners > 0 || inverted_gauss > 0; }
};

CellEval evaluate_cell(const mesh::Mesh& mesh, std::int64_t c);
// The same from the node positions x[0..#nodes) of a cell of `type` (the shape cost's
// quality floor uses it, so the solver and the acceptance tests measure alike).
CellEval evaluate_cell(mesh::CellType type, const double* const* x);

// Target of the cell's type (0: validity only).
double quality_target(mesh::CellType type, const OptimizeOptions& options);

// Inverted, or below its type's target.
inline bool is_bad(const CellEval& e, mesh::CellType type, const OptimizeOptions& options) {
  return e.inverted() || e.quality < quality_target(type, options);
}

// Mean edge length (mm).
double mean_edge_length(const mesh::Mesh& mesh, std::int64_t c);

}  // namespace voxmesh::optimize::detail
