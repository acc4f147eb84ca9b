// The sets a solver deck needs around a mesh of a label image: tissue names, the outer
// surface of each label, the faces of the image box, and (with separation) both sides of
// every separated interface. Names and their meaning: mesh/separate.h, and below.
#pragma once

#include <cstdint>

#include "voxmesh/image/geometry.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::pipeline {

// Node sets XMIN, XMAX, YMIN, YMAX, ZMIN, ZMAX: the mesh nodes on the faces of the image's
// index box (continuous index -1/2 or size - 1/2 along that axis, within 1e-6 voxels), so
// for oblique images too: XMIN is the face of the first index along the image's first axis,
// not a physical plane x = const. Node shifting keeps border nodes in their plane, so
// shifted meshes have the same sets. Empty sets are not added (a tissue that does not
// reach a face). Returns how many sets were added.
int add_box_node_sets(mesh::Mesh& mesh, const image::ImageGeometry& geometry);

}  // namespace voxmesh::pipeline
