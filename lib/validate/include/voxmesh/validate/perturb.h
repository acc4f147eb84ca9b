// Random displacement of interior nodes: the tangled test meshes the optimiser's
// acceptance runs start from (issue 8: "interior nodes displaced at random by up to 0.7
// of the element edge").
//
// Movable nodes: used by at least one 3-D cell, all of whose cells carry one label, and
// on no boundary or interface face (mesh::build_faces, kBoundaryAndInterface). Boundary,
// interface, unused nodes and nodes of 2-D cells never move, so the shape and the
// material interfaces of the mesh are untouched.
//
// Each moved node p gets d = r h(p) u, u uniform in the unit ball (rejection sampling
// from the cube), r = `fraction`, h(p) = mean length of the cell edges at p, measured on
// the input (so the order of the nodes does not matter): |d| <= fraction x h(p).
// Deterministic for a seed: one std::mt19937_64 stream drawn node by node in id order, on
// one thread, the same number of draws per movable node whether it is selected or not.
#pragma once

#include <cstdint>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::validate {

struct PerturbOptions {
  // Largest displacement as a fraction of the node's mean edge length; [0, 10].
  double fraction = 0.5;
  // Seed of the std::mt19937_64 stream.
  std::uint64_t seed = 1;
  // Fraction of the movable nodes that are moved, each chosen with this probability;
  // (0, 1]. Small values give meshes with scattered tangled spots: 0.07 at fraction 0.7
  // inverts 1.1 % of the hexahedra of the sphere phantom at 1.5 mm (1 % of moved nodes
  // inverts about 0.14 % of the cells there).
  double node_fraction = 1.0;
  // kInvalidArgument naming the field out of range.
  Status validate() const;
};

struct PerturbReport {
  std::int64_t movable = 0;          // nodes that may move (see above)
  std::int64_t moved = 0;            // nodes displaced
  double max_displacement_mm = 0;    // largest |d|
  double max_relative = 0;           // largest |d| / h(p), <= fraction
  std::int64_t inverted_before = 0;  // quality::find_invalid_cells before
  std::int64_t inverted_after = 0;   // and after (corners and Gauss points)
};

// Moves the movable nodes of `mesh` in place. kInvalidArgument for bad options or a mesh
// without volume cells, kTooLarge beyond 32-bit cell ids; the mesh is unchanged then.
Result<PerturbReport> perturb_interior_nodes(mesh::Mesh& mesh, const PerturbOptions& options);

}  // namespace voxmesh::validate
