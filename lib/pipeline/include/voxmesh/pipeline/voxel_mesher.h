// The generic voxel path: label image -> bricks -> lattice nodes -> (node shifting) ->
// conforming elements -> physical coordinates -> verified quality.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/boundary/node_shift.h"
#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/convention.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/brick_mesher.h"

namespace voxmesh::pipeline {

using image::Convention;  // physical frame of the output (image/convention.h)

struct VoxelMeshOptions {
  voxel::BrickOptions bricks;
  voxel::ElementType element = voxel::ElementType::kHex;
  boundary::NodeShiftOptions shift;
  Convention convention = Convention::kLps;
  Status validate() const;
};

struct VoxelMeshReport {
  std::int64_t bricks = 0;  // meshed bricks
  std::int64_t nodes = 0;
  std::int64_t cells = 0;
  std::int64_t bandwidth = 0;
  boundary::NodeShiftReport shift;
  std::int64_t nodes_unshifted_for_validity = 0;  // shifted nodes put back to keep elements valid
  std::int64_t nodes_unshifted_for_split = 0;     // put back to flatten conflicting hex faces
  quality::QualityReport quality;
  std::vector<std::pair<std::string, double>> phase_seconds;
};

struct VoxelMeshResult {
  mesh::Mesh mesh;
  VoxelMeshReport report;
};

// Errors: option errors (kInvalidArgument), kEmptyLabels, kTooLarge (index limits or
// more memory than available, checked before allocating), kQualityFailure (an element
// stays invalid: a bug, never expected).
Result<VoxelMeshResult> mesh_label_image(const image::LabelImage& image,
                                         const VoxelMeshOptions& options,
                                         const ProgressCallback& progress = {});

}  // namespace voxmesh::pipeline
