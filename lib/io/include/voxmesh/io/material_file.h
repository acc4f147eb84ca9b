// The material file of graded meshes (vgrid's material file, as JSON): the largest cell
// edge per label, in voxels.
//
//   {"e_max": {"1": 8, "3": 1}}
//
// Labels are decimal strings 1..65535; values integers >= 1. Whether a value is e_min
// times a power of two is the caller's check (it knows e_min).
#pragma once

#include <map>
#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"

namespace voxmesh::io {

// kFileNotFound, or kCorruptFile naming the file and the offending entry.
Result<std::map<Label, int>> read_material_file(const std::string& path);

}  // namespace voxmesh::io
