// Abaqus input (.inp): the mesh part of a model, read by Abaqus, CalculiX (ccx), meshio.
//
//   *HEADING                                names the frame of the coordinates (LPS/RAS)
//   *NODE                                   1-based ids, shortest round-trip doubles
//   *ELEMENT, TYPE=C3D8, ELSET=LABEL_<n>    one block per (label, type), ascending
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
#include <string>

#include "mesh_writers.h"

namespace voxmesh::io {
Status write_abaqus_mesh(const mesh::Mesh& m, const std::string& path,
                         const MeshWriteOptions& options) {
  const CellGroups grouped = group_cells(m, GroupBy::kLabelThenType);
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    out.text("*HEADING\nvoxmesh: ");
    out.integer(m.num_points());
    out.text(" nodes, ");
    out.integer(m.num_cells());
    out.text(" elements, one ELSET LABEL_<n> per label, coordinates in mm, frame ");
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

    for (const CellGroup& g : grouped.groups) {
      out.text("*ELEMENT, TYPE=");
      out.text(mesh::cell_info(g.type).abaqus_name);
      out.text(", ELSET=LABEL_");
      out.integer(g.label);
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
    return Status::ok();
  });
}

}  // namespace voxmesh::io
