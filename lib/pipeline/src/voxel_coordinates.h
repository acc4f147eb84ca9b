// Voxel-corner coordinates to physical space, shared by the producers.
#pragma once

#include <vector>

#include "voxmesh/image/geometry.h"

namespace voxmesh::pipeline::detail {

// Voxel-corner coordinates (continuous index + 1/2), #points x 3, to physical LPS mm, in
// place.
void to_physical(const image::ImageGeometry& g, std::vector<double>& pts);

}  // namespace voxmesh::pipeline::detail
