// The synthetic knee: a label image with known ground truth, built from the default knee
// templates (templates/default_right_knee.json) by
//
//  1. perturbing each template's shape parameters (shape_parameters / set_shape_parameters,
//     parameters.h) within realistic ranges: every length x (1 + U(-f, f)) with
//     f = length_fraction (default 10 %), every angle (keys containing "deg") + U(-a, a)
//     degrees with a = angle_deg (default 5), clamped to the parameter's bounds and
//     re-validated; a draw the template refuses is redrawn (after 5 refusals at half the
//     ranges, ...; after 20 the template keeps its defaults, recorded in the truth). A
//     cartilage's copy of its bone follows the perturbed bone (the interface stays exact);
//  2. assembling them as in a knee (the seating rule, below), so that no two solids
//     overlap;
//  3. a random rigid pose of the whole knee: rotation by an angle U(0, max_rotation_deg)
//     about a uniformly random axis through the knee's centre, then a translation of
//     length U(0, max_translation_mm) in a uniformly random direction; `side left` is
//     the right knee mirrored through its sagittal plane (the plane through the knee's
//     centre normal to the medial-lateral axis: the lateral -> medial meniscus centre
//     direction, made perpendicular to the proximal axis), so the frames become
//     left-handed and the labels are unchanged: a left phantom is exactly the mirror of
//     the right phantom of the same seed;
//  4. a smooth invertible random deformation (deformation.h) with bounded displacement
//     gradient, stored as the map phantom -> template space, so that
//  5. voxelisation is exact: voxel centre x gets the label of the posed template solid
//     containing x + d(x) (background if none); a sample inside two solids is counted
//     per label pair (the overlap check; the seating makes it zero).
//
// Seating rule (step 2). Proximal axis a = the tibia's frame w (else the mean of the
// menisci's ring axes). Along every line parallel to a through a grid of spacing
// seat_column_mm (on the plane normal to a): the lowest point of the upper solid and the
// highest point of the lower group are found by stepping (step 0.25 mm) and bisection
// (1e-5 mm). Each meniscus is translated along a so that on every line its lowest point
// lies `gap_mm` above the highest point of the tibia and tibial cartilages; then the femur
// with the femoral cartilage is translated along a so that its lowest point lies `gap_mm`
// above the highest point of tibia, tibial cartilages and menisci. Both moves may go up
// (an overlap resolved) or down (a gap closed): the joint is always in contact up to the
// gap. If the final voxel sampling still finds an overlap (the lines sample the surfaces
// every seat_column_mm only), the seating is redone with the gap doubled, up to 3 times.
//
// Deterministic per seed: one std::mt19937_64 seeded with `seed`, drawn in a fixed order
// (templates in file order, their parameters in order, pose, deformation), mapped to
// doubles by rng_uniform (deformation.h); the voxel loop is parallel but each voxel is
// computed independently and the counts are integer sums.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/templates/deformation.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

struct KneePhantomOptions {
  // A knee/template file, or a directory holding default_right_knee.json.
  std::string templates;
  std::uint64_t seed = 1;
  enum class Side { kRight, kLeft };
  Side side = Side::kRight;
  double voxel_mm = 0.5;  // isotropic voxel edge, > 0
  // Perturbation ranges (step 1).
  double length_fraction = 0.10;  // in [0, 0.5)
  double angle_deg = 5;           // in [0, 45]
  // Seating (step 2).
  double gap_mm = 0.25;          // > 0
  double seat_column_mm = 0.75;  // > 0
  // Pose (step 3).
  double max_rotation_deg = 15;    // in [0, 180]
  double max_translation_mm = 10;  // >= 0
  // Deformation (step 4).
  DeformationOptions deformation;
  // Voxel grid: the posed solids' bounding box grown by the displacement bound and this
  // margin (mm, >= 0).
  double margin_mm = 2;
  // Largest grid accepted (voxels); larger is kTooLarge with the size in the message.
  std::int64_t max_voxels = std::int64_t(1) << 31;
  Status validate() const;
};

struct LabelPairOverlap {
  Label first = 0, second = 0;  // first < second
  std::int64_t voxels = 0;
};

struct KneePhantom {
  image::LabelImage image;
  // The perturbed, assembled templates before the pose (template space).
  std::vector<Template> assembled;
  // The same after the pose (and mirror): the solids whose deformation the image shows.
  // Label at x = the posed template containing deformation.to_template(x).
  std::vector<Template> posed;
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();  // assembled -> posed
  Deformation deformation;                             // phantom -> posed space
  std::map<Label, std::int64_t> voxel_counts;          // labels present (no background)
  std::vector<LabelPairOverlap> overlaps;              // pairs with > 0 voxels
  std::int64_t overlap_voxels = 0;                     // voxels inside >= 2 solids
  // Everything above (except the image) and the options, seed, label map, per-label
  // volumes (mm^3), the perturbation draws and the seating shifts, as JSON.
  nlohmann::json truth;
};

// kFileNotFound / kInvalidArgument (templates), kInvalidArgument (options), kTooLarge.
Result<KneePhantom> make_knee_phantom(const KneePhantomOptions& options,
                                      const ProgressCallback& progress = {});

// The templates of a truth JSON (`key`: "templates", the posed ones, or
// "assembled_templates"), as parse_template reads them. The truth is self-contained: a
// cartilage's "bone" there is the inline JSON of its (perturbed, posed) bone rather than
// a file name; it is parsed from a temporary file (the cartilage parser reads bones from
// files) and the result is the cartilage on exactly that bone.
Result<std::vector<Template>> truth_templates(const nlohmann::json& truth,
                                              const std::string& key = "templates");

// The label of every template type in the pymskt layout the defaults use (for messages
// and tests): 1 femoral cartilage, 2 medial tibial cartilage, 3 lateral tibial cartilage,
// 5 femur, 6 tibia, 9 lateral meniscus, 10 medial meniscus.
const std::map<Label, std::string>& knee_label_layout();

}  // namespace voxmesh::templates
