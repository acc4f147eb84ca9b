// The per-element quality report of `voxmesh quality MESH` (and of what any producer
// hands over): statistics per label and cell type, histograms, and the worst elements
// with their ids and positions.
//
// Metrics (Verdict definitions, normalised so that 1 is the ideal shape):
//   tetrahedra   dihedral angles (min, max, degrees); radius ratio 3 r_in / R_circ in
//                (0, 1]; aspect ratio l_max / (2 sqrt(6) r_in) >= 1;
//   hexahedra    scaled Jacobian at the 8 corners and at the 2x2x2 Gauss points;
//   all cells    volume (sum of the covering tets for pyramids and wedges), inverted
//                (a non-positive volume or Jacobian).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::quality {

// Radius ratio and aspect ratio of one tetrahedron (0 and infinity when degenerate).
struct TetShape {
  double radius_ratio;
  double aspect_ratio;
};
TetShape tet_shape(const double* p0, const double* p1, const double* p2, const double* p3);

struct ElementGroup {
  Label label = 0;
  mesh::CellType type = mesh::CellType::kTetrahedron;
  std::int64_t count = 0;
  std::int64_t inverted = 0;
  double volume = 0, min_volume = 0, max_volume = 0;  // mm^3
  // Tetrahedra only.
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double min_radius_ratio = 0, max_aspect_ratio = 0;
  // Tets by smallest dihedral angle in 10-degree bins [0, 10) ... [80, 90].
  std::array<std::int64_t, 9> min_dihedral_histogram{};
  // Hexahedra only.
  double min_scaled_jacobian_corner = 0, min_scaled_jacobian_gauss = 0;
  // Hexes by corner scaled Jacobian: (-inf, 0.1), [0.1, 0.2), ..., [0.9, 1].
  std::array<std::int64_t, 10> scaled_jacobian_histogram{};
};

struct WorstElement {
  std::int64_t id = 0;  // cell id in the mesh
  Label label = 0;
  mesh::CellType type = mesh::CellType::kTetrahedron;
  std::array<double, 3> centroid{};  // mm, the mesh's frame
  double value = 0;                  // min dihedral (tets, degrees) or corner SJ (hexes)
};

struct ElementReport {
  std::vector<ElementGroup> groups;       // ascending (label, type); 3-D cells only
  std::vector<ElementGroup> totals;       // one per cell type present (label 0)
  std::vector<WorstElement> worst_tets;   // ascending min dihedral
  std::vector<WorstElement> worst_hexes;  // ascending corner scaled Jacobian
  std::int64_t inverted() const;
};

// `worst`: how many of the worst tets and hexes to list.
ElementReport analyse_elements(const mesh::Mesh& mesh, int worst = 10);

}  // namespace voxmesh::quality
