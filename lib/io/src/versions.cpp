#include "voxmesh/io/versions.h"

#include <itkVersion.h>
#include <vtkVersionMacros.h>

namespace voxmesh::io {

std::string library_versions() {
  // The compile-time strings: what the file formats were built against, which is what a
  // bug report needs (the shared libraries loaded must match them anyway).
  return std::string("ITK ") + ITK_VERSION + ", VTK " + VTK_VERSION;
}

}  // namespace voxmesh::io
