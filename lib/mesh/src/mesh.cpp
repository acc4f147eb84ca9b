#include "voxmesh/mesh/mesh.h"

#include <algorithm>
#include <set>
#include <string>
#include <utility>

namespace voxmesh::mesh {

void Mesh::set_uniform(CellType t) {
  uniform_type = t;
  cell_types.clear();
  offsets.clear();
  connectivity.clear();
  labels.clear();
  cell_data.clear();
}

void Mesh::add_cell(CellType t, const Index* nodes, Label label) {
  if (labels.empty() && !uniform_type && cell_types.empty()) uniform_type = t;
  if (uniform_type && *uniform_type != t) {
    // Switch to mixed storage: materialise types and offsets of existing cells.
    CellType old = *uniform_type;
    int n = num_cell_nodes(old);
    cell_types.assign(labels.size(), old);
    offsets.resize(labels.size() + 1);
    for (std::size_t c = 0; c <= labels.size(); ++c) offsets[c] = static_cast<std::int64_t>(c) * n;
    uniform_type.reset();
  }
  connectivity.insert(connectivity.end(), nodes, nodes + num_cell_nodes(t));
  labels.push_back(label);
  if (!uniform_type) {
    if (offsets.empty()) offsets.push_back(0);
    cell_types.push_back(t);
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
}

std::int64_t Mesh::count_cells(CellType t) const {
  if (uniform_type) return *uniform_type == t ? num_cells() : 0;
  std::int64_t n = 0;
  for (CellType c : cell_types) n += (c == t);
  return n;
}

int Mesh::dimension() const {
  if (num_cells() == 0) return 0;
  if (uniform_type) return cell_dimension(*uniform_type);
  int d = 0;
  for (CellType c : cell_types) d = std::max(d, cell_dimension(c));
  return d;
}

namespace {

Status invalid(const std::string& what) { return Status::error(ErrorCode::kInvalidArgument, what); }

Status check_attributes(const AttributeSet& set, std::int64_t count, const char* kind) {
  std::set<std::string> names;
  for (const Attribute& a : set) {
    if (a.name.empty()) return invalid(std::string(kind) + " attribute without a name");
    if (!names.insert(a.name).second) {
      return invalid(std::string(kind) + " attribute '" + a.name + "' appears twice");
    }
    if (a.components < 1) {
      return invalid(std::string(kind) + " attribute '" + a.name + "' has " +
                     std::to_string(a.components) + " components");
    }
    const bool real = a.type == AttributeType::kFloat64;
    if (!(real ? a.integer.empty() : a.real.empty())) {
      return invalid(std::string(kind) + " attribute '" + a.name + "' holds values of two types");
    }
    if (a.size() != count * a.components) {
      return invalid(std::string(kind) + " attribute '" + a.name + "' has " +
                     std::to_string(a.size()) + " values, expected " + std::to_string(count) +
                     " x " + std::to_string(a.components));
    }
  }
  return Status::ok();
}

Status check_sets(const Mesh& m) {
  for (const auto& [label, name] : m.label_names) {
    if (auto s = validate_label_name(name); !s) {
      return invalid("name of label " + std::to_string(label) + ": " + s.message());
    }
  }
  std::set<std::string> names;
  for (const NodeSet& set : m.node_sets) {
    if (set.name.empty() || !names.insert(set.name).second) {
      return invalid("node set name '" + set.name + "' is empty or appears twice");
    }
    for (std::size_t i = 0; i < set.nodes.size(); ++i) {
      if (set.nodes[i] < 0 || set.nodes[i] >= m.num_points() ||
          (i > 0 && set.nodes[i] <= set.nodes[i - 1])) {
        return invalid("node set '" + set.name + "' holds node ids out of range or out of order");
      }
    }
  }
  names.clear();
  for (const FaceSet& set : m.face_sets) {
    if (set.name.empty() || !names.insert(set.name).second) {
      return invalid("face set name '" + set.name + "' is empty or appears twice");
    }
    for (std::size_t i = 0; i < set.faces.size(); ++i) {
      const CellFace& f = set.faces[i];
      const bool in_range = f.cell >= 0 && f.cell < m.num_cells() && f.local >= 0 &&
                            f.local < cell_info(m.cell_type(f.cell)).num_faces;
      const bool ascending =
          i == 0 || std::make_pair(set.faces[i - 1].cell, set.faces[i - 1].local) <
                        std::make_pair(f.cell, f.local);
      if (!in_range || !ascending) {
        return invalid("face set '" + set.name +
                       "' holds faces out of range, of 2-D cells or out of order");
      }
    }
  }
  return Status::ok();
}

}  // namespace

Status validate_label_name(const std::string& name) {
  if (name.empty() || name.size() > 64) {
    return invalid("a tissue name takes 1 to 64 characters, got '" + name + "'");
  }
  for (char c : name) {
    if (c < 0x20 || c > 0x7e || c == '"') {
      return invalid("tissue name '" + name +
                     "' holds a character other than printable ASCII (or a double quote)");
    }
  }
  return Status::ok();
}

Status Mesh::check_invariants() const {
  const std::int64_t n = num_cells();
  if (points.size() % 3 != 0) return invalid("mesh points size is not a multiple of 3");
  if (uniform_type) {
    if (!is_known_cell_type(static_cast<int>(*uniform_type))) {
      return invalid("uniform mesh has an unknown cell type");
    }
    if (!cell_types.empty() || !offsets.empty()) {
      return invalid("uniform mesh must not carry cell_types or offsets");
    }
    if (static_cast<std::int64_t>(connectivity.size()) != n * num_cell_nodes(*uniform_type)) {
      return invalid("connectivity size does not match #cells x nodes per cell");
    }
  } else {
    if (static_cast<std::int64_t>(cell_types.size()) != n ||
        static_cast<std::int64_t>(offsets.size()) != n + 1 || offsets[0] != 0 ||
        offsets[n] != static_cast<std::int64_t>(connectivity.size())) {
      return invalid(
          "mixed mesh needs #cells types and #cells+1 offsets ending at the connectivity size");
    }
    for (std::int64_t c = 0; c < n; ++c) {
      const int t = static_cast<int>(cell_types[c]);
      if (!is_known_cell_type(t) || offsets[c + 1] - offsets[c] != num_cell_nodes(cell_types[c])) {
        return invalid("cell " + std::to_string(c) +
                       " has an unknown type or a size that does not match its type");
      }
    }
  }
  if (num_points() > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge, "mesh has " + std::to_string(num_points()) +
                                                   " points; node ids take at most " +
                                                   std::to_string(kMaxIndex));
  }
  // One branch-free pass: any id outside [0, #points) sets the flag.
  const auto np = static_cast<std::uint32_t>(num_points());
  bool bad = false;
  for (Index id : connectivity) bad |= static_cast<std::uint32_t>(id) >= np;
  if (bad) {
    return invalid("connectivity refers to a node id outside [0, " + std::to_string(np) + ")");
  }
  VOXMESH_RETURN_IF_ERROR(check_attributes(point_data, num_points(), "point"));
  VOXMESH_RETURN_IF_ERROR(check_attributes(cell_data, n, "cell"));
  VOXMESH_RETURN_IF_ERROR(check_sets(*this));
  return Status::ok();
}

}  // namespace voxmesh::mesh
