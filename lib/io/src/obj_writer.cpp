// Wavefront OBJ (.obj, ASCII): surface meshes for viewers, Blender, MeshLab, libigl.
//
//   # voxmesh: <n> vertices, <m> faces, mm, frame LPS   (a comment: the frame, not read)
//   v x y z                 one per point, shortest round-trip doubles
//   g label_<n>             one group per label, ascending
//   f a b c [d]             1-based vertex ids; triangles, then quads, in cell order
//
// Faces keep the cell's node order, so their winding (counter-clockwise seen from the
// side the normal (p1-p0) x (p2-p0) points to) is the mesh's. OBJ has no per-vertex or
// per-face attribute arrays beyond normals and texture coordinates: attributes are not
// written. Volume cells are refused: OBJ faces are polygons, extract the boundary first.
#include <string>

#include "mesh_writers.h"

namespace voxmesh::io {

Status write_obj_mesh(const mesh::Mesh& m, const std::string& path,
                      const MeshWriteOptions& options) {
  const std::int64_t volume_cell = first_cell_of_dimension(m, 3);
  if (volume_cell >= 0) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         "cannot write " + path +
                             ": OBJ holds surface faces (triangles, quads) only, but cell " +
                             std::to_string(volume_cell) + " is a " +
                             mesh::cell_type_name(m.cell_type(volume_cell)) +
                             " (a volume cell); write its boundary surface instead");
  }
  const CellGroups grouped = group_cells(m, GroupBy::kLabelThenType);
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    out.text("# voxmesh: ");
    out.integer(m.num_points());
    out.text(" vertices, ");
    out.integer(m.num_cells());
    out.text(" faces, one group label_<n> per label, coordinates in mm, frame ");
    out.text(frame_record(pts.frame()));
    out.ch('\n');
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      const double* x = pts.point(p);
      out.text("v ");
      out.real(x[0]);
      out.ch(' ');
      out.real(x[1]);
      out.ch(' ');
      out.real(x[2]);
      out.ch('\n');
    }
    for (std::size_t g = 0; g < grouped.groups.size(); ++g) {
      const CellGroup& group = grouped.groups[g];
      // Groups come by label, then type: a new label starts a new OBJ group.
      if (g == 0 || grouped.groups[g - 1].label != group.label) {
        out.text("g label_");
        out.integer(group.label);
        out.ch('\n');
      }
      const int k = mesh::num_cell_nodes(group.type);
      for (std::int64_t i = group.begin; i < group.end; ++i) {
        const Index* nodes = m.cell_nodes(grouped.order[static_cast<std::size_t>(i)]);
        out.ch('f');
        for (int j = 0; j < k; ++j) {
          out.ch(' ');
          out.integer(std::int64_t{nodes[j]} + 1);
        }
        out.ch('\n');
      }
    }
    return Status::ok();
  });
}

}  // namespace voxmesh::io
