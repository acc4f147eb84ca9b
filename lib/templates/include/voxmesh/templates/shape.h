// Shape: a template solid with an exact inside test, in world coordinates (mm, LPS).
// Everything generic about templates (volume and area by quadrature, voxelisation, the
// phantom's assembly and overlap checks) goes through this interface; each template type
// (meniscus.h, bones.h, cartilage.h) implements it from its parameters.
#pragma once

#include <Eigen/Core>

#include "voxmesh/core/types.h"

namespace voxmesh::templates {

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(0);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(0);
};

class Shape {
 public:
  virtual ~Shape() = default;
  // Exact: the point is in the closed solid (ties on the boundary go either way).
  virtual bool inside(const Eigen::Vector3d& world) const = 0;
  // A continuous function, negative inside, positive outside, zero on the boundary, with
  // a non-vanishing gradient there (a signed distance or a scaled implicit function; mm).
  // Used for surface normals and root finding, never for the inside decision.
  virtual double level(const Eigen::Vector3d& world) const = 0;
  // An axis-aligned world box that contains the whole solid (it may be loose).
  virtual Box bounds() const = 0;
};

}  // namespace voxmesh::templates
