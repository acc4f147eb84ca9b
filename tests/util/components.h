// Connected components of labels, in images and in meshes: what marching tetrahedra and
// the sliver repair must not lose.
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::testutil {

// Connected components of each label (voxels joined across faces): the component id of
// every voxel (-1 for background) and their count.
std::pair<std::vector<int>, int> image_components(const image::LabelImage& img);

// Connected components per label of the mesh: tets joined by shared nodes.
std::map<Label, int> mesh_components(const mesh::Mesh& m);

// Image components (face-connected) without a tet of their label whose centroid lies in
// one of their voxels or next to one (26-neighbourhood): components the mesh lost.
int lost_components(const mesh::Mesh& m, const image::LabelImage& img);

}  // namespace voxmesh::testutil
