// The generic voxel path, composed: the brick producer (brick_producer.h), the solver
// sets and separation of parts (solver_sets.h, mesh/separate.h), then the finishing stage
// (finish.h) with node shifting's repair strategy, so renumbering and checks see the
// final mesh. Optionally the mesh optimiser (optimize.h) runs on the produced mesh before
// the finishing stage (VoxelMeshOptions::improve), after the optional guarded boundary
// smoothing (VoxelMeshOptions::smoothing).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/boundary/boundary_smoothing.h"
#include "voxmesh/boundary/sliver_repair.h"
#include "voxmesh/core/progress.h"
#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/separate.h"
#include "voxmesh/optimize/label_surfaces.h"
#include "voxmesh/optimize/optimize.h"
#include "voxmesh/pipeline/brick_producer.h"
#include "voxmesh/pipeline/finish.h"
#include "voxmesh/pipeline/marching_producer.h"

namespace voxmesh::pipeline {

// The optimiser run on the produced mesh (`voxmesh mesh --improve`), before separation of
// parts and the finishing stage, so finish's repair (node shifting's put-back) stays the
// fallback and the validity guarantees are those of the mesher without it.
// Node rules: interior nodes free; without smooth_surface every boundary and interface
// node fixed; with it, surface and interface nodes slide on label_pair_fields of the
// image (labels: those in the mesh; label 0 = the voxels of no meshed label), curves where
// three materials meet slide along both surfaces, corners (four or more materials) and
// nodes on the image's border planes stay fixed, and the nodes of a pair without voxels
// (e.g. no unmeshed voxel at all) stay fixed.
struct ImproveSettings {
  optimize::OptimizeOptions optimize;
  bool smooth_surface = false;
  optimize::LabelSurfaceOptions surface;  // smooth_surface only
  Status validate() const;
};

// Marching tetrahedra instead of the brick boundary (marching_producer.h): tet5/tet6
// background on the voxel-centre lattice (graded with `octree`), cut at sub-voxel
// interfaces. Needs e_min 1, no node shifting and no improve.
struct MarchingSettings {
  boundary::MarchingOptions marching;
  double sigma_voxels = 0.5;  // smoothing of the pair fields (voxels, marching_producer.h)
};

struct VoxelMeshOptions {
  voxel::BrickOptions bricks;
  // With a graded octree, kHex stands for the hybrid mesh (see BrickMeshOptions).
  voxel::ElementType element = voxel::ElementType::kHex;
  voxel::OctreeOptions octree;  // graded meshes (e_max > e_min); default: isotropic
  boundary::NodeShiftOptions shift;
  QualityTargets targets;
  Renumbering renumbering = Renumbering::kKeep;
  // Tissue names, copied to Mesh::label_names (names of labels not meshed are ignored).
  mesh::LabelNames label_names;
  // Interfaces whose nodes are duplicated (each label its own body); adds the face sets
  // S_<A>_<B> / S_<B>_<A> and node sets N_<A>_<B> / N_<B>_<A> of each separated interface.
  mesh::SeparateOptions separate;
  // Also the face sets S_<A>_OUTER, node sets N_<A>_OUTER (faces of each label on the mesh
  // boundary, before separation) and the image-box node sets XMIN ... ZMAX. Costs a
  // boundary-face pass (about 5 s on 16 M tets); only formats that write sets need it.
  bool solver_sets = false;
  // Set: run the optimiser on the produced mesh. Only then may shift.max_factor exceed
  // NodeShiftOptions::kMaxFactor (up to kMaxImprovedFactor): the optimiser untangles what
  // larger factors invert, and finish's repair puts back whatever it could not.
  std::optional<ImproveSettings> improve;
  std::optional<MarchingSettings> marching;
  // Guarded boundary smoothing (boundary/boundary_smoothing.h) of the produced mesh, when
  // iterations > 0, before the optimiser: tetrahedral meshes only (tet5, tet6, graded
  // tets, marching), nodes on the image's border planes kept in them.
  boundary::BoundarySmoothingOptions smoothing;
  // Sliver repair (boundary/sliver_repair.h) after the smoothing, when set: tetrahedral
  // meshes only.
  std::optional<boundary::SliverRepairOptions> sliver_repair;
  Status validate() const;
};

struct VoxelMeshReport {
  std::int64_t bricks = 0;  // meshed bricks
  std::int64_t nodes = 0;
  std::int64_t cells = 0;
  boundary::NodeShiftReport shift;
  boundary::FlattenReport flatten;            // nodes put back to flatten conflicting hex faces
  std::optional<voxel::OctreeReport> octree;  // graded meshes: cells per level
  voxel::GradedReport graded;                 // graded meshes: plain/transition cells
  mesh::SeparateReport separate;              // nodes copied for separated parts
  FinishReport finish;                        // outcome, repair, quality, bandwidth
  // With options.improve: the node roles and the optimiser's report.
  struct Improve {
    std::int64_t free_nodes = 0, held_nodes = 0, fixed_nodes = 0;  // by constraint role
    std::vector<std::string> warnings;  // pairs left fixed (no voxels), one line each
    optimize::OptimizeReport report;
  };
  std::optional<Improve> improve;
  // With options.marching.
  struct Marching {
    std::int64_t background_tets = 0;
    std::int64_t label_pairs = 0;
    std::int64_t centre_cells = 0, separation_conflicts = 0;  // see MarchingProduct
    boundary::MarchingReport report;
  };
  std::optional<Marching> marching;
  std::optional<boundary::BoundarySmoothingReport> smoothing;  // with smoothing.iterations > 0
  std::optional<boundary::SliverRepairReport> sliver_repair;   // with options.sliver_repair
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
