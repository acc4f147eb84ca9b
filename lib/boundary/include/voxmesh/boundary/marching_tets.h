// Multi-material marching tetrahedra: a tetrahedral background mesh whose nodes carry
// labels (node colouring) is cut along the material interfaces, so that every output
// tetrahedron lies in one material and interfaces run between cut points instead of
// along the background's faces (vgrid's marching tetrahedra, for any number of labels).
//
// Points of a cut tet (local numbering):
//   0-3    its nodes;
//   4-9    edge points, one on each edge whose ends carry different labels, at the
//          fraction the caller gives (edges 01 02 03 12 13 23);
//   10-13  face points, on faces whose three nodes carry three labels (face opposite
//          node i): the mean of the face's edge points, kept inside the face;
//   14     a cell point, for the cone decomposition below: the mean of the tet's edge
//          and face points, kept inside the tet.
//
//        3                      a tet with labels A A B B (2 vs 2): the interface is
//       /|\                     the quad of the edge points on 02 03 12 13; each side
//      / | \                    is a prism, split into 3 tets.
//     0--|--2                   A A A B (1 vs 3): the lone node's corner tet and a
//      \ | /                    prism (the side beyond the plane of three edge points).
//       \|/                     3 or 4 labels (or a prism whose split fails): cone
//        1                      from the cell point over each face's triangles.
//
// Conformity: a face is triangulated from its own data only (labels, edge and face
// points, their ids and positions), so the two tets sharing it agree:
//   1 label:  the face itself;
//   2 labels: the lone node's triangle, and the quad of the other two nodes split along
//             its shorter diagonal (ties: the one through the smaller id); a diagonal is
//             forced where a snapped edge point would leave three corners on a line;
//   3 labels: six triangles, each node's quad split along the node-face point diagonal.
// Prisms use these quad diagonals; the 2-vs-2 interface quad lies inside the tet, so its
// shorter diagonal is tried first and then the other. When the three diagonals of a prism
// turn cyclically or a prism tet comes out with non-positive volume, the tet is
// decomposed as a cone instead, which is valid for any face triangulation.
// Orientation comes from the combinatorics (edge points at midpoints, face and cell
// points at centroids, where every decomposition is valid), never from the possibly
// degenerate positions.
//
// Warping (sliver control, as in isosurface stuffing and lattice cleaving): a node with
// a cut closer than `snap` (fraction of the edge) moves onto the nearest such cut, and
// the cuts on its edges towards that cut's label move onto the node (cuts towards other
// labels stay, so a one-voxel layer between two tissues is not pinched). A node warps
// only when (1) the move keeps it on every image-border plane it lies on (node_planes),
// (2) every tet around it keeps a quarter of its lattice volume, (3) its connected
// component of same-label nodes keeps another node that has not warped, so no component
// of any label is lost. Cuts between nodes that did not warp are clamped to
// [snap, 1 - snap]. Tets that then repeat a node vanish.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::boundary {

// The smallest dihedral angle measured on adversarial input at the default snap (random
// labels on every node of Kuhn and five-tet cube blocks, fractions at the snap limits:
// 1.82 and 1.96 degrees over 2000 blocks each; test_marching_tets.cpp). Images give far
// better: 7.5 degrees on the 2 mm sphere phantom. Measured, not proved.
inline constexpr double kMarchingAdversarialMinDihedralDeg = 1.5;

struct MarchingOptions {
  // Warp threshold, fraction of an edge, in [0, 0.45] (0: no warping; cuts at exactly 0
  // or 1 then sit on the node). Measured on the 2 mm sphere phantom (min dihedral, tets
  // below 10 degrees): 0.2: 4.2, 22935; 0.25: 5.7, 1815; 0.3: 7.5, 2097; 0.35: 4.0, 3670.
  double snap = 0.3;
  // Face and cell points: each barycentric coordinate at least this (then renormalised),
  // so they stay inside their face or tet; in (0, 0.25]. On the 2 mm phantom 0.1 left
  // 22935 tets below 10 degrees at snap 0.2, 0.2 left 4032 and 0.25 2844.
  double interior_floor = 0.25;
  Status validate() const;
};

// The edges of the tets whose two nodes carry different labels: (a, b) with a < b,
// ascending and unique. `node_labels`: #points.
std::vector<std::array<Index, 2>> find_cut_edges(const mesh::Mesh& tets,
                                                 const std::vector<Label>& node_labels);

struct MarchingReport {
  std::int64_t input_tets = 0;
  std::array<std::int64_t, 5> tets_by_labels{};  // input tets by distinct labels (1-4)
  std::int64_t cut_edges = 0;
  std::int64_t warped_nodes = 0;  // nodes moved onto a cut (see MarchingOptions::snap)
  std::int64_t snapped_cuts = 0;  // edge points on a node (the warped nodes' edges)
  std::int64_t clamped_cuts = 0;  // cuts moved to [snap, 1 - snap] (their node could not warp)
  std::int64_t face_points = 0, cell_points = 0;
  std::int64_t cone_tets = 0;        // tets decomposed as cones (3-4 labels, failed prisms)
  std::int64_t prism_fallbacks = 0;  // of those: 2-label tets whose prism split failed
  std::int64_t degenerate_tets = 0;  // output tets of zero volume with distinct nodes (bug)
  std::int64_t output_tets = 0;      // labelled tets kept (label 0 is dropped)
};

struct MarchingResult {
  // Tetrahedra of the nonzero labels. Points: the used input nodes in their order, then
  // the new points (edge, face, cell points) in that order; unused nodes are dropped.
  mesh::Mesh mesh;
  // Per output point: its input node, or -1 for a new point.
  std::vector<Index> input_node;
  MarchingReport report;
};

// `tets`: tetrahedra (positively oriented), points #points x 3 in any frame (the
// positions of new points are interpolated in it); `node_labels`: #points;
// `cut_edges`: find_cut_edges(tets, node_labels); `fractions`: per cut edge, where the
// interface crosses it, from its first node (0) to its second (1); `node_planes`: empty,
// or per node a bit mask of the image-border planes it lies on (bit 2a: low side of axis
// a, bit 2a+1: high side), which warping keeps it on.
// kInvalidArgument for a mesh that is not all tets, sizes that do not match or a
// fraction outside [0, 1]; kTooLarge when the points exceed 32-bit ids.
Result<MarchingResult> march_tetrahedra(const mesh::Mesh& tets,
                                        const std::vector<Label>& node_labels,
                                        const std::vector<std::array<Index, 2>>& cut_edges,
                                        const std::vector<double>& fractions,
                                        const MarchingOptions& options = {},
                                        const std::vector<std::uint8_t>& node_planes = {});

}  // namespace voxmesh::boundary
