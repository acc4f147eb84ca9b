// Boundary surfaces of the labels of a volume mesh, as triangles and quads: what contact
// definitions, CAD and rendering take from a volume mesh.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::mesh {

// Cell attribute: the label on the other side of a surface cell (0: outside the mesh).
inline constexpr const char* kOtherLabelAttribute = "other_label";
// Point attribute: the node id in the volume mesh each surface node came from.
inline constexpr const char* kVolumeNodeAttribute = "volume_node";

struct SurfaceOptions {
  std::vector<Label> labels;  // labels whose surfaces to extract; empty: every label
  // false: one closed surface per label, every face oriented outward from its label
  //        (a face between labels A and B appears twice, once for each);
  // true:  every face once: boundary faces outward from their label, and each interface
  //        between two labels once, with the smaller label as the cell label, oriented
  //        outward from it (into the larger), so "tagged with both labels".
  bool interfaces = false;
};

// The surface mesh: triangle and quad cells (their label is the label they bound),
// cell attribute kOtherLabelAttribute, point attribute kVolumeNodeAttribute, only the
// nodes the faces use (increasing volume node id). Cells in face-table order.
// kEmptyLabels when no face is selected; kInvalidArgument for a mesh without volume
// cells.
Result<Mesh> extract_surface(const Mesh& volume, const SurfaceOptions& options = {});

// Per label: is the surface of `label` closed (each edge used equally often in both
// directions, i.e. it bounds a region), and the volume it encloses by the divergence
// theorem, V = 1/3 sum of the flux of x through each face. Quads are treated as
// bilinear patches with 2 x 2 Gauss points, exact for the faces of trilinear
// hexahedra, so the result equals the label's mesh volume. `interfaces`: the surface
// was extracted with SurfaceOptions::interfaces, so a face also bounds its
// kOtherLabelAttribute label, seen from the other side.
// Adds the boundary and interface faces of the volume cells to `mesh` as triangles / quads
// on the same nodes (what SimNIBS and DUNEuro read from a .msh beside the tetrahedra), each
// face once, labelled `tag_offset` + a label: an interface face between labels a and b
// takes the smaller of a and b, an outer face its own label (nested tissues labelled from
// the inside out, as SimNIBS does, so each tissue's outer surface carries its tag).
// Oriented outward from the label it is tagged with. A hex mesh gets quads (its faces),
// a tet mesh triangles. Named labels give their surface tag the name "<name>_surface"
// unless that tag is a volume label itself. Cell attributes are extended with zeros.
// Returns the number of faces added. kInvalidArgument without volume cells or when a tag
// would exceed 65535.
Result<std::int64_t> append_surface_cells(Mesh& mesh, Label tag_offset = 1000);

struct LabelSurface {
  Label label = 0;
  std::int64_t faces = 0;
  bool closed = false;
  std::int64_t open_edges = 0;  // directed edges without a matching reverse
  double enclosed_volume = 0;   // mm^3
};
std::vector<LabelSurface> measure_surfaces(const Mesh& surface, bool interfaces);

}  // namespace voxmesh::mesh
