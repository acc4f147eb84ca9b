#include "voxmesh/pipeline/voxel_mesher.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "voxmesh/boundary/shift_validity.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/optimize/node_constraints.h"
#include "voxmesh/pipeline/solver_sets.h"

namespace voxmesh::pipeline {

Status ImproveSettings::validate() const {
  VOXMESH_RETURN_IF_ERROR(optimize.validate());
  if (smooth_surface) VOXMESH_RETURN_IF_ERROR(surface.validate());
  return Status::ok();
}

Status VoxelMeshOptions::validate() const {
  VOXMESH_RETURN_IF_ERROR(bricks.validate());
  VOXMESH_RETURN_IF_ERROR(octree.validate());
  VOXMESH_RETURN_IF_ERROR(shift.validate());
  if (!improve && shift.max_factor > boundary::NodeShiftOptions::kMaxFactor) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "shift factors above 0.3 need the optimiser (improve) to untangle");
  }
  if (improve) VOXMESH_RETURN_IF_ERROR(improve->validate());
  if (marching) {
    if (bricks.e_min != 1) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "marching tetrahedra works on voxels (e_min 1): its nodes are the "
                           "voxel centres");
    }
    if (shift.enabled()) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "marching tetrahedra places its boundary itself: no node shifting");
    }
    if (improve) {
      // Measured on the 2 mm phantom: 426 s, and the worst angle stayed where it was.
      return Status::error(ErrorCode::kInvalidArgument,
                           "the optimiser does not improve marching-tetrahedra meshes yet");
    }
    MarchingMeshOptions m;
    m.element = element;
    m.marching = marching->marching;
    m.sigma_voxels = marching->sigma_voxels;
    VOXMESH_RETURN_IF_ERROR(m.validate());
  }
  VOXMESH_RETURN_IF_ERROR(smoothing.validate());
  if (smoothing.iterations > 0 && element == voxel::ElementType::kHex) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "boundary smoothing works on tetrahedral meshes (its guard measures "
                         "tets): use a tet element");
  }
  if (sliver_repair) {
    VOXMESH_RETURN_IF_ERROR(sliver_repair->validate());
    if (element == voxel::ElementType::kHex) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "sliver repair works on tetrahedral meshes: use a tet element");
    }
  }
  VOXMESH_RETURN_IF_ERROR(targets.validate());
  VOXMESH_RETURN_IF_ERROR(separate.validate());
  for (const auto& [label, name] : label_names) {
    if (auto s = mesh::validate_label_name(name); !s) return s;
  }
  return Status::ok();
}

namespace {

// Nodes on the planes of the image's extent (voxel corners at index -1/2 and n - 1/2):
// node shifting keeps them in those planes (the border cuts through tissue), so the
// smooth surface, which knows nothing of the cut, must not pull them, and boundary
// smoothing moves them only within the planes.
boundary::BorderPlanes image_border_planes(const mesh::Mesh& mesh, const image::ImageGeometry& g) {
  boundary::BorderPlanes planes;
  planes.node_planes.assign(static_cast<std::size_t>(mesh.num_points()), 0);
  for (std::int64_t i = 0; i < mesh.num_points(); ++i) {
    const double* p = mesh.points.data() + 3 * i;
    const Eigen::Vector3d x = g.physical_to_index(Eigen::Vector3d(p[0], p[1], p[2]));
    for (int a = 0; a < 3; ++a) {
      const double lo = -0.5, hi = static_cast<double>(g.size()[a]) - 0.5;
      if (std::abs(x[a] - lo) < 1e-6) planes.node_planes[i] |= std::uint8_t(1u << (2 * a));
      if (std::abs(x[a] - hi) < 1e-6) planes.node_planes[i] |= std::uint8_t(1u << (2 * a + 1));
    }
  }
  // The planes index_a = const have the gradient of index_a as normal: row a of the
  // physical-to-index matrix.
  const Eigen::Matrix3d to_index = g.index_to_physical_matrix().inverse();
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d nrm = to_index.row(a).transpose().normalized();
    planes.axis_normal[a] = {nrm[0], nrm[1], nrm[2]};
  }
  return planes;
}

