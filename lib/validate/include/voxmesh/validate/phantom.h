// Analytic phantoms: multi-layer spheres (shared/docs/validation.md).
#pragma once

#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::validate {

struct SpherePhantomOptions {
  // Shell outer radii in mm, strictly increasing; shell k (from 0) gets label k + 1.
  // Default: the 4-shell head, brain / CSF / skull / scalp.
  std::vector<double> radii = {78, 80, 86, 92};
  double voxel_mm = 1.0;   // isotropic voxel edge
  double extent_mm = 200;  // cube edge; the sphere centre is the cube centre (0, 0, 0)
  Status validate() const;
};

// Each voxel is labelled by its centre: label k + 1 where R_{k-1} <= r < R_k, else 0.
// The physical centre of the spheres is the origin (0, 0, 0), LPS.
// kInvalidArgument for bad radii/voxel/extent; kTooLarge beyond 2^31 voxels.
Result<image::LabelImage> make_sphere_phantom(const SpherePhantomOptions& options);

}  // namespace voxmesh::validate
