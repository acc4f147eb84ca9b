// Element quality metrics (Verdict definitions where one exists).
#pragma once

#include <array>

namespace voxmesh::quality {

using Point = std::array<double, 3>;

// Signed volume of a tetrahedron (positive for VTK orientation).
double tet_volume(const Point& p0, const Point& p1, const Point& p2, const Point& p3);

// The six dihedral angles of a tetrahedron, in degrees; min and max.
struct AngleRange {
  double min_deg;
  double max_deg;
};
AngleRange tet_dihedral_range(const Point& p0, const Point& p1, const Point& p2, const Point& p3);

// The same extremes without a square root or an arccosine per tet, for passes over
// millions of elements: a dihedral "key" is sign(cos) cos^2 of the angle, monotone
// decreasing in the angle, so the extremes over many tets are found by comparing keys
// and converted to degrees once (dihedral_deg_from_key). `volume6` is 6 x the signed
// volume. A degenerate face (zero area) gives key 1 (angle 0), as in tet_dihedral_range.
struct TetKeys {
  double volume6;
  double max_key;  // of the smallest dihedral angle
  double min_key;  // of the largest dihedral angle
};
TetKeys tet_keys(const double* p0, const double* p1, const double* p2, const double* p3);
double dihedral_deg_from_key(double key);

// Hexahedron metrics, nodes in VTK order.
struct HexMetrics {
  double volume;                  // exact for the trilinear map (2x2x2 Gauss)
  double min_corner_jacobian;     // min det(e1, e2, e3) over the 8 corners (mm^3)
  double min_gauss_jacobian;      // min det J at the 2x2x2 Gauss points (reference cube [-1,1]^3)
  double scaled_jacobian_corner;  // Verdict: min over corners of det/(|e1||e2||e3|)
  double scaled_jacobian_gauss;   // min over Gauss points of det J / (|J1||J2||J3|)
};
HexMetrics hex_metrics(const std::array<Point, 8>& p);

}  // namespace voxmesh::quality