Status improve_mesh(mesh::Mesh& mesh, const image::LabelImage& image,
                    const ImproveSettings& settings, VoxelMeshReport::Improve& out) {
  auto classes = optimize::classify_nodes(mesh);
  if (!classes) return classes.status();
  optimize::NodeConstraints constraints;
  if (!settings.smooth_surface) {
    constraints = optimize::fix_boundary_constraints(*classes);
  } else {
    std::vector<Label> labels(mesh.labels);
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
    std::vector<std::shared_ptr<const optimize::SurfaceField>> fields;
    auto all = optimize::label_pair_fields(image, labels, classes->pairs, settings.surface);
    if (all) {
      fields = std::move(*all);
    } else if (all.status().code() == ErrorCode::kEmptyLabels) {
      // Some pair has no voxels (typically: nothing outside the meshed labels): its nodes
      // stay fixed, the other pairs still slide.
      for (const optimize::LabelPair& pair : classes->pairs) {
        auto one = optimize::label_pair_fields(image, labels, {pair}, settings.surface);
        if (one) {
          fields.push_back(one->front());
        } else if (one.status().code() == ErrorCode::kEmptyLabels) {
          fields.push_back(nullptr);
          out.warnings.push_back("pair " + std::to_string(pair[0]) + "|" + std::to_string(pair[1]) +
                                 " has no voxels on one side: its nodes stay fixed");
        } else {
          return one.status();
        }
      }
    } else {
      return all.status();
    }
    auto held = optimize::surface_constraints(*classes, fields);
    if (!held) return held.status();
    constraints = std::move(*held);
    const std::vector<std::uint8_t> border =
        image_border_planes(mesh, image.geometry()).node_planes;
    for (std::size_t i = 0; i < border.size(); ++i) {
      if (border[i] != 0 && constraints.role[i] != optimize::NodeRole::kFree) {
        constraints.role[i] = optimize::NodeRole::kFixed;
        constraints.surface[i] = {-1, -1};
      }
    }
  }
  for (optimize::NodeRole r : constraints.role) {
    if (r == optimize::NodeRole::kFree) ++out.free_nodes;
    if (r == optimize::NodeRole::kFixed) ++out.fixed_nodes;
    if (r == optimize::NodeRole::kOnSurface || r == optimize::NodeRole::kOnCurve) {
      ++out.held_nodes;
    }
  }
  auto report = optimize::optimize_mesh(mesh, constraints, settings.optimize);
  if (!report) return report.status();
  out.report = std::move(*report);
  return Status::ok();
}

}  // namespace

Result<VoxelMeshResult> mesh_label_image(const image::LabelImage& image,
                                         const VoxelMeshOptions& options,
                                         const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VoxelMeshResult out;
  VoxelMeshReport& rep = out.report;
  if (options.marching) {
    MarchingMeshOptions produce;
    produce.element = options.element;
    produce.octree = options.octree;
    produce.marching = options.marching->marching;
    produce.sigma_voxels = options.marching->sigma_voxels;
    auto product = produce_marching_mesh(image, produce, progress);
    if (!product) return product.status();
    out.mesh = std::move(product->mesh);
    rep.octree = product->octree;
    rep.graded = product->graded;
    rep.marching = VoxelMeshReport::Marching{product->background_tets, product->label_pairs,
                                             product->centre_cells, product->separation_conflicts,
                                             product->marching};
    rep.phase_seconds = product->phase_seconds;
  } else {
    BrickMeshOptions produce;
    produce.bricks = options.bricks;
    produce.element = options.element;
    produce.octree = options.octree;
    produce.shift = options.shift;
    auto product = produce_brick_mesh(image, produce, progress);
    if (!product) return product.status();
    out.mesh = std::move(product->mesh);
    rep.bricks = product->bricks;
    rep.shift = product->shift;
    rep.flatten = product->flatten;
    rep.octree = product->octree;
    rep.graded = product->graded;
    rep.phase_seconds = product->phase_seconds;
  }

  if (!options.label_names.empty()) {
    std::vector<char> present(static_cast<std::size_t>(kMaxLabel) + 1, 0);
    for (Label l : out.mesh.labels) present[l] = 1;
    for (const auto& [label, name] : options.label_names) {
      if (present[label]) out.mesh.label_names.emplace(label, name);
    }
  }
  if (options.smoothing.iterations > 0) {
    report_progress(progress, "smooth", 0.55);
    auto smoothed = boundary::smooth_boundary(out.mesh, options.smoothing,
                                              image_border_planes(out.mesh, image.geometry()));
    if (!smoothed) return smoothed.status();
    rep.smoothing = std::move(*smoothed);
    rep.phase_seconds.emplace_back("smooth", rep.smoothing->seconds);
  }
  if (options.sliver_repair) {
    report_progress(progress, "repair slivers", 0.58);
    auto repaired = boundary::repair_slivers(out.mesh, *options.sliver_repair,
                                             image_border_planes(out.mesh, image.geometry()));
    if (!repaired) return repaired.status();
    rep.sliver_repair = std::move(*repaired);
    rep.phase_seconds.emplace_back("slivers", rep.sliver_repair->seconds);
  }
  if (options.improve) {
    report_progress(progress, "improve", 0.6);
    PhaseTimer improve_timer;
    rep.improve.emplace();
    VOXMESH_RETURN_IF_ERROR(improve_mesh(out.mesh, image, *options.improve, *rep.improve));
    improve_timer.lap("improve");
    for (const auto& phase : improve_timer.phases()) rep.phase_seconds.push_back(phase);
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
