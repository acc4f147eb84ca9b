#include "voxmesh/mesh/cell_type.h"

namespace voxmesh::mesh {

const char* cell_type_name(CellType t) {
  switch (t) {
    case CellType::kTetrahedron:
      return "tetra";
    case CellType::kHexahedron:
      return "hexahedron";
    case CellType::kWedge:
      return "wedge";
    case CellType::kPyramid:
      return "pyramid";
  }
  return "unknown";
}

const CellFaces& cell_faces(CellType t) {
  static const CellFaces kTet{4, {{0, 2, 1, -1}, {0, 1, 3, -1}, {1, 2, 3, -1}, {0, 3, 2, -1}}};
  static const CellFaces kHex{
      6, {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};
  // VTK wedge: the normal of (0, 1, 2) by the right-hand rule points away from (3, 4, 5).
  static const CellFaces kWedge{
      5, {{0, 1, 2, -1}, {3, 5, 4, -1}, {0, 3, 4, 1}, {1, 4, 5, 2}, {2, 5, 3, 0}}};
  static const CellFaces kPyramid{
      5, {{0, 3, 2, 1}, {0, 1, 4, -1}, {1, 2, 4, -1}, {2, 3, 4, -1}, {3, 0, 4, -1}}};
  switch (t) {
    case CellType::kTetrahedron:
      return kTet;
    case CellType::kHexahedron:
      return kHex;
    case CellType::kWedge:
      return kWedge;
    case CellType::kPyramid:
      return kPyramid;
  }
  return kTet;
}

const CellTets& cell_tets(CellType t) {
  static const CellTets kTet{1, {{0, 1, 2, 3}}};
  static const CellTets kHex{
      6, {{0, 1, 2, 6}, {0, 5, 1, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 7, 4, 6}}};
  static const CellTets kWedge{3, {{0, 2, 1, 3}, {2, 1, 3, 5}, {1, 3, 5, 4}}};
  static const CellTets kPyramid{2, {{0, 1, 2, 4}, {0, 2, 3, 4}}};
  switch (t) {
    case CellType::kTetrahedron:
      return kTet;
    case CellType::kHexahedron:
      return kHex;
    case CellType::kWedge:
      return kWedge;
    case CellType::kPyramid:
      return kPyramid;
  }
  return kTet;
}

}  // namespace voxmesh::mesh
