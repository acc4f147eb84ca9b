// Shape parameters of a template as one flat list (for fitting and perturbing), and moving
// a template by a rigid or similarity transform.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

// One scalar shape parameter: `key` as in the JSON ("angle_deg", "r_inner[1]",
// "condyle_medial.radii[2]"), its value in the JSON's units (mm, degrees; quadratic
// coefficients in mm/rad and mm/rad^2) and plausible bounds for an adult knee (a fit or
// a perturbation stays inside them; validity of the shape is checked separately).
struct ShapeParameter {
  std::string key;
  double value = 0;
  double lower = 0;
  double upper = 0;
};

// The template's shape parameters, frame excluded (the pose is separate). Meniscus: 13,
// in the order of meniscus_parameter_vector but with Theta in degrees:
//   angle_deg, r_inner[0..2], r_outer[0..2], h_inner[0..2], h_outer[0..2].
std::vector<ShapeParameter> shape_parameters(const Template& t);

// Sets the values in the order of shape_parameters(t) and validates the result
// (kInvalidArgument: wrong count, or a degenerate shape; `t` is unchanged then).
Status set_shape_parameters(Template* t, const std::vector<double>& values);

// The template moved by `rigid_or_similarity` (world -> world, x -> s R x + d with R
// orthogonal, s > 0): the frame's origin and axes are moved, and a uniform scale s
// multiplies every length parameter (meniscus: the coefficients of the radii and heights;
// Theta is kept). A reflection (det R < 0) mirrors the frame. The linear part's
// non-similarity component, if any, is dropped: s = |det A|^(1/3), R = the orthogonal
// polar factor of A.
Template transformed(const Template& t, const Eigen::Affine3d& rigid_or_similarity);

}  // namespace voxmesh::templates
