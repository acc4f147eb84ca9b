// The per-type tables every generic algorithm asks: covering tets and outward faces.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::mesh {
namespace {

using P = std::array<double, 3>;

// Reference cells in VTK order and their volumes.
struct Reference {
  CellType type;
  std::vector<P> points;
  double volume;
};

std::vector<Reference> references() {
  return {
      {CellType::kTetrahedron, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 1.0 / 6},
      {CellType::kHexahedron,
       {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
       1.0},
      // VTK's winding: (p1 - p0) x (p2 - p0) points away from the top triangle.
      {CellType::kWedge, {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}, {1, 0, 1}}, 0.5},
      {CellType::kPyramid, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}}, 1.0 / 3},
  };
}

P sub(const P& a, const P& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P cross(const P& a, const P& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const P& a, const P& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

TEST(CellTables, CoveringTetsArePositiveAndFillTheCell) {
  for (const auto& r : references()) {
    const CellTets& tets = cell_tets(r.type);
    double total = 0;
    for (int t = 0; t < tets.count; ++t) {
      const int* k = tets.nodes[t];
      const double v =
          dot(sub(r.points[k[1]], r.points[k[0]]),
              cross(sub(r.points[k[2]], r.points[k[0]]), sub(r.points[k[3]], r.points[k[0]])));
      EXPECT_GT(v, 0) << cell_type_name(r.type) << " tet " << t;
      total += v / 6;
    }
    EXPECT_NEAR(total, r.volume, 1e-12) << cell_type_name(r.type);
  }
}

TEST(CellTables, FacesPointOutward) {
  for (const auto& r : references()) {
    P centre{0, 0, 0};
    for (const auto& p : r.points)
      for (int d = 0; d < 3; ++d) centre[d] += p[d] / r.points.size();
    const CellFaces& faces = cell_faces(r.type);
    for (int f = 0; f < faces.count; ++f) {
      const int* n = faces.nodes[f];
      const P normal =
          cross(sub(r.points[n[1]], r.points[n[0]]), sub(r.points[n[2]], r.points[n[0]]));
      EXPECT_GT(dot(normal, sub(r.points[n[0]], centre)), 0)
          << cell_type_name(r.type) << " face " << f;
    }
  }
}

}  // namespace
}  // namespace voxmesh::mesh
