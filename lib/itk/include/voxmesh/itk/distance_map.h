// Signed distance maps of one label of a segmentation (ITK's Maurer transform), the field
// template parameters are fitted to (templates/fit_params.h) and surface distances are
// measured in, and the label surfaces of the optimiser (optimize/label_surfaces.h). The
// namespace is itk_bridge like the rest of the module (bridge.h says why).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/image/scalar_image.h"

namespace voxmesh::itk_bridge {

// The index box [lo, hi] (inclusive) of the voxels holding `label`; count = their number
// (0: the box is meaningless).
struct LabelBox {
  std::array<std::int64_t, 3> lo{0, 0, 0};
  std::array<std::int64_t, 3> hi{-1, -1, -1};
  std::int64_t count = 0;
};
LabelBox label_box(const image::LabelImage& image, Label label);

struct DistanceMapOptions {
  // Distance (mm) the map extends beyond the label's bounding box on every side: points
  // of a template that lie up to this far outside the structure still see a distance
  // with a gradient. The grid is the segmentation's own (same spacing and direction),
  // cropped to the box and padded (as background) where the margin leaves the image.
  double margin_mm = 6.0;
  // kInvalidArgument unless finite and in [0, 100].
  Status validate() const;
};

// The signed distance (mm, negative inside, zero on the voxelised boundary) to the
// voxels of `image` holding `label`, on the cropped and padded grid described above.
// The geometry of the result keeps the segmentation's spacing and direction (oblique
// frames exactly: the crop only moves the origin), so trilinear.h samples it at physical
// points.
//
// ITK's SignedMaurerDistanceMapImageFilter (Maurer, Qi, Raghavan 2003, exact Euclidean,
// UseImageSpacing on, SquaredDistance off, InsideIsPositive off) measures to the centres
// of the object's contour voxels, so its zero lies half a voxel inside the voxelised
// surface. The map returned is the mean of the object's map and the negated map of the
// background, whose zeros lie half a voxel on either side: its zero is at the voxel faces,
// where the voxelised surface is (a half-voxel bias would shrink a fitted template by
// 0.2-0.35 mm at pymskt's spacing, which costs several points of Dice).
//
// Errors: kEmptyLabels when no voxel holds `label`; kInvalidArgument for bad options;
// kTooLarge when the cropped grid cannot be allocated.
Result<image::ScalarImage> signed_distance_map(const image::LabelImage& image, Label label,
                                               const DistanceMapOptions& options = {});

// The same face-centred signed distance (mm, negative inside, the mean of the Maurer maps
// of the object and of the negated background, as above) of the non-zero voxels of
// `mask`, on mask's own grid, x fastest. For callers that build their own masks and crops
// (optimize/label_surfaces.h). kTooLarge when the maps cannot be allocated.
Result<std::vector<float>> face_signed_distance(const image::LabelImage& mask);

}  // namespace voxmesh::itk_bridge
