#include "voxmesh/pipeline/voxel_mesher.h"

#include <vector>

#include "voxmesh/boundary/shift_validity.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/pipeline/solver_sets.h"

namespace voxmesh::pipeline {

Status VoxelMeshOptions::validate() const {
  VOXMESH_RETURN_IF_ERROR(bricks.validate());
  VOXMESH_RETURN_IF_ERROR(shift.validate());
  VOXMESH_RETURN_IF_ERROR(targets.validate());
  VOXMESH_RETURN_IF_ERROR(separate.validate());
  for (const auto& [label, name] : label_names) {
    if (auto s = mesh::validate_label_name(name); !s) return s;
  }
  return Status::ok();
}

Result<VoxelMeshResult> mesh_label_image(const image::LabelImage& image,
                                         const VoxelMeshOptions& options,
                                         const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  BrickMeshOptions produce;
  produce.bricks = options.bricks;
  produce.element = options.element;
  produce.shift = options.shift;
  auto product = produce_brick_mesh(image, produce, progress);
  if (!product) return product.status();

  VoxelMeshResult out;
  out.mesh = std::move(product->mesh);
  VoxelMeshReport& rep = out.report;
  rep.bricks = product->bricks;
  rep.shift = product->shift;
  rep.flatten = product->flatten;
  rep.phase_seconds = product->phase_seconds;

  if (!options.label_names.empty()) {
    std::vector<char> present(static_cast<std::size_t>(kMaxLabel) + 1, 0);
    for (Label l : out.mesh.labels) present[l] = 1;
    for (const auto& [label, name] : options.label_names) {
      if (present[label]) out.mesh.label_names.emplace(label, name);
    }
  }
  if (options.solver_sets || options.separate.enabled()) {
    PhaseTimer sets_timer;
    if (options.solver_sets) mesh::add_outer_face_sets(out.mesh);
    auto separated = mesh::separate_labels(out.mesh, options.separate);
    if (!separated) return separated.status();
    rep.separate = *separated;
    if (options.solver_sets) add_box_node_sets(out.mesh, image.geometry());
    mesh::add_face_set_node_sets(out.mesh);
    sets_timer.lap("sets");
    for (const auto& phase : sets_timer.phases()) rep.phase_seconds.push_back(phase);
  }

  report_progress(progress, "finish", 0.8);
  FinishOptions finish;
  finish.targets = options.targets;
  finish.renumbering = options.renumbering;
  if (options.shift.enabled()) {
    finish.repair = boundary::restore_unshifted_nodes;
    finish.consumed_point_attributes = {boundary::kUnshiftedPositionAttribute};
  }
  auto finished = finish_mesh(out.mesh, finish);
  if (!finished) return finished.status();
  rep.finish = std::move(*finished);
  for (const auto& phase : rep.finish.phase_seconds) rep.phase_seconds.push_back(phase);
  if (rep.finish.outcome == Outcome::kFailed) {
    return Status::error(ErrorCode::kQualityFailure, rep.finish.missed.front());
  }
  if (!rep.flatten.converged()) {
    rep.finish.outcome = Outcome::kTargetMissed;
    rep.finish.missed.push_back(std::to_string(rep.flatten.conflicts_left) +
                                " nodes of warped hex faces still split outward after " +
                                std::to_string(rep.flatten.rounds) + " flattening rounds");
  }
  rep.nodes = out.mesh.num_points();
  rep.cells = out.mesh.num_cells();
  report_progress(progress, "done", 1.0);
  return out;
}

}  // namespace voxmesh::pipeline
