// The generic voxel path, composed: the brick producer (brick_producer.h), then the
// finishing stage (finish.h) with node shifting's repair strategy.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/pipeline/brick_producer.h"
#include "voxmesh/pipeline/finish.h"

namespace voxmesh::pipeline {

struct VoxelMeshOptions {
  voxel::BrickOptions bricks;
  voxel::ElementType element = voxel::ElementType::kHex;
  boundary::NodeShiftOptions shift;
  QualityTargets targets;
  Renumbering renumbering = Renumbering::kKeep;
  Status validate() const;
};

struct VoxelMeshReport {
  std::int64_t bricks = 0;  // meshed bricks
  std::int64_t nodes = 0;
  std::int64_t cells = 0;
  boundary::NodeShiftReport shift;
  boundary::FlattenReport flatten;  // nodes put back to flatten conflicting hex faces
  FinishReport finish;              // outcome, repair, quality, bandwidth
  std::vector<std::pair<std::string, double>> phase_seconds;
};

struct VoxelMeshResult {
  mesh::Mesh mesh;
  VoxelMeshReport report;
};

// Errors: those of produce_brick_mesh and finish_mesh, and kQualityFailure when
// elements stay invalid after repair (a bug, never expected). A missed quality target
// is not an error: report.finish.outcome says kTargetMissed.
Result<VoxelMeshResult> mesh_label_image(const image::LabelImage& image,
                                         const VoxelMeshOptions& options,
                                         const ProgressCallback& progress = {});

}  // namespace voxmesh::pipeline
