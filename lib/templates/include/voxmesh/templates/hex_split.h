// Conforming tetrahedra from a hexahedral pre-mesh (the structured meniscus sweep, the
// cartilage layer mesh): every hexahedron cut into 5 or 6 tetrahedra so that the two
// cells on each shared quad cut it along the same diagonal.
//
// tet5: the central tetrahedron on four alternate corners plus four corner tets. Its
//       face diagonals join the corners of one colour of a 2-colouring of the nodes
//       along hex edges (structured grids are bipartite: colour = (i + j + k) mod 2;
//       a closed ring needs an even number of cells around). Each hex puts its central
//       tet on the corners of colour 1, so neighbours agree on every shared diagonal.
// tet6: Kuhn's split into 6 tets around a body diagonal c - c'. Each quad is cut along
//       the diagonal through its smallest node id (the same rule from both sides, so
//       conforming); each hex then needs a corner c whose three faces are cut through c
//       and whose opposite corner c' has the same for its three faces. With node ids
//       increasing along each grid direction (and reversed at a ring's seam) that
//       corner always exists: it is the lowest corner of the hex (Kuhn/Freudenthal).
//
// Node order of the tets follows the hex's orientation (mesh/cell_type.h), so positive
// hexahedra give positive tetrahedra. Points, point data, node sets and label names are
// kept; cell data is repeated per tet; each face set entry (hex, local face) becomes the
// two boundary triangles that cover that quad.
#pragma once

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_mesher.h"

namespace voxmesh::templates {

// `type` kTet5 or kTet6 (kHex returns the mesh unchanged). Errors: kInvalidArgument when
// a cell is not a hexahedron, when tet5 finds the node graph not bipartite, or when tet6
// finds a hex whose face diagonals admit no Kuhn split (naming the cell).
Result<mesh::Mesh> split_hexahedra(const mesh::Mesh& hexes, voxel::ElementType type);

// Hexahedra as tools that cut them into tets see them: meshio users and the shared
// referee cut every hex into the 5 tets with the central tet on local corners 1, 3, 4, 6,
// whose face diagonals join those corners. On a warped boundary quad (the meniscus'
// femoral face, a curved surface) the diagonal that bulges outward puts that view's tets
// beyond the quad, where the referee finds "boundary faces inside the mesh". Of each hex's
// two numberings a quarter turn apart about its local z axis (both positive; they swap
// the two diagonal classes), the one is kept whose view cuts the hex's warped boundary
// faces along their inward diagonals (a vote when faces disagree; the voxel path does the
// same, brick_mesher.h). Face set entries follow the renumbering. Returns the number of
// boundary faces still cut along the outward diagonal (0 for the sweep: each of its hexes
// has at most one warped boundary face). kInvalidArgument when a cell is not a hex.
Result<std::int64_t> align_hex_numbering(mesh::Mesh* hexes);

}  // namespace voxmesh::templates
