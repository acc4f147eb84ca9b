// Cell types: one constexpr table entry per type holds every fact generic code needs
// (node count, faces, edges, covering tets, file-format ids and node orders). Nothing
// else in the library switches on a cell type: a new type is one entry here.
//
// Local numbering is VTK's (the ids equal VTK's cell type ids), so VTK writers need no
// permutation; `fe_order` gives the order Gmsh, Abaqus and MEDIT expect.
//
//   Triangle (5)   Quad (9)      Tetrahedron (10)        Hexahedron (12)
//     2             3-----2           3                     7-------6
//     |\            |     |          /|\                   /|      /|
//     | \           |     |         / | \                 4-------5 |
//     0--1          0-----1        /  |  \                | 3-----|-2
//                                 0---|---2               |/      |/
//   2-D cells: counter-clockwise   \  |  /                0-------1
//   seen from the side their        \ | /
//   normal (p1-p0) x (p2-p0)          1     positive: (p1-p0) x (p2-p0) . (p3-p0) > 0 for
//   points to.                              a tet; for a hex the corner frames (e.g. p1-p0,
//                                           p3-p0, p4-p0) right-handed.
//   Wedge (13): triangles 0 1 2 and 3 4 5, with (p1-p0) x (p2-p0) pointing AWAY from the
//   top triangle (VTK's winding; Gmsh, Abaqus and meshio use 0 2 1 3 5 4).
//   Pyramid (14): base 0 1 2 3 with (p1-p0) x (p2-p0) pointing towards the apex 4.
#pragma once

#include <array>
#include <cstdint>

