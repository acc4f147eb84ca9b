// The brick mesher as a producer: label image -> bricks -> lattice nodes -> (node
// shifting, hex-face flattening) -> conforming elements in physical LPS coordinates.
// With a graded octree (options.octree.graded()): bricks -> balanced octree of cells
// (voxel/octree.h) -> conforming graded elements (voxel/graded_mesher.h) -> (node
// shifting, centre nodes recentred). Its mesh goes to the finishing stage (finish.h) like
// every other producer's.
#pragma once

#include <cstdint>
#include <optional>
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
#include "voxmesh/voxel/graded_mesher.h"
#include "voxmesh/voxel/octree.h"

namespace voxmesh::pipeline {

struct BrickMeshOptions {
  voxel::BrickOptions bricks;
  // Graded meshes: kTet5 / kTet6 give graded tetrahedra, kHex gives the hybrid mesh
  // (hexahedra where a cell has no transition, tetrahedra and pyramids where it has).
  voxel::ElementType element = voxel::ElementType::kHex;
  voxel::OctreeOptions octree;  // max_level 0 and no label limits: isotropic bricks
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
  // Graded meshes only.
  std::optional<voxel::OctreeReport> octree;
  voxel::GradedReport graded;
  std::vector<std::pair<std::string, double>> phase_seconds;
};

// The graded element that BrickMeshOptions::element stands for.
voxel::GradedElement graded_element(voxel::ElementType element);

// Errors: option errors (kInvalidArgument), kEmptyLabels, kTooLarge (index limits, or
// more memory than available, checked before allocating).
Result<BrickMeshProduct> produce_brick_mesh(const image::LabelImage& image,
                                            const BrickMeshOptions& options,
                                            const ProgressCallback& progress = {});

}  // namespace voxmesh::pipeline
