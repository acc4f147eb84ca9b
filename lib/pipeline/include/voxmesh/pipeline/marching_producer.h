// Marching tetrahedra as a producer (`voxmesh mesh --boundary marching`): label image ->
// background tets on the voxel-centre lattice -> sub-voxel cut points -> cut tets
// (boundary/marching_tets.h) in physical LPS coordinates, for the finishing stage.
//
// Background lattice: one node per voxel centre, labelled with its voxel's label (node
// colouring without ties: a layer one voxel thick has its own layer of nodes), plus the
// nodes on the image's border planes, which take the label of the voxel they touch, so
// that the mesh reaches the image box as the brick meshes do (the image border is a
// cut). Its cells lie between 8 such nodes.
//   tet6 (isotropic): the separating background. A cell is split by Kuhn unless that
//     joins two labels that share no voxel face anywhere in the image; then each face
//     takes the diagonal that avoids such a pair (decided from the face alone) and the
//     cell becomes 12 cones from a centre node labelled with a label that shares a face
//     with all of the cell's. No tet holds two such labels, so they never touch in the
//     mesh: a one-voxel layer stays closed even where the voxels on its two sides touch
//     by an edge or a corner.
//   tet5, graded (octree, e_max): the cells split like the brick path's bricks; the
//     graded background merges cells whose 8 nodes share a label and keeps every cell
//     with mixed nodes or on the border at the finest level. These do not separate: the
//     lattice's diagonals can join labels across a one-voxel layer.
//
// Cut placement: where phi_ab = (d_a - d_b) / 2 (optimize/label_surfaces.h: smoothed
// signed distances of the two labels, Gaussian sigma in voxels) changes sign along the
// edge, by bracketed root finding; sigma 0 puts cuts on the voxel faces.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/boundary/marching_tets.h"
#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/voxel/brick_mesher.h"
#include "voxmesh/voxel/graded_mesher.h"
#include "voxmesh/voxel/octree.h"

namespace voxmesh::pipeline {

struct MarchingMeshOptions {
  voxel::ElementType element = voxel::ElementType::kTet6;  // background split: kTet5, kTet6
  voxel::OctreeOptions octree;                             // graded background when octree.graded()
  boundary::MarchingOptions marching;
  // Gaussian smoothing of the pair fields, voxels (0: cuts on voxel faces), in [0, 10].
  // Measured on the sphere phantoms (interface mean / max distance in voxels, CSF volume
  // error, min dihedral): 1 mm, 0.5: 0.108 / 0.440, -1.2 %, 8.1 deg; 0.75: 0.080 / 0.465,
  // -4.5 %, 7.5 deg. 2 mm (CSF one voxel), 0: 0.162 / 0.645, -7.9 %; 0.5: 0.138 / 0.557,
  // -17 %; 0.75: 0.156 / 0.611, -40 % (smoothing thins thin layers).
  double sigma_voxels = 0.5;
  Status validate() const;
};

struct MarchingProduct {
  mesh::Mesh mesh;  // physical LPS mm, nodes in slice order
  std::int64_t background_tets = 0;
  std::int64_t label_pairs = 0;  // pair fields computed
  // Separating background (isotropic tet6): cells split as cones from a centre node, and
  // edges left between labels that share no voxel face (faces whose both diagonals, or
  // cells whose every label, would join such a pair).
  std::int64_t centre_cells = 0, separation_conflicts = 0;
  boundary::MarchingReport marching;
  std::optional<voxel::OctreeReport> octree;  // graded backgrounds
  voxel::GradedReport graded;
  std::vector<std::pair<std::string, double>> phase_seconds;
};

// Errors: option errors (kInvalidArgument, also for hex backgrounds), kEmptyLabels,
// kTooLarge (index limits), those of the pair fields (optimize/label_surfaces.h).
Result<MarchingProduct> produce_marching_mesh(const image::LabelImage& image,
                                              const MarchingMeshOptions& options,
                                              const ProgressCallback& progress = {});

}  // namespace voxmesh::pipeline