namespace voxmesh::mesh {

enum class CellType : std::uint8_t {
  kTriangle = 5,
  kQuad = 9,
  kTetrahedron = 10,
  kHexahedron = 12,
  kWedge = 13,
  kPyramid = 14,
};

constexpr int kMaxCellNodes = 8;
constexpr int kMaxCellFaces = 6;
constexpr int kMaxCellEdges = 12;
constexpr int kMaxCellTets = 6;

// A local face: `size` nodes (3 or 4; the rest -1), counter-clockwise seen from outside.
struct LocalFace {
  int size;
  int nodes[4];
};

struct CellTypeInfo {
  CellType type;
  const char* name;  // meshio's name ("tetra", "hexahedron", ...)
  int dimension;     // 2 (surface cells) or 3 (volume cells)
  int num_nodes;
  // 3-D cells: faces outward for a positive cell. 2-D cells: none (the cell is a face).
  int num_faces;
  LocalFace faces[kMaxCellFaces];
  int num_edges;
  int edges[kMaxCellEdges][2];
  // 3-D cells: positively oriented tetrahedra that together cover the cell, for volumes
  // and point location: the tet itself; the hexahedron's 6 Kuhn tets around diagonal
  // 0-6; 3 for a wedge; 2 for a pyramid (base split along 0-2). 2-D cells: triangles
  // covering the cell (nodes[3] unused), for areas and triangle-only formats (STL).
  int num_tets;
  int tets[kMaxCellTets][4];
  // Corner frames (corner, then three neighbours forming a right-handed frame in a
  // positive cell): the corners where a Jacobian is measured. 2-D cells: none.
  int num_corner_frames;
  int corner_frames[kMaxCellNodes][4];
  // The cell is the trilinear image of the reference cube (isoparametric hexahedron):
  // its Jacobian is also measured at the 2x2x2 Gauss points.
  bool trilinear;
  // File formats.
  int vtk_id;
  int gmsh_id;
  const char* abaqus_name;  // CalculiX reads all but C3D5
  // Abaqus face id (the n of S<n> in *SURFACE, TYPE=ELEMENT) of each local face above.
  // Abaqus numbers faces by its own node order (1-based):
  //   C3D4  S1 1-2-3, S2 1-4-2, S3 2-4-3, S4 3-4-1
  //   C3D8  S1 1-2-3-4, S2 5-8-7-6, S3 1-5-6-2, S4 2-6-7-3, S5 3-7-8-4, S6 4-8-5-1
  //   C3D6  S1 1-2-3, S2 4-6-5, S3 1-4-5-2, S4 2-5-6-3, S5 3-6-4-1
  //   C3D5  S1 1-2-3-4, S2 1-5-2, S3 2-5-3, S4 3-5-4, S5 4-5-1
  // (wedges: through fe_order, so VTK's face 2 (0 3 4 1) is Abaqus' S5). 2-D cells: none.
  int abaqus_faces[kMaxCellFaces];
  const char* medit_section;
  // Node order in Gmsh, Abaqus and MEDIT files as positions into the VTK cell: the
  // same as VTK's except for the wedge, whose first triangle those formats wind towards
  // (3, 4, 5) (meshio converts the same way).
  int fe_order[kMaxCellNodes];
};

inline constexpr CellTypeInfo kCellTypes[] = {
    {/*type=*/CellType::kTriangle,
     /*name=*/"triangle",
     /*dimension=*/2,
     /*num_nodes=*/3,
     /*num_faces=*/0,
     /*faces=*/{},
     /*num_edges=*/3,
     /*edges=*/{{0, 1}, {1, 2}, {2, 0}},
     /*num_tets=*/1,
     /*tets=*/{{0, 1, 2, -1}},
     /*num_corner_frames=*/0,
     /*corner_frames=*/{},
     /*trilinear=*/false,
     /*vtk_id=*/5,
     /*gmsh_id=*/2,
     /*abaqus_name=*/"S3",
     /*abaqus_faces=*/{},
     /*medit_section=*/"Triangles",
     /*fe_order=*/{0, 1, 2}},
    {/*type=*/CellType::kQuad,
     /*name=*/"quad",
     /*dimension=*/2,
     /*num_nodes=*/4,
     /*num_faces=*/0,
     /*faces=*/{},
     /*num_edges=*/4,
     /*edges=*/{{0, 1}, {1, 2}, {2, 3}, {3, 0}},
     /*num_tets=*/2,
     /*tets=*/{{0, 1, 2, -1}, {0, 2, 3, -1}},
     /*num_corner_frames=*/0,
     /*corner_frames=*/{},
     /*trilinear=*/false,
     /*vtk_id=*/9,
     /*gmsh_id=*/3,
     /*abaqus_name=*/"S4",
     /*abaqus_faces=*/{},
     /*medit_section=*/"Quadrilaterals",
     /*fe_order=*/{0, 1, 2, 3}},
    {/*type=*/CellType::kTetrahedron,
     /*name=*/"tetra",
     /*dimension=*/3,
     /*num_nodes=*/4,
     /*num_faces=*/4,
     /*faces=*/{{3, {0, 2, 1, -1}}, {3, {0, 1, 3, -1}}, {3, {1, 2, 3, -1}}, {3, {0, 3, 2, -1}}},
     /*num_edges=*/6,
     /*edges=*/{{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}},
     /*num_tets=*/1,
     /*tets=*/{{0, 1, 2, 3}},
     /*num_corner_frames=*/4,
     /*corner_frames=*/{{0, 1, 2, 3}, {1, 2, 0, 3}, {2, 0, 1, 3}, {3, 0, 2, 1}},
     /*trilinear=*/false,
     /*vtk_id=*/10,
     /*gmsh_id=*/4,
     /*abaqus_name=*/"C3D4",
     /*abaqus_faces=*/{1, 2, 3, 4},
     /*medit_section=*/"Tetrahedra",
     /*fe_order=*/{0, 1, 2, 3}},
    {/*type=*/CellType::kHexahedron,
     /*name=*/"hexahedron",
     /*dimension=*/3,
     /*num_nodes=*/8,
     /*num_faces=*/6,
     /*faces=*/
     {{4, {0, 3, 2, 1}},
      {4, {4, 5, 6, 7}},
      {4, {0, 1, 5, 4}},
      {4, {1, 2, 6, 5}},
      {4, {2, 3, 7, 6}},
      {4, {3, 0, 4, 7}}},
     /*num_edges=*/12,
     /*edges=*/
     {{0, 1},
      {1, 2},
      {2, 3},
      {3, 0},
      {4, 5},
      {5, 6},
      {6, 7},
      {7, 4},
      {0, 4},
      {1, 5},
      {2, 6},
      {3, 7}},
     /*num_tets=*/6,
     /*tets=*/{{0, 1, 2, 6}, {0, 5, 1, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 7, 4, 6}},
     /*num_corner_frames=*/8,
     /*corner_frames=*/
     {{0, 1, 3, 4},
      {1, 2, 0, 5},
      {2, 3, 1, 6},
      {3, 0, 2, 7},
      {4, 7, 5, 0},
      {5, 4, 6, 1},
      {6, 5, 7, 2},
      {7, 6, 4, 3}},
     /*trilinear=*/true,
     /*vtk_id=*/12,
     /*gmsh_id=*/5,
     /*abaqus_name=*/"C3D8",
     /*abaqus_faces=*/{1, 2, 3, 4, 5, 6},
     /*medit_section=*/"Hexahedra",
     /*fe_order=*/{0, 1, 2, 3, 4, 5, 6, 7}},
    // VTK wedge: the normal of (0, 1, 2) by the right-hand rule points away from (3, 4, 5).
    {/*type=*/CellType::kWedge,
     /*name=*/"wedge",
     /*dimension=*/3,
     /*num_nodes=*/6,
     /*num_faces=*/5,
     /*faces=*/
     {{3, {0, 1, 2, -1}},
      {3, {3, 5, 4, -1}},
      {4, {0, 3, 4, 1}},
      {4, {1, 4, 5, 2}},
      {4, {2, 5, 3, 0}}},
     /*num_edges=*/9,
     /*edges=*/{{0, 1}, {1, 2}, {2, 0}, {3, 4}, {4, 5}, {5, 3}, {0, 3}, {1, 4}, {2, 5}},
     /*num_tets=*/3,
     /*tets=*/{{0, 2, 1, 3}, {2, 1, 3, 5}, {1, 3, 5, 4}},
     /*num_corner_frames=*/6,
     /*corner_frames=*/
     {{0, 2, 1, 3}, {1, 0, 2, 4}, {2, 1, 0, 5}, {3, 4, 5, 0}, {4, 5, 3, 1}, {5, 3, 4, 2}},
     /*trilinear=*/false,
     /*vtk_id=*/13,
     /*gmsh_id=*/6,
     /*abaqus_name=*/"C3D6",
     /*abaqus_faces=*/{1, 2, 5, 4, 3},
     /*medit_section=*/"Prisms",
     /*fe_order=*/{0, 2, 1, 3, 5, 4}},
    {/*type=*/CellType::kPyramid,
     /*name=*/"pyramid",
     /*dimension=*/3,
     /*num_nodes=*/5,
     /*num_faces=*/5,
     /*faces=*/
     {{4, {0, 3, 2, 1}},
      {3, {0, 1, 4, -1}},
      {3, {1, 2, 4, -1}},
      {3, {2, 3, 4, -1}},
      {3, {3, 0, 4, -1}}},
     /*num_edges=*/8,
     /*edges=*/{{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}},
     /*num_tets=*/2,
     /*tets=*/{{0, 1, 2, 4}, {0, 2, 3, 4}},
     /*num_corner_frames=*/4,
     /*corner_frames=*/{{0, 1, 3, 4}, {1, 2, 0, 4}, {2, 3, 1, 4}, {3, 0, 2, 4}},
     /*trilinear=*/false,
     /*vtk_id=*/14,
     /*gmsh_id=*/7,
     /*abaqus_name=*/"C3D5",
     /*abaqus_faces=*/{1, 2, 3, 4, 5},
     /*medit_section=*/"Pyramids",
     /*fe_order=*/{0, 1, 2, 3, 4}},
};

inline constexpr int kNumCellTypes = sizeof(kCellTypes) / sizeof(kCellTypes[0]);

namespace detail {
// Position in kCellTypes by VTK id (-1: no such type).
constexpr std::array<int, 16> make_slots() {
  std::array<int, 16> s{};
  for (int& v : s) v = -1;
  for (int i = 0; i < kNumCellTypes; ++i) s[kCellTypes[i].vtk_id] = i;
  return s;
}
inline constexpr std::array<int, 16> kCellTypeSlot = make_slots();
}  // namespace detail

// Dense index of a type in kCellTypes, 0 .. kNumCellTypes-1 (for per-type counters).
constexpr int cell_type_slot(CellType t) {
  return detail::kCellTypeSlot[static_cast<std::uint8_t>(t) & 15];
}
constexpr const CellTypeInfo& cell_info(CellType t) { return kCellTypes[cell_type_slot(t)]; }
constexpr int num_cell_nodes(CellType t) { return cell_info(t).num_nodes; }
constexpr const char* cell_type_name(CellType t) { return cell_info(t).name; }
constexpr int cell_dimension(CellType t) { return cell_info(t).dimension; }

// True when `vtk_id` names a type of the table (for readers validating their input).
constexpr bool is_known_cell_type(int vtk_id) {
  return vtk_id >= 0 && vtk_id < 16 && detail::kCellTypeSlot[vtk_id] >= 0;
}

// The type whose (2-D) cell has `n` nodes: triangle for 3, quad for 4.
constexpr CellType polygon_type(int n) { return n == 3 ? CellType::kTriangle : CellType::kQuad; }

}  // namespace voxmesh::mesh
