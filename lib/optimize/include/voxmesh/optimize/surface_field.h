// Implicit surfaces that boundary and interface nodes are held on while the optimiser
// moves them: a field phi (mm, distance-like: |grad phi| close to 1 near its zero set)
// whose zero set is the surface. The optimiser adds the residual w phi(x) / h for each
// node on the surface and projects such nodes onto phi = 0 at the end (optimize.h).
//
// Fields evaluate in double with an exact gradient (analytic, or the cell-wise gradient of
// trilinear interpolation), so the surface residual is an analytic cost function whose
// derivatives ceres::GradientChecker verifies like the AutoDiff element costs.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "voxmesh/image/scalar_image.h"

namespace voxmesh::optimize {

class SurfaceField {
 public:
  virtual ~SurfaceField() = default;
  // phi at the physical point `x` (3 values, mm, LPS) and, when `gradient` is not null,
  // its gradient there (3 values).
  virtual double value(const double* x, double* gradient) const = 0;
  // What the field is, for reports ("sphere r=80 mm", "labels 1|2 of head.nii.gz").
  virtual std::string description() const = 0;
};

// |x - centre| - radius: negative inside. The gradient at the centre is taken as +x.
std::shared_ptr<const SurfaceField> sphere_field(const Eigen::Vector3d& centre, double radius);

// n . (x - point) with the unit normal n (normalised here): negative behind the plane.
std::shared_ptr<const SurfaceField> plane_field(const Eigen::Vector3d& point,
                                                const Eigen::Vector3d& normal);

// Trilinear interpolation of a field sampled at the voxel centres of `image` (the image is
// shared, so the field keeps it alive). Outside the grid's box of voxel centres the value
// of the nearest point in the box, with zero gradient along the clamped axes.
std::shared_ptr<const SurfaceField> image_field(std::shared_ptr<const image::ScalarImage> image,
                                                std::string description);

}  // namespace voxmesh::optimize
