// Linear Lagrange elements on the cell types of cell_type.h (VTK node order): shape
// functions, their gradients, quadrature, the inverse map. Reference cells:
//   tetrahedron  xi >= 0, sum <= 1; nodes (0,0,0) (1,0,0) (0,1,0) (0,0,1)   (P1)
//   hexahedron   [-1,1]^3; node 0 (-1,-1,-1), 1 (1,-1,-1), 2 (1,1,-1), 3 (-1,1,-1),
//                4..7 the same at +1                                         (Q1, trilinear)
//   wedge        triangle (xi, eta) x [-1,1] in zeta; nodes 0 1 2 at zeta -1 with (xi, eta)
//                (0,0) (0,1) (1,0), 3 4 5 the same at +1 (so VTK's winding, (p1-p0) x (p2-p0)
//                pointing away from the top triangle, is a positive map)
//   pyramid      base [-1,1]^2 at zeta 0, apex (0,0,1); rational (Bedrosian) functions
// Node coordinates are in mm; gradients are per mm (assembly.h scales to SI).
#pragma once

#include <vector>

#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::fem {

using mesh::CellType;
using mesh::kMaxCellNodes;

struct QuadraturePoint {
  double xi[3];
  double weight;  // reference-cell measure included
};

// Tet, hex, wedge, pyramid.
bool is_supported_element(CellType type);

// Quadrature on the reference cell, exact for polynomials of the given degree on affine
// cells (degree 2: the 2x2x2 Gauss rule of a hexahedron; a tet's 4-point rule). Tensor
// Gauss rules on hexahedra; conical (Stroud) products on tets for degree >= 3; triangle
// x Gauss line on wedges; a collapsed hexahedron (Duffy) on pyramids, on which
// Bedrosian's functions are polynomials (so their products integrate exactly).
// Unsupported type, degree < 1 or degree > 20: empty.
const std::vector<QuadraturePoint>& quadrature_rule(CellType type, int degree);

// Values n[i] and reference gradients dn[i][0..2] at xi (i < the type's node count).
void shape_functions(CellType type, const double xi[3], double* n, double (*dn)[3]);

// At xi of a cell with node coordinates `coords` (#nodes x 3, mm): shape values n, physical
// gradients grad[i] (1/mm), returns det J (mm^3 per reference volume; <= 0: degenerate or
// inverted there, grad left unset). Unsupported type: 0.
double physical_gradients(CellType type, const double* coords, const double xi[3], double* n,
                          double (*grad)[3]);

// Reference coordinates of physical point x (mm) in the cell, by Newton's method from the
// reference centre; true when converged with xi inside the reference cell up to `tolerance`
// (in reference units). Affine cells converge in one step.
bool inverse_map(CellType type, const double* coords, const double x[3], double xi[3],
                 double tolerance = 1e-9);

}  // namespace voxmesh::fem
