// Versions of the libraries the io module was built with, for `voxmesh --version`.
#pragma once

#include <string>

namespace voxmesh::io {

// "ITK 5.2.1, VTK 9.1.0": the versions of the headers the io module was compiled with.
std::string library_versions();

}  // namespace voxmesh::io
