// The first nodes or cells that break an invariant, with where they are, so that a
// failed check says which elements to look at (in text and JSON alike).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/mesh/mesh.h"

namespace voxmesh::validate {

// How many offenders of each kind a report lists (their total is counted separately).
inline constexpr int kMaxOffenders = 5;

// A node (position: its coordinates) or a cell (position: the mean of its nodes), mm in
// the mesh's frame (LPS). Node ids outside the mesh contribute nothing to a centroid.
struct Offender {
  std::int64_t id = 0;
  std::array<double, 3> position{};
};

// One failed invariant: what it is, how many nodes or cells break it, and the first of them.
struct Finding {
  std::string key;          // the count's name in reports: "unused_nodes", "inverted_cells", ...
  std::string description;  // one line: "3 nodes are used by no cell"
  std::int64_t count = 0;
  bool cells = false;           // offenders are cells (true) or nodes (false)
  std::vector<Offender> first;  // at most kMaxOffenders, ascending id
};

Offender node_offender(const mesh::Mesh& mesh, std::int64_t node);
Offender cell_offender(const mesh::Mesh& mesh, std::int64_t cell);
// The offenders of the kMaxOffenders lowest ids of `ids` (any order, duplicates allowed).
std::vector<Offender> first_offenders(const mesh::Mesh& mesh, std::vector<std::int64_t> ids,
                                      bool cells);
// "cell 12 at (1.5, 2, -3)" / "node 7 at (...)"; ids as in the mesh, 0-based.
std::string describe(const Offender& o, bool cell);

}  // namespace voxmesh::validate
