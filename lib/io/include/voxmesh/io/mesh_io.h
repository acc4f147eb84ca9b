// Meshes out (and back in, for checking). Format is chosen by extension:
//   .vtu  VTK XML unstructured grid, appended raw binary (via VTK), cell array "label"
//   .vtk  VTK legacy unstructured grid (via VTK), cell array "label"
//   .msh  Gmsh 2.2 (ASCII or binary) or 4.1; labels as physical AND elementary tags
//   .inp  Abaqus input, one element set ELSET=LABEL_<n> per label
//   .mesh MEDIT, references = labels
//   .v    Vista FE mesh (SimBio/FieldTrip layout, see shared/docs/vista-format.md)
// Every writer writes a temporary file beside `path` and renames it on success.
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/image/convention.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {

enum class GmshVersion { k22, k41 };

struct MeshWriteOptions {
  bool binary = true;  // .msh and .vtk: binary (default) or ASCII
  GmshVersion gmsh_version = GmshVersion::k22;
  // Vista only: vgrid's label convention adds 100 to hexahedron labels when true.
  bool vista_hex_label_offset = false;
  // Vista only: voxel size written as the "voxel" attribute (informational).
  double vista_voxel[3] = {1.0, 1.0, 1.0};
  image::Convention frame = image::Convention::kLps;
};

// kUnsupportedFormat for an unknown extension, kIoError when writing fails,
// kTooLarge when a format limit (e.g. Vista ubyte labels) is exceeded.
Status write_mesh(const mesh::Mesh& mesh, const std::string& path,
                  const MeshWriteOptions& options = {});

// kUnsupportedFormat when `path` has no extension write_mesh can write; lets a caller
// refuse a bad output name before any long work.
Status check_mesh_output_path(const std::string& path);

// Reads .vtu, .vtk (VTK) and .v (libvistaio) back, with labels; used by `voxmesh check`.
Result<mesh::Mesh> read_mesh(const std::string& path);

// Lower-case extension including the dot; ".nii.gz"-style double extensions kept.
std::string file_extension(const std::string& path);

}  // namespace voxmesh::io
