// Volume, surface area and bounding box of any Shape by quadrature of the exact solid:
// rays on a fine 2-D grid along each of three orthogonal axes (a fixed oblique frame), exact chord
// intervals (inside/outside changes along the ray located by bisection), so the only error is the
// 2-D quadrature of the chord lengths (O(h^2) in the interior, O(h) at silhouettes with
// cancellation) and the missed features thinner than the march step.
#pragma once

#include <array>
#include <cstdint>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

struct MeasureOptions {
  // Spacing of the ray grid (mm), the same on every axis. 0.2 mm measures a meniscus in
  // well under a second on two cores with volume and area within ~0.1 % (tests).
  double grid_step_mm = 0.2;
  // Largest sampling step along each ray (mm); 0: the grid step. Steps shrink near the
  // boundary (half of |Shape::level|, down to 1/16 of this): intervals of the solid
  // shorter than 1/16 of it along a ray may be missed. This relies on |level| being at
  // most about the distance to the boundary (a signed distance, or a max of distances as
  // the meniscus has); a level that overestimates it only falls back to the full step
  // (intervals shorter than the step may be missed), never to a wrong inside decision.
  double march_step_mm = 0;
  // Bisection stops when the bracket is below this (mm).
  double tolerance_mm = 1e-9;
  // Step of the central differences of Shape::level for the normals (mm).
  double normal_step_mm = 1e-5;
  Status validate() const;
};

struct ShapeMeasures {
  double volume_mm3 = 0;                // mean of the three axes' estimates
  std::array<double, 3> axis_volume{};  // the estimate from the rays of each axis
  double area_mm2 = 0;
  Box bounding_box;            // of the crossings found (tight within the grid step)
  double grid_step_mm = 0;     // the step used
  std::int64_t rays = 0;       // over the three axes
  std::int64_t crossings = 0;  // boundary points located
};

// kInvalidArgument for bad options, kTooLarge when the grid would exceed 2^31 rays per
// axis, kInvalidGeometry when a ray starts inside (bounds() does not contain the solid).
Result<ShapeMeasures> measure_shape(const Shape& shape, const MeasureOptions& options = {});

}  // namespace voxmesh::templates
