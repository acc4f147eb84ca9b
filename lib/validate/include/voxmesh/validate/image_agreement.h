// Agreement of a mesh with the label image it was made from.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/validate/offenders.h"

namespace voxmesh::validate {

struct CentroidAgreement {
  std::int64_t cells = 0;
  std::int64_t outside_image = 0;  // centroid maps outside the voxel grid
  std::int64_t wrong_label = 0;    // centroid's voxel has another label
  // The lowest ids (at most kMaxOffenders each) of cells outside / in a wrong voxel.
  std::vector<std::int64_t> first_outside, first_wrong_label;
  bool ok() const { return outside_image == 0 && wrong_label == 0; }
};

// Maps every cell centroid (LPS, as every Mesh) back through the inverse image geometry
// and compares the voxel's label with the cell's (a non-finite centroid counts as
// outside). Holds exactly for e_min = 1 brick
// meshes without node shifting.
CentroidAgreement check_centroid_labels(const mesh::Mesh& mesh, const image::LabelImage& image);

// Per-label mesh volume (mm^3) and image volume (voxel count * voxel volume, mm^3).
struct LabelVolume {
  double mesh = 0;
  double image = 0;
};
std::map<Label, LabelVolume> compare_label_volumes(const mesh::Mesh& mesh,
                                                   const image::LabelImage& image);

// Distance of interface nodes from the true sphere radii of a nested-sphere phantom
// (labels 1..N from the inside out, shell k bounded by radii[k - 1]). A node on the
// boundary between labels a < b lies on radius radii[a - 1]; nodes on the outer
// surface (label N / outside) on radii[N - 1]. Distances in units of `unit_mm`
// (pass the voxel size for voxel units).
struct SphereInterfaceError {
  std::int64_t nodes = 0;
  double mean = 0;
  double rms = 0;
  double max = 0;
};
SphereInterfaceError sphere_interface_error(const mesh::Mesh& mesh, const Eigen::Vector3d& centre,
                                            const std::vector<double>& radii, double unit_mm);

}  // namespace voxmesh::validate
