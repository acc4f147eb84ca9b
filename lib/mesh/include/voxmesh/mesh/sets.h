// Named groups a solver deck refers to: tissue names per label, node sets and sets of
// element faces. Carried by every mesh operation (permute, extract, separate) and
// written by the formats that can hold them (see io/mesh_io.h): what boundary
// conditions, loads, ties and contact pairs are defined on without a script.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"

namespace voxmesh::mesh {

// Tissue names by label ("scalp" for 1). Labels without a name are written as
// LABEL_<n> / label_<n>, as before names existed.
using LabelNames = std::map<Label, std::string>;

// kInvalidArgument unless `name` is 1..64 printable ASCII characters without a double
// quote (Gmsh and VTK keep names as given; Abaqus upper-cases them, see io).
Status validate_label_name(const std::string& name);

// A face of a 3-D cell: local face `local` (an index into cell_info(type).faces) of cell
// `cell`, oriented outward from that cell.
struct CellFace {
  Index cell = 0;
  std::int8_t local = 0;
  bool operator==(const CellFace& o) const { return cell == o.cell && local == o.local; }
};

// Nodes by id, ascending and unique.
struct NodeSet {
  std::string name;
  std::vector<Index> nodes;
};

// Element faces (an Abaqus *SURFACE, TYPE=ELEMENT), ascending by (cell, local).
struct FaceSet {
  std::string name;
  std::vector<CellFace> faces;
};

}  // namespace voxmesh::mesh
