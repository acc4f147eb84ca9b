// Stages 2-3 of a fit: registration of the template's signed distance map (FIXED image)
// onto the patient's (MOVING image), so that the transform maps template points onto the
// patient (ITK maps fixed-space points to moving-space points; references.md).
//
//   init        candidate linear maps, each scored by the mean squares on the fixed grid:
//               the centres of mass matched with no rotation (templates are authored in
//               a scanner-like frame, and a distal femur's principal axes are nearly
//               degenerate: pymskt's femur, the template's own source, came out rotated
//               at Dice 0.77 from them, 0.87 unrotated); the principal axes of the two
//               masks (distance < 0), whose sign ambiguities give the 4 proper-rotation
//               candidates R = V_patient S V_template^T, S = diag(+-1, +-1, +-1),
//               det S = 1; and the caller's own (a parent bone's map, an earlier pass).
//               The rigid stage runs from the best `rigid_candidates` of them and keeps
//               the lowest mean squares.
//   rigid       VersorRigid3DTransform     } ITK v4 (ImageRegistrationMethodv4), mean
//   similarity  Similarity3DTransform      } squares of the two distance maps,
//   affine      AffineTransform            } RegularStepGradientDescentOptimizerv4 with
//                                            RegistrationParameterScalesFromPhysicalShift,
//                                            multi-resolution shrink + Gaussian smoothing
//   bspline     BSplineTransform (cubic) with BSplineTransformParametersAdaptor refinement,
//               on top of the affine (moving initial transform), regular-step descent.
//
// Never worse: a stage after which the masks' Dice (on the fixed grid) is lower than before it
// is undone (its RegistrationStage says so in `stop`), so a thin structure a stage slides
// off keeps the better start.
//
// The composite map is x -> A * b(x) + t, b the B-spline (identity when not run), (A, t)
// the last linear stage.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fit/node_mapping.h"
#include "voxmesh/fit/registration_images.h"

namespace voxmesh::fit {

// A start for the registration: x -> matrix * x + offset (template mm -> patient mm).
struct LinearCandidate {
  std::string name;
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

struct RegistrationOptions {
  // Moments init: the centres candidate, plus the 4 principal-axes candidates when
  // principal_axes (see above). false for both: only `candidates`.
  bool centres = true;
  bool principal_axes = true;
  // The caller's own starts, scored with the others (names as given).
  std::vector<LinearCandidate> candidates;
  // The rigid stage runs from this many of the best-scored candidates (>= 1); the one
  // with the lowest mean squares after it is kept. Each costs one rigid stage (1-2 s for a
  // femur).
  int rigid_candidates = 3;
  bool rigid = true, similarity = true, affine = true, bspline = true;  // stages to run

  // Linear stages (rigid, similarity, affine): one multi-resolution schedule. Shrink
  // factors per level (finest last, >= 1) and the Gaussian smoothing sigma (mm) per level
  // (same count).
  std::vector<int> linear_shrink = {4, 2, 1};
  std::vector<double> linear_smoothing_mm = {2.0, 1.0, 0.0};
  int linear_iterations = 100;        // per level, >= 1
  double linear_learning_rate = 1.0;  // largest physical shift (mm) of the first step, > 0
  double linear_min_step = 0.01;      // stop when the step shrinks below this (mm), > 0

  // B-spline stage: control-point mesh spacing (mm) at the first level; each of the
  // bspline_shrink.size() levels halves it (mesh size doubled by the adaptor). Optimiser:
  // RegularStepGradientDescentOptimizerv4, unit scales, first step one voxel, stops below
  // 1% of it (GradientDescentOptimizerv4 with the learning rate re-estimated every step
  // cost 170 ms per iteration on a 60^3 grid; estimated once per level it diverged).
  // Measured on the 0.5 mm phantom knee, seed 1 (Dice of the masks after the affine ->
  // after the B-spline, time of the B-spline stage on the shared 2-core machine):
  //   femur (0.81 mm grid):  40 mm: 0.965 -> 0.988, 7-17 s;  20 mm: 0.970 -> 0.995, 49 s
  //   medial meniscus (0.5 mm grid): 40 mm: -> 0.83 (1 mm grid);  20 mm: 0.875 -> 0.914,
  //   8 s;  10 mm, 100 iterations: -> 0.935, 41 s
  // 20 mm is the default; callers short of time may use 40 mm for bones.
  double bspline_grid_mm = 20.0;
  std::vector<int> bspline_shrink = {2, 1};
  std::vector<double> bspline_smoothing_mm = {1.0, 0.0};
  int bspline_iterations = 50;  // per level, >= 1

