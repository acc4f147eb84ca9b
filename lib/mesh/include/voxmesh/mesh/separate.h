// Separate parts for contact: labels that touch share their interface nodes (one body);
// separating an interface gives each side its own copies of those nodes, so each label is
// a body of its own that a solver ties or puts in contact. Also the face and node sets a
// solver deck needs for that and for boundary conditions (names in sets.h's model).
//
// Set names (upper case; <A> is the label's name from Mesh::label_names, else LABEL_<n>):
//   S_<A>_<B>    faces of A's cells that face B across a separated interface (outward
//                from A); S_<B>_<A> the same faces seen from B.
//   S_<A>_OUTER  faces of A's cells on the mesh boundary (facing background or nothing).
//   N_...        a node set beside each face set: the nodes of its faces.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::mesh {

struct SeparateOptions {
  // Every interface between two different labels (--separate-all) ...
  bool all = false;
  // ... or only these unordered label pairs (--separate 5:1,6:2).
  std::vector<std::pair<Label, Label>> pairs;
  bool enabled() const { return all || !pairs.empty(); }
  // kInvalidArgument for a pair of one label twice, label 0 (background) in a pair, or
  // both `all` and `pairs`.
  Status validate() const;
  bool separates(Label a, Label b) const;
};

struct SeparateReport {
  std::int64_t nodes_added = 0;  // copies made (#points after - before)
  // Nodes kept shared although two of their labels are separated: a third label at the
  // node, not separated from either, joins them (e.g. on a curve where three labels
  // meet and only one of the pairs is separated).
  std::int64_t nodes_kept_joined = 0;
  std::int64_t interface_faces = 0;  // faces between separated labels (each once)
};

// The name a set uses for `label`: Mesh::label_names, else "LABEL_<n>".
std::string label_set_name(const Mesh& mesh, Label label);

// Duplicates the nodes on separated interfaces. At each node, the labels of its cells are
// grouped: two labels stay in one group unless they are separated, and groups join
// through any label they share (transitively). Each group gets its own copy of the node
// (the group with the smallest label is the first; each copy, with the point and its
// point attributes, is numbered right after its original and the following nodes move
// up, so slice order and bandwidth survive), so every label's own cells keep exactly
// their connectivity: each label is closed and conforming on its own, volumes unchanged.
// Before duplicating, adds the face sets S_<A>_<B> and S_<B>_<A> of every separated
// pair that touches (the face on both sides); node sets with a node get its copies too.
// Cell ids do not change.
Result<SeparateReport> separate_labels(Mesh& mesh, const SeparateOptions& options);

// Adds face set S_<A>_OUTER for every label with boundary faces (faces of one cell) -
// call before separate_labels, which turns separated interfaces into boundary faces.
void add_outer_face_sets(Mesh& mesh);

// For every face set named S_<x>, sets the node set N_<x> to the nodes of its faces
// (replacing one of that name): call after the node ids are final for the copies
// (after separate_labels), before renumbering (which carries node sets).
void add_face_set_node_sets(Mesh& mesh);

}  // namespace voxmesh::mesh
