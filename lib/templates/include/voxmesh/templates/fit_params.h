// Fitting a template's own shape parameters plus a rigid (or similarity) pose to one
// segmented structure, with Ceres: how the default templates are authored from a real
// knee and how a user makes a template of their own anatomy.
//
// Meniscus (meniscus.h): the unknowns are the 13 shape parameters (Theta and the a, b, c
// of r_inner, r_outer, h_inner, h_outer) and the pose, world = o + t + s R(omega) F q, with
// q the local point, F the start frame's axes, o its origin, omega an angle-axis rotation,
// t a translation and s a uniform scale (held at 1 for kRigid). Residual families, each
// normalised to a mean so that their weights do not depend on the sample counts:
//   1. template -> segmentation: at fixed parametric points (tau, rho, eta) on the six
//      surface parts (femoral, tibial, inner and outer rims, both horns), the signed
//      distance map of the segmentation (distance_map.h), interpolated trilinearly with
//      the derivative flowing through the weights (trilinear.h): the template surface is
//      pulled onto the segmentation's surface.
//   2. segmentation -> template: at boundary points of the segmentation (centres of the
//      voxel faces between the label and the rest), the template's own signed distance
//      in its cross-section (exact inside, from the trapezoid's edge lines; the angular
//      distance to the horn planes beyond them): every part of the structure is pulled
//      under the template, which family 1 alone does not ask for (a template that covers
//      half of a structure with its surface on the structure's surface has no residual).
//   3. validity: at 16 angles in [0, Theta], penalties when r_outer - r_inner, h_outer or
//      h_inner approach their limits (Ceres has only box bounds; Theta gets those).
// Families 1 and 2 have a Cauchy loss of scale loss_scale_mm: outliers of the
// segmentation (a stray voxel island, a horn attachment) do not drag the template.
//
// Initialisation: from the structure's centroid and principal axes (ring axis = smallest
// variance, oriented as the start template's w; the template's own major in-plane axis
// turned onto each of +-e_major and +-e_middle of the structure: 4 candidates), radii and
// heights scaled so the template's second moments match the structure's, plus the start
// template as it is; each candidate gets a short solve, the lowest cost is solved to the
// end.
//
// Report: Dice of the fitted template voxelised on the segmentation's own grid (voxel
// centre inside, exact inside test) and the symmetric surface distance (template surface
// samples in the segmentation's distance map, segmentation boundary points in the
// voxelised template's distance map: mean, RMS, max in mm).
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

struct FitParamsOptions {
  enum class Pose {
    kRigid,       // rotation + translation (default: for the meniscus a uniform scale is
                  // the same as scaling the 12 length coefficients, so it adds nothing
                  // but a gauge freedom)
    kSimilarity,  // + a uniform scale s in [0.5, 2], folded into the lengths at the end;
                  // r_outer's a is then held during the solve (the scale carries the
                  // size), else the scale and the lengths would trade off freely
  };
  Pose pose = Pose::kRigid;
  // Ceres iterations of the final solve (each start candidate gets at most 20). >= 1.
  int max_iterations = 100;
  // Scale of the Cauchy loss (mm); 0: the segmentation's largest voxel spacing. >= 0.
  double loss_scale_mm = 0;
  // Template surface samples: angular samples along the ring, and samples across each
  // face (radial on the femoral and tibial faces, height on the rims, both on the horns).
  int angular_samples = 72;  // >= 4
  int section_samples = 8;   // >= 2
  // Segmentation boundary points used in residual family 2 (a deterministic, evenly
  // strided subset of all boundary face centres); 0: family 2 off.
  int boundary_points = 4000;
  // Weight of family 2 relative to family 1 (>= 0).
  double boundary_weight = 1.0;
  // Try the principal-axes candidates (else only the start template as it is).
  bool initialise_from_segmentation = true;
  // Margin of the distance map beyond the structure (mm, distance_map.h).
  double margin_mm = 6.0;
  int threads = 1;  // Ceres threads, >= 1
  // The generic path (every template type through shape_parameters/transformed/make_shape:
  // rigid pose, residuals = the template's level() at the boundary points, central numeric
  // derivatives, no principal-axes candidates) also for types with an analytic one (the
  // meniscus): for tests. Types other than the meniscus always take it.
  bool generic = false;
  // kInvalidArgument naming the option.
  Status validate() const;
};

struct SurfaceDistance {
  double mean = 0, rms = 0, max = 0;  // mm
  long long count = 0;                // points measured (both directions)
};

struct FitParamsResult {
  Template fitted;          // same type, name and label as the start; frame and parameters fitted
  double dice = 0;          // against the segmentation's label, on its grid
  double initial_dice = 0;  // of the chosen start candidate before the solve
  SurfaceDistance distance;
  long long segmentation_voxels = 0, template_voxels = 0;  // the two sets Dice compares
  int iterations = 0;                                      // of all solves
  std::string termination;                  // Ceres' termination type of the final solve
  std::string candidate;                    // the start candidate chosen ("start", "+major", ...)
  double initial_cost = 0, final_cost = 0;  // of the final solve
  double seconds = 0;                       // the whole fit, measurement included
  double scale = 1;                         // similarity: the fitted uniform scale
};

// Fits `start` (its parameters and frame are the initial guess) to the voxels of `seg`
// holding `label`. The meniscus takes the path described above; every other type the
// generic one (FitParamsOptions::generic), which starts from `start` as it is. Errors:
// kEmptyLabels when the label is absent; kInvalidArgument for bad options; kInternal when
// the fitted parameters fail validation (the message says which).
Result<FitParamsResult> fit_template_parameters(const Template& start, const image::LabelImage& seg,
                                                Label label, const FitParamsOptions& options = {});

}  // namespace voxmesh::templates
