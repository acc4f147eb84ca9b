// Cell types and their local numbering (VTK's, so writers need no permutation for
// VTK/Gmsh/Abaqus/MEDIT; the ids equal VTK's cell type ids).
//
//   Tetrahedron (10)        Hexahedron (12)
//        3                     7-------6
//       /|\                   /|      /|
//      / | \                 4-------5 |
//     /  |  \                | 3-----|-2
//    0---|---2               |/      |/
//     \  |  /                0-------1
//      \ | /
//        1          positive: (p1-p0) x (p2-p0) . (p3-p0) > 0 for a tet, and
//                   for a hex the corner frames (e.g. p1-p0, p3-p0, p4-p0) right-handed.
//   Wedge (13): triangles 0 1 2 and 3 4 5, with (p1-p0) x (p2-p0) pointing AWAY from the
//   top triangle (VTK's winding; Gmsh, Abaqus and meshio use 0 2 1 3 5 4).
//   Pyramid (14): base 0 1 2 3 with (p1-p0) x (p2-p0) pointing towards the apex 4.
#pragma once

#include <cstdint>

namespace voxmesh::mesh {

enum class CellType : std::uint8_t {
  kTetrahedron = 10,
  kHexahedron = 12,
  kWedge = 13,
  kPyramid = 14,
};

constexpr int num_cell_nodes(CellType t) {
  switch (t) {
    case CellType::kTetrahedron:
      return 4;
    case CellType::kHexahedron:
      return 8;
    case CellType::kWedge:
      return 6;
    case CellType::kPyramid:
      return 5;
  }
  return 0;
}

const char* cell_type_name(CellType t);

// Local faces, outward for a positive cell (quads as 4 nodes, triangles with -1 last).
struct CellFaces {
  int count;
  int nodes[6][4];
};
const CellFaces& cell_faces(CellType t);

// Positively oriented tetrahedra that together cover the cell, for volumes and point
// location: the tet itself; for the hexahedron the 6 Kuhn tets around diagonal 0-6;
// 3 for a wedge; 2 for a pyramid (base split along 0-2).
struct CellTets {
  int count;
  int nodes[6][4];
};
const CellTets& cell_tets(CellType t);

}  // namespace voxmesh::mesh
