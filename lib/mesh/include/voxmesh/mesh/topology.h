// Mesh topology: node-to-cell incidence, the distinct faces of the volume cells with the
// one or two cells they bound, boundary and interface faces, edges, the node graph (for
// renumbering) and the dual graph over shared faces (for partitioning).
//
// Everything is computed node by node (a face or edge belongs to its smallest node id),
// in parallel, with results placed by prefix sums: the output is the same for every
// thread count. Memory, for a tet mesh of C cells and N nodes:
//   incidence   4 C x 4 bytes + 8 N bytes
//   all faces   about 2 C x 12 bytes (FaceSelection::kAll)
//   boundary    12 bytes per boundary face only (kBoundary: interior faces are counted,
//               never stored), so conformity checks and surfaces of a 240 M-tet head
//               need the incidence (about 4 GB) and little else.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::mesh {

// Node -> incident cells, CSR: the cells of node p are cells[start[p] .. start[p+1]),
// ascending.
struct NodeCells {
  std::vector<std::int64_t> start;  // #points + 1
  std::vector<Index> cells;         // sum of cell sizes
  std::int64_t degree(Index p) const { return start[p + 1] - start[p]; }
  const Index* begin(Index p) const { return cells.data() + start[p]; }
  const Index* end(Index p) const { return cells.data() + start[p + 1]; }
};
// Needs #cells <= kMaxIndex (cell ids are 32-bit here, as in every file format).
NodeCells node_cells(const Mesh& mesh);

// A face of a volume cell, by reference: local face `local[s]` of cell `cell[s]`. The
// face's orientation is outward from cell[0]; cell[1] is -1 on the boundary.
struct Face {
  Index cell[2];
  std::int8_t local[2];
  bool boundary() const { return cell[1] < 0; }
};

enum class FaceSelection {
  kAll,                  // every distinct face
  kBoundary,             // faces of one cell only
  kBoundaryAndInterface  // and faces whose two cells have different labels
};

struct FaceTable {
  std::vector<Face> faces;            // the selected faces, by (smallest node id, sorted node ids)
  std::int64_t num_faces = 0;         // distinct faces of the mesh, selected or not
  std::int64_t num_boundary = 0;      // faces of one cell
  std::int64_t num_interface = 0;     // faces of two cells with different labels
  std::int64_t overshared = 0;        // node sets shared by 3+ faces (never stored)
  std::int64_t misoriented = 0;       // two cells give a face the same orientation
  std::int64_t degenerate_cells = 0;  // a cell repeats a node (its faces are skipped)
};

// Faces of the 3-D cells (2-D cells have none). Cells repeating a node are counted as
// degenerate and left out. `incidence` must be node_cells(mesh).
FaceTable build_faces(const Mesh& mesh, const NodeCells& incidence,
                      FaceSelection selection = FaceSelection::kAll);

// Node ids of a face, counter-clockwise seen from outside cell[side] (the reverse
// winding for side 1); a triangle has [3] = -1.
std::array<Index, 4> face_nodes(const Mesh& mesh, const Face& face, int side = 0);
int face_size(const Mesh& mesh, const Face& face);

// Distinct edges (a < b) of all cells, sorted.
std::vector<std::array<Index, 2>> unique_edges(const Mesh& mesh, const NodeCells& incidence);

// A symmetric graph in CSR form: the neighbours of vertex v are
// adjacency[start[v] .. start[v+1]), ascending.
struct Graph {
  std::vector<std::int64_t> start;
  std::vector<Index> adjacency;
  std::int64_t num_vertices() const { return static_cast<std::int64_t>(start.size()) - 1; }
  std::int64_t degree(Index v) const { return start[v + 1] - start[v]; }
};

// Nodes joined by a cell edge (what renumbering for bandwidth works on).
Graph node_graph(const Mesh& mesh, const NodeCells& incidence);
// Cells joined by a shared face (what partitioners work on). `faces` from build_faces
// with FaceSelection::kAll.
Graph dual_graph(const Mesh& mesh, const FaceTable& faces);

}  // namespace voxmesh::mesh
