// Conforming elements from a BrickGrid: one hexahedron, five or six tetrahedra per
// meshed brick. Elements are emitted brick by brick in slice order (z, y, x).
//
// tet5: the brick is cut into a central tetrahedron on four alternate corners and four
//       corner tetrahedra. Bricks with odd (i + j + k) use the mirror-image split, so
//       every face diagonal joins two lattice nodes of odd (li + lj + lk): shared faces
//       of neighbouring bricks are split the same way (conforming).
// tet6: Kuhn (Freudenthal) split: six tetrahedra around the diagonal c0-c6; every face
//       diagonal runs from the face's lowest to its highest corner, so translates match.
//
// Orientation: elements are positive in voxel-corner index space; when the image frame
// is mirrored (det of direction * spacing < 0) the node order is flipped so volumes
// stay positive in physical space.
#pragma once

#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::voxel {

// How a brick becomes elements; one table row each.
enum class ElementType { kHex, kTet5, kTet6 };

struct ElementTypeInfo {
  ElementType type;
  const char* name;     // as the CLI spells it
  mesh::CellType cell;  // the cells it emits
  int per_brick;        // cells per brick
};
inline constexpr ElementTypeInfo kElementTypes[] = {
    {ElementType::kHex, "hex", mesh::CellType::kHexahedron, 1},
    {ElementType::kTet5, "tet5", mesh::CellType::kTetrahedron, 5},
    {ElementType::kTet6, "tet6", mesh::CellType::kTetrahedron, 6},
};
constexpr const ElementTypeInfo& element_info(ElementType t) {
  return kElementTypes[static_cast<int>(t)];
}
constexpr const char* element_type_name(ElementType t) { return element_info(t).name; }
constexpr int elements_per_brick(ElementType t) { return element_info(t).per_brick; }
constexpr mesh::CellType element_cell_type(ElementType t) { return element_info(t).cell; }
// Parses "hex", "tet5", "tet6"; kInvalidArgument otherwise.
Result<ElementType> parse_element_type(const std::string& name);

// Cells and labels of the mesh (mesh.points is left empty: nodes are `lattice`).
// kTooLarge when the connectivity would overflow.
// `nodes_moved`: the lattice positions were shifted, so hexahedra choose their numbering
// from the warp of their boundary faces (see below); otherwise every face is planar and
// the default numbering is kept without looking.
Result<mesh::Mesh> emit_brick_elements(const BrickGrid& grid, const LatticeNodes& lattice,
                                       ElementType type, bool nodes_moved);

// Hexahedra: of the two equivalent numberings of each brick, the one is chosen whose
// common 5-tet decomposition (central tet on local corners 1, 3, 4, 6: what meshio
// users and our referee cut hexes into) splits each warped boundary face along its
// inward diagonal, so that piecewise-linear views of the mesh show no overlap with the
// outside. Unshifted bricks keep the default numbering.
//
// Nodes of warped boundary faces whose brick had to choose against them (faces of one
// brick voting for both diagonal classes), ascending. The pipeline puts these nodes
// back to their unshifted positions until none is left.
std::vector<Index> hex_split_conflict_nodes(const BrickGrid& grid, const LatticeNodes& lattice);

}  // namespace voxmesh::voxel
