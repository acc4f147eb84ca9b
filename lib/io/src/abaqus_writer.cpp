// Abaqus input (.inp): the mesh part of a model, read by Abaqus, CalculiX (ccx), meshio.
//
//   *HEADING                                names the frame of the coordinates (LPS/RAS)
//   *NODE                                   1-based ids, shortest round-trip doubles
//   ** voxmesh label <n> <NAME>             before each label's first block (a comment:
//                                           what a reader maps back to labels)
//   *ELEMENT, TYPE=C3D8, ELSET=<NAME>       one block per (label, type), ascending
//   *NSET, NSET=<SET>                       each node set of the mesh, 16 ids a line
//   *SURFACE, NAME=<SET>, TYPE=ELEMENT      each face set: "element id, S<k>" lines
//
// Names: the label's name (Mesh::label_names), else LABEL_<n>; node and face set names
// as the mesh holds them (mesh/separate.h: N_<A>_<B>, S_<A>_OUTER, XMIN, ...), all made
// Abaqus labels: upper case, every character outside A-Z 0-9 _ replaced by '_', "L_" put
// before a name that does not start with a letter, at most 80 characters. Two labels or
// two sets whose names become the same label are refused (kInvalidArgument) rather than
// merged. Face ids S<k> come from the cell table (cell_info(type).abaqus_faces).
//
// Element types come from the cell table: C3D4, C3D8, C3D6, C3D5 for volume cells, S3 and
// S4 (shells) for triangles and quads; a model using the shells needs a *SHELL SECTION
// for their sets. Attributes are not written (an input deck has no generic place for
// per-node or per-element values).
//
// Element ids are the cell index + 1, so ids keep the mesh's cell order although the
// blocks group cells by label. A label with cells of two types gets two *ELEMENT blocks
// naming the same ELSET; Abaqus and CalculiX add both blocks to that one set.
//
// Node order: Abaqus numbers C3D4 / C3D8 / C3D5 like VTK's tetra / hexahedron / pyramid:
// the first face (1-2-3, 1-2-3-4) runs counter-clockwise seen from the rest of the
// element, then the opposite node(s). C3D6 does the same with its first triangle, which
// VTK's wedge winds the other way; wedges go through fe_node_order. The CalculiX tests
// run tets, hexes and wedges (ccx stops on a nonpositive Jacobian). CalculiX has no
// pyramid: C3D5 is read by Abaqus only.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "mesh_writers.h"

namespace voxmesh::io {

std::string abaqus_label(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool alnum = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    out += alnum ? static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c) : '_';
  }
  if (out.empty() || !(out[0] >= 'A' && out[0] <= 'Z')) out = "L_" + out;
  if (out.size() > 80) out.resize(80);
  return out;
}

namespace {

std::string element_set_name(const mesh::Mesh& m, Label label) {
  const auto it = m.label_names.find(label);
  return it != m.label_names.end() ? abaqus_label(it->second) : "LABEL_" + std::to_string(label);
}

// kInvalidArgument when two of `names` (what `what` lists) are the same Abaqus label.
Status check_unique(const std::vector<std::pair<std::string, std::string>>& names, const char* what,
                    const std::string& path) {
  std::map<std::string, std::string> seen;
  for (const auto& [label, original] : names) {
    auto [it, fresh] = seen.emplace(label, original);
    if (!fresh) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "cannot write " + path + ": " + what + " '" + it->second + "' and '" +
                               original + "' both become the Abaqus name " + label);
    }
  }
  return Status::ok();
}

}  // namespace

Status write_abaqus_mesh(const mesh::Mesh& m, const std::string& path,
                         const MeshWriteOptions& options) {
  const CellGroups grouped = group_cells(m, GroupBy::kLabelThenType);
  std::vector<std::pair<std::string, std::string>> names;
  std::set<Label> labels;
  for (const CellGroup& g : grouped.groups) {
    if (labels.insert(g.label).second) {
      const auto it = m.label_names.find(g.label);
      names.emplace_back(element_set_name(m, g.label), it != m.label_names.end()
                                                           ? it->second
                                                           : "LABEL_" + std::to_string(g.label));
    }
  }
  VOXMESH_RETURN_IF_ERROR(check_unique(names, "tissue names", path));
  names.clear();
  for (const mesh::NodeSet& s : m.node_sets) names.emplace_back(abaqus_label(s.name), s.name);
  VOXMESH_RETURN_IF_ERROR(check_unique(names, "node sets", path));
  names.clear();
  for (const mesh::FaceSet& s : m.face_sets) names.emplace_back(abaqus_label(s.name), s.name);
  VOXMESH_RETURN_IF_ERROR(check_unique(names, "surfaces", path));
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    out.text("*HEADING\nvoxmesh: ");
    out.integer(m.num_points());
    out.text(" nodes, ");
    out.integer(m.num_cells());
    out.text(" elements, one ELSET per label, coordinates in mm, frame ");
    out.text(frame_record(pts.frame()));
    out.ch('\n');

    out.text("*NODE\n");
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      const double* x = pts.point(p);
      out.integer(p + 1);
      out.text(", ");
      out.real(x[0]);
      out.text(", ");
      out.real(x[1]);
      out.text(", ");
      out.real(x[2]);
      out.ch('\n');
    }

    bool first_group = true;
    Label previous = 0;
    for (const CellGroup& g : grouped.groups) {
      const std::string set = element_set_name(m, g.label);
      if (first_group || g.label != previous) {
        out.text("** voxmesh label ");
        out.integer(g.label);
        out.ch(' ');
        out.text(set);
        out.ch('\n');
      }
      first_group = false;
      previous = g.label;
      out.text("*ELEMENT, TYPE=");
      out.text(mesh::cell_info(g.type).abaqus_name);
      out.text(", ELSET=");
      out.text(set);
      out.ch('\n');
      const int k = mesh::num_cell_nodes(g.type);
      const int* order = mesh::cell_info(g.type).fe_order;
      for (std::int64_t i = g.begin; i < g.end; ++i) {
        const Index c = grouped.order[static_cast<std::size_t>(i)];
        const Index* nodes = m.cell_nodes(c);
        out.integer(std::int64_t{c} + 1);
        for (int j = 0; j < k; ++j) {  // at most 9 entries: within Abaqus' 16 per line
          out.text(", ");
          out.integer(std::int64_t{nodes[order[j]]} + 1);
        }
        out.ch('\n');
      }
    }

    for (const mesh::NodeSet& set : m.node_sets) {
      if (set.nodes.empty()) continue;  // an empty *NSET is an input error for ccx
      out.text("*NSET, NSET=");
      out.text(abaqus_label(set.name));
      out.ch('\n');
      for (std::size_t i = 0; i < set.nodes.size(); ++i) {
        out.integer(std::int64_t{set.nodes[i]} + 1);
        out.text(i + 1 == set.nodes.size() || i % 16 == 15 ? "\n" : ", ");
      }
    }
    for (const mesh::FaceSet& set : m.face_sets) {
      if (set.faces.empty()) continue;
      out.text("*SURFACE, NAME=");
      out.text(abaqus_label(set.name));
      out.text(", TYPE=ELEMENT\n");
      for (const mesh::CellFace& f : set.faces) {
        out.integer(std::int64_t{f.cell} + 1);
        out.text(", S");
        out.integer(mesh::cell_info(m.cell_type(f.cell)).abaqus_faces[f.local]);
        out.ch('\n');
      }
    }
    return Status::ok();
  });
}

}  // namespace voxmesh::io