  // Metric sampling: fraction (0, 1] of the fixed voxels sampled (random, `seed`), at
  // every level. Only points with |fixed distance| <= band_mm count (0: no band): far
  // from the surface a distance map only says "move towards it".
  double sampling = 0.2;
  // The same for the B-spline stage: ITK's v4 metrics evaluate the B-spline's Jacobian as
  // a dense 3 x (all parameters) matrix per sample, so its cost is samples x parameters.
  double bspline_sampling = 0.02;
  // band_mm: measured on the blob of the tests scaled by 1.15 (similarity only): no band
  // s = 1.108, 5 mm 1.138, and with scale_rounds = 2: 5 mm 1.1455 (a band of 0.5-1 mm
  // lets the template collapse onto one surface point: scale 0.002 seen).
  double band_mm = 5;
  // Similarity and affine stages run this many rounds, the patient's distance divided by the
  // scale det(A)^(1/3) of the previous estimate before each (distances scale with the shape:
  // without it the far field biases the scale towards 1, measured s = 1.07 for a true 1.15).
  // The B-spline stage sees the affine's scale. In [1, 10].
  int scale_rounds = 2;
  std::uint32_t seed = 1;
  int threads = 0;  // ITK work units; 0: all cores

  // Half-spaces of the fixed (template) space left out of the metric and the Dice: fixed
  // points x with normal . x > offset. A first pass of a bone with an open end leaves out
  // its shaft's end, whose length the patient's image decides (fit_structure.h).
  struct HalfSpace {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0;
  };
  std::vector<HalfSpace> ignore;

  // Template and patient masks whose volumes differ by more than this factor (either way):
  // kInvalidArgument "... differ too much in size ...", a wrong label or template (a
  // meniscus onto a femur is 40x). > 1.
  double max_volume_ratio = 5;
  // Starts whose masks' Dice is below this come last, whatever their mean squares; when
  // every start is below it: kInvalidArgument "template and segmentation do not overlap
  // after initialisation (Dice ...)". In [0, 1].
  double min_initial_dice = 0.05;
  Status validate() const;  // kInvalidArgument, the message names the field
};

struct RegistrationStage {
  std::string name;                            // "init", "rigid", "similarity", "affine", "bspline"
  double metric_before = 0, metric_after = 0;  // mean squares (mm^2) of F - (M / s) o T
  // on the fixed grid (all of it, subsampled to <= 1.5 M voxels), s the linear scale
  double dice_after = 0;  // Dice of the two masks (distance < 0) on the fixed grid after it
  int iterations = 0;     // summed over the levels
  double seconds = 0;
  std::string stop;  // optimiser's stop condition (last level)
};

// The composite map template -> patient. Immutable; map() is safe to call from many
// threads at once.
class RegistrationTransform {
 public:
  class Impl;
  explicit RegistrationTransform(std::unique_ptr<const Impl> impl);
  ~RegistrationTransform();
  RegistrationTransform(const RegistrationTransform&) = delete;
  RegistrationTransform& operator=(const RegistrationTransform&) = delete;

  // A purely linear map x -> matrix * x + offset (tests, pipelines without registration).
  static std::shared_ptr<const RegistrationTransform> linear(const Eigen::Matrix3d& matrix,
                                                             const Eigen::Vector3d& offset);

  Eigen::Vector3d map(const Eigen::Vector3d& x) const;  // mm, LPS -> mm, LPS
  const Eigen::Matrix3d& linear_matrix() const;         // A
  const Eigen::Vector3d& linear_offset() const;         // t
  bool has_bspline() const;

 private:
  std::unique_ptr<const Impl> impl_;
};

struct RegistrationResult {
  std::shared_ptr<const RegistrationTransform> transform;
  PointMapFunction point_map() const;  // holds the shared_ptr
  std::vector<RegistrationStage> stages;
  std::string initial_candidate;  // the start kept: "S=diag(+1,-1,-1)", "centres", a caller's
  double seconds = 0;
  nlohmann::json to_json() const;  // stages, candidate, linear map, options used
  nlohmann::json options;          // the options used (filled by register_template)
};

// Errors: kInvalidArgument for options or images without an inside voxel or without
// overlap after initialisation; kInternal for ITK exceptions (the reason quoted).
Result<RegistrationResult> register_template(const RegistrationImages& images,
                                             const RegistrationOptions& options = {});

}  // namespace voxmesh::fit
