// Vista (.v) FE meshes in the SimBio vgrid / FieldTrip layout (shared/docs/vista-format.md),
// implemented in vista_mesh.cpp; write_mesh/read_mesh dispatch here. Written by streaming
// the bytes libvistaio's VistaIOWriteFile would produce (much faster than building its
// graphs), read back through libvistaio.
//
// Layout written (and required when reading):
//   graph 1, vertices:   repn float, nfields 5 = (type 1.0, x, y, z, 0), one node per
//                        mesh point in order (x, y, z in options.frame), no links;
//                        convention: natural, component_interp: vertex,
//                        voxel: "sx sy sz" (options.vista_voxel), frame: LPS or RAS
//   graph 2, primitives: repn long, nfields 9 = (vcnt, id[8]) with 1-based vertex ids and
//                        unused ids 0, no links; matprops: 1 x #cells ubyte image of
//                        element labels; component_interp: primitive,
//                        primitive_interp: volume, implicit_links: true
// Node order within a cell is VTK's (as in mesh/cell_type.h), unpermuted.
//
// Attributes are not written: the layout's optional images (partnode, partelem,
// condtensor) each have one fixed meaning that SimBio/FieldTrip readers rely on, and an
// arbitrary named array has no agreed place there.
#pragma once

#include <optional>
#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {

// Tetrahedra and hexahedra only (kUnsupportedFormat otherwise, naming 2-D cells as
// surface cells the layout cannot hold). Labels are stored as
// ubyte: a label (after adding 100 to hexahedra when options.vista_hex_label_offset is
// set) above 255 is kTooLarge. Coordinates are stored as float32. Atomic.
Status write_vista_mesh(const mesh::Mesh& mesh, const std::string& path,
                        const MeshWriteOptions& options);

// Reads the layout above through libvistaio. Labels are returned as stored (no +100
// convention is undone: the file does not say whether it was applied). One cell type ->
// uniform mesh, else mixed. kCorruptFile for anything inconsistent (truncation, ids out of
// range, a matprops length that does not match, a frame attribute other than LPS/RAS,
// ...). Coordinates come back as stored; `recorded_frame` (when given) receives the vertex
// graph's "frame" attribute, nullopt when there is none. read_mesh converts to LPS.
Result<mesh::Mesh> read_vista_mesh(const std::string& path,
                                   std::optional<image::Convention>* recorded_frame = nullptr);

}  // namespace voxmesh::io
