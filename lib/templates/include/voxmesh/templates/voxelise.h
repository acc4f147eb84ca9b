// Voxelising templates: a label image whose voxels are labelled by the exact inside test
// of each template's solid (the voxel centre, or the majority of K^3 sub-samples).
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/templates/shape.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

struct VoxeliseOptions {
  double voxel_mm = 0.5;  // isotropic spacing of the grid (mm), > 0
  // K: sub-samples per voxel and axis (K^3 in all), 1..8. K = 1: the voxel centre decides.
  // K > 1: the label held by most sub-samples, background being a candidate; a tie goes
  // to the candidate that holds the voxel centre, else to the earlier of background and
  // the templates in their order.
  int supersample = 1;
  double margin_mm = 2.0;                // background around the union of the bounds (mm)
  std::int64_t max_voxels = 2147483648;  // refuse (kTooLarge) larger grids
  Status validate() const;
};

struct VoxeliseResult {
  image::LabelImage image;
  // Voxels per label (background excluded; every template label present, possibly 0).
  std::map<Label, std::int64_t> voxel_counts;
  int supersample = 1;
  // Sample points (voxel centres for K = 1, sub-samples for K > 1) inside two or more
  // templates: such a sample counts for the first of them in the given order, and is
  // reported here rather than silently overwritten.
  std::int64_t overlap_samples = 0;
  // Per label pair (lower label first): samples inside both.
  std::map<std::pair<Label, Label>, std::int64_t> overlap_pairs;
};

// A solid and the label it paints.
struct LabelledShape {
  const Shape* shape = nullptr;
  Label label = 0;
};

// Onto an axis-aligned grid in world coordinates covering the union of the templates'
// bounds plus the margin, spacing voxel_mm. kInvalidArgument (options, no templates),
// kTooLarge (the message gives the grid size).
Result<VoxeliseResult> voxelise(const std::vector<Template>& templates,
                                const VoxeliseOptions& options);
// Onto a given grid (e.g. a segmentation's own, oblique or anisotropic); only supersample
// and max_voxels of `options` are used.
Result<VoxeliseResult> voxelise(const std::vector<Template>& templates,
                                const image::ImageGeometry& geometry,
                                const VoxeliseOptions& options);
// The same for shapes that are not templates (perturbed or deformed solids).
Result<VoxeliseResult> voxelise_shapes(const std::vector<LabelledShape>& shapes,
                                       const image::ImageGeometry& geometry,
                                       const VoxeliseOptions& options);

// The axis-aligned grid voxelise() uses for these boxes (kTooLarge beyond max_voxels).
Result<image::ImageGeometry> voxelise_grid(const std::vector<Box>& boxes,
                                           const VoxeliseOptions& options);

}  // namespace voxmesh::templates
