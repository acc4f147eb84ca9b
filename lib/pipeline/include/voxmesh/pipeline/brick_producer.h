// The brick mesher as a producer: label image -> bricks -> lattice nodes -> (node
// shifting, hex-face flattening) -> conforming elements in physical LPS coordinates.
// Its mesh goes to the finishing stage (finish.h) like every other producer's.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/boundary/node_shift.h"
#include "voxmesh/boundary/shift_validity.h"
#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/brick_mesher.h"

namespace voxmesh::pipeline {

struct BrickMeshOptions {
  voxel::BrickOptions bricks;
  voxel::ElementType element = voxel::ElementType::kHex;
  boundary::NodeShiftOptions shift;
  int max_flatten_rounds = 100;  // hex-face flattening scans (see shift_validity.h)
  Status validate() const;
};

struct BrickMeshProduct {
  // Physical LPS mm. With shifting, point attribute boundary::kUnshiftedPositionAttribute
  // holds the positions before shifting (for the finishing stage's repair).
  mesh::Mesh mesh;
  std::int64_t bricks = 0;  // meshed bricks
  boundary::NodeShiftReport shift;
  boundary::FlattenReport flatten;
  std::vector<std::pair<std::string, double>> phase_seconds;
};

// Errors: option errors (kInvalidArgument), kEmptyLabels, kTooLarge (index limits, or
// more memory than available, checked before allocating).
Result<BrickMeshProduct> produce_brick_mesh(const image::LabelImage& image,
                                            const BrickMeshOptions& options,
                                            const ProgressCallback& progress = {});

}  // namespace voxmesh::pipeline
