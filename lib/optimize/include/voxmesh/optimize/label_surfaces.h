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

struct LabelSurfaceOptions {
  // Gaussian smoothing of each label's signed distance, in voxels of the image (0: the
  // staircase of voxel faces itself). The default removes the staircase of a voxelised
  // sphere while moving its surface by far less than a voxel.
  double smoothing_voxels = 1.0;
  // Margin (mm) kept around the bounding box of the pair's voxels when the maps are
  // cropped (memory: only that box is stored per pair).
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
