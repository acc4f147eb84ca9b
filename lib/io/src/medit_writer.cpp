// MEDIT / Gamma mesh (.mesh, ASCII), read by MMG, FreeFem++, Gmsh, meshio.
//
//   MeshVersionFormatted 2        version 2: coordinates are doubles
//   Dimension 3
//   Vertices    n, then "x y z 0"
//   Tetrahedra  n, then "v1 v2 v3 v4 ref"   (ref = label; 1-based vertex ids)
//   Hexahedra / Prisms / Pyramids likewise; Triangles / Quadrilaterals "v1 v2 v3 [v4] ref"
//   End
//
// No frame record and no attributes: the format has neither (solution values go to
// separate .sol files, which voxmesh does not write).
//
// Each section lists its cells in mesh order; a mixed mesh's cells are regrouped by type,
// which the format requires.
//
// Node order and orientation: MMG and FreeFem++ call a tetrahedron positive when
// det(v2-v1, v3-v1, v4-v1) > 0 (MMG's oriented volume, "orvol", which it reorients when
// negative) - the same sign as VTK's positive tet, so vertices go out unpermuted.
// Hexahedra and pyramids follow VTK's numbering (bottom quad counter-clockwise seen from
// the top / apex, then the rest). Prisms are written as Gmsh and meshio read them, first
// triangle counter-clockwise seen from the second: VTK's wedge is wound the other way, so
// wedges go through fe_node_order. The tests check every sign with `gmsh -check`.
#include <string>

#include "mesh_writers.h"

namespace voxmesh::io {
Status write_medit_mesh(const mesh::Mesh& m, const std::string& path,
                        const MeshWriteOptions& options) {
  const CellGroups grouped = group_cells(m, GroupBy::kType);
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    out.text("MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n");
    out.integer(m.num_points());
    out.ch('\n');
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      const double* x = pts.point(p);
      out.real(x[0]);
      out.ch(' ');
      out.real(x[1]);
      out.ch(' ');
      out.real(x[2]);
      out.text(" 0\n");
    }
    for (const CellGroup& g : grouped.groups) {
      out.ch('\n');
      out.text(mesh::cell_info(g.type).medit_section);
      out.ch('\n');
      out.integer(g.end - g.begin);
      out.ch('\n');
      const int k = mesh::num_cell_nodes(g.type);
      const int* order = mesh::cell_info(g.type).fe_order;
      for (std::int64_t i = g.begin; i < g.end; ++i) {
        const Index c = grouped.order[static_cast<std::size_t>(i)];
        const Index* nodes = m.cell_nodes(c);
        for (int j = 0; j < k; ++j) {
          out.integer(std::int64_t{nodes[order[j]]} + 1);
          out.ch(' ');
        }
        out.integer(m.labels[c]);
        out.ch('\n');
      }
    }
    out.text("\nEnd\n");
    return Status::ok();
  });
}

}  // namespace voxmesh::io
