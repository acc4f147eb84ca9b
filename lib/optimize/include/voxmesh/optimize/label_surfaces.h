// Surface fields from a label image, for nodes held on the boundaries and interfaces of
// its labels (`voxmesh improve --surface`, `voxmesh mesh --improve --smooth-surface`).
//
// For a pair (a, b): phi_ab = (d_a - d_b) / 2, where d_x is the signed distance (mm,
// negative inside) to the voxels of label x, smoothed (ITK, see LabelSurfaceOptions).
// Label 0 of a pair stands for "outside the mesh": the voxels holding none of
// `mesh_labels`. Where a and b touch, phi_ab is zero between them and distance-like
// across (the mean of two unit-gradient fields); away from the interface it still points
// towards it, so a node starting a voxel off slides back onto it.
#pragma once

#include <memory>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/optimize/node_constraints.h"
#include "voxmesh/optimize/surface_field.h"

namespace voxmesh::optimize {

// The function each label's surface is taken from before the Gaussian smoothing (the
// default measured better, see smoothing_voxels; the other is kept for comparison).
enum class LabelSurfaceMethod {
  kDistance,   // the face-centred signed Maurer distance (itk/distance_map.h)
  kAntiAlias,  // ITK's AntiAliasBinaryImageFilter level set (Whitaker 2000; RMS 0.01, 50
               // iterations) within 1.5 voxels of its zero, the Maurer distance beyond
};

struct LabelSurfaceOptions {
  LabelSurfaceMethod method = LabelSurfaceMethod::kDistance;
  // Gaussian smoothing (sigma, in voxels of the image along each axis; ITK's recursive
  // Gaussian) of each pair's field (0: the staircase of voxel faces itself). Measured on
  // the sphere phantom (validate/phantom.h, radii 78 80 86 92 mm; the 80 mm shell is one
  // voxel at 2 mm, half a voxel at 4 mm), |phi| in voxels at 1152 points of each true
  // sphere, pairs 1|2 2|3 3|4 at r_a and 0|4 at 92 mm, mean over the pairs / max:
  //                     sigma 0      0.25   0.5    0.75   1      1.5    2
  //   2 mm  distance     .141/.44  .141/.44 .093/.26 .082/.27 .104/.30 .176/.41 .261/.55
  //         anti-alias   .129/.56     -     .141/.48    -     .182/.48 .240/.57 .314/.68
  //   4 mm  distance     .157/.48  .158/.48 .109/.41 .107/.35 .134/.33 .211/.39 .299/.54
  //         anti-alias   .179/.70     -     .184/.63    -     .219/.50 .278/.52 .352/.62
  // (test_optimize --gtest_also_run_disabled_tests --gtest_filter='*MeasureSmoothing*').
  // The distance wins at every sigma > 0 (the anti-alias level set is better only in the
  // unsmoothed mean at 2 mm, worse in every max); 0.75 has the smallest mean at both
  // sizes and a max near the best. More
  // smoothing moves the thin shells' surfaces (1|2 at 2 mm: .10 at 0.75, .30 at 1.5, .44
  // at 2): phi_ab flattens beyond the medial surface of a thin b, and the Gaussian drags
  // the zero towards it. sigma 0.25 is the staircase: the recursive filter does little
  // below half a voxel.
  double smoothing_voxels = 0.75;
  // Margin (mm) kept around the bounding box of the pair's voxels when the maps are
  // computed (the intersection of the boxes of a and b, each grown by the margin, a voxel
  // and 3 sigma), and the band kept exact: only the 8^3-voxel bricks within margin_mm
  // (plus a voxel diagonal) of the zero set keep their samples, the others their mean
  // (zero gradient, far from any surface a node is held on). Pairs are computed one after
  // the other, so the temporaries (two masks, four Maurer maps through ITK, one float map
  // of the box) exist for one pair at a time; what stays grows with the surface's area.
  double margin_mm = 5.0;
  Status validate() const;  // kInvalidArgument unless finite, in [0, 10] and [0, 100]
};

// One field per pair, in the order given. kEmptyLabels when a pair's label has no voxel
// (label 0: when every voxel holds a mesh label and nothing is outside), kInvalidArgument
// for bad options or a pair a >= b, kTooLarge when a map cannot be allocated.
Result<std::vector<std::shared_ptr<const SurfaceField>>> label_pair_fields(
    const image::LabelImage& image, const std::vector<Label>& mesh_labels,
    const std::vector<LabelPair>& pairs, const LabelSurfaceOptions& options = {});

// The boundary of one label (IMAGE:LABEL): d_label smoothed, for a mesh that models that
// one structure whatever its own labels are.
Result<std::shared_ptr<const SurfaceField>> label_boundary_field(
    const image::LabelImage& image, Label label, const LabelSurfaceOptions& options = {});

}  // namespace voxmesh::optimize
