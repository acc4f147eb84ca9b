#include "voxmesh/fit/fit_structure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>

#include "voxmesh/core/timer.h"
#include "voxmesh/fit/node_mapping.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::fit {

Status FitOptions::validate() const {
  if (auto s = mesh.validate(); !s) return s;
  if (template_supersample < 1 || template_supersample > 8) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "fit: template supersample must be in 1..8, got " + std::to_string(template_supersample));
  }
  if (auto s = images.validate(); !s) return s;
  if (!(bone_bspline_grid_mm >= 0) || !std::isfinite(bone_bspline_grid_mm)) {
    return Status::error(ErrorCode::kInvalidArgument, "fit: bone B-spline grid must be >= 0 mm");
  }
  if (auto s = registration.validate(); !s) return s;
  if (auto s = repair_options.validate(); !s) return s;
  return score.validate();
}

nlohmann::json StageTimes::to_json() const {
  return {{"template_mesh", template_mesh},
          {"distance_maps", distance_maps},
          {"registration", registration},
          {"mapping", mapping},
          {"repair", repair},
          {"score", score},
          {"total", total}};
}

nlohmann::json StructureFitReport::to_json() const {
  return {{"name", name},
          {"type", type},
          {"template_label", template_label},
          {"patient_label", patient_label},
          {"nodes", nodes},
          {"cells", cells},
          {"connectivity_kept", connectivity_kept},
          {"quality",
           {{"template", template_quality.to_json()},
            {"mapped", mapped_quality.to_json()},
            {"fitted", fitted_quality.to_json()}}},
          {"score", {{"mapped", mapped_score.to_json()}, {"fitted", fitted_score.to_json()}}},
          {"registration", registration},
          {"repair", repair},
          {"seconds", seconds.to_json()}};
}

namespace {

using Clock = std::chrono::steady_clock;

std::int64_t count_label(const image::LabelImage& image, Label label) {
  const auto& v = image.labels();
  return static_cast<std::int64_t>(std::count(v.begin(), v.end(), label));
}

Eigen::AlignedBox3d node_box(const mesh::Mesh& mesh) {
  Eigen::AlignedBox3d box;
  for (std::int64_t p = 0; p < mesh.num_points(); ++p) {
    const double* x = mesh.point(p);
    box.extend(Eigen::Vector3d(x[0], x[1], x[2]));
  }
  return box;
}

// The spacing the template is voxelised at: about the registration grids' (registration_images.h
// resamples both maps onto them, so a finer voxelisation would only cost time), by the same
// automatic rule: the patient's largest spacing clamped to [0.5, 2] mm, coarsened (up to 2 mm)
// until the padded box of the template's nodes holds at most target_voxels.
double template_voxel_mm(const image::LabelImage& patient, const Eigen::AlignedBox3d& nodes,
                         const RegistrationImageOptions& o) {
  if (o.spacing_mm > 0) return o.spacing_mm;
  double spacing = std::clamp(patient.geometry().spacing().maxCoeff(), 0.5, 2.0);
  if (o.target_voxels > 0) {
    const Eigen::Vector3d extent = nodes.sizes().array() + 2 * o.padding_mm;
    spacing = std::max(spacing, std::cbrt(extent.prod() / double(o.target_voxels)));
  }
  return std::min(spacing, 2.0);
}

// Quality and agreement of the mesh (every cell is the structure, label `label`).
Status score_stage(const mesh::Mesh& mesh, const image::LabelImage& patient, Label label,
                   const ScoreOptions& options, QualitySummary* quality, LabelAgreement* score) {
  *quality = summarize_quality(mesh);
  auto agreement = score_against_label(mesh, label, patient, label, options);
  if (!agreement) return agreement.status();
  *score = *agreement;
  return Status::ok();
}

}  // namespace

Result<StructureFit> fit_structure(const templates::Template& t, const mesh::Mesh* template_mesh,
                                   const image::LabelImage& patient, Label patient_label,
                                   const std::vector<Label>& neighbours,
                                   const FitOptions& options) {
  const auto start = Clock::now();
  if (auto s = options.validate(); !s) return s;
  if (patient_label == 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "fit: label 0 is the background, not a structure");
  }
  if (count_label(patient, patient_label) == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "fit: label " + std::to_string(patient_label) +
                                                      " has no voxel in the segmentation");
  }
  StructureFit fit;
  StructureFitReport& r = fit.report;
  r.name = t.name;
  r.type = templates::template_type_name(t.params);
  r.template_label = t.label;
  r.patient_label = patient_label;

  // 0. The template mesh.
  auto stage = Clock::now();
  if (template_mesh != nullptr) {
    fit.mesh = *template_mesh;
  } else {
    auto meshed = templates::mesh_template(t, options.mesh);
    if (!meshed) return meshed.status();
    fit.mesh = std::move(meshed->mesh);
  }
  if (fit.mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "fit: the template mesh of " + t.name + " has no volume cells");
  }
  if (auto s = fit.mesh.check_invariants(); !s) return s;
  const std::vector<Index> template_connectivity = fit.mesh.connectivity;
  const std::vector<Label> template_labels = fit.mesh.labels;
  r.nodes = fit.mesh.num_points();
  r.cells = fit.mesh.num_cells();
  r.template_quality = summarize_quality(fit.mesh);
  r.seconds.template_mesh = seconds_since(stage);

  // 1. Distance maps.
  stage = Clock::now();
  templates::VoxeliseOptions vo;
  const Eigen::AlignedBox3d nodes = node_box(fit.mesh);
  vo.voxel_mm = template_voxel_mm(patient, nodes, options.images);
  vo.supersample = options.template_supersample;
  vo.margin_mm = 2 * vo.voxel_mm;
  auto voxelised = templates::voxelise(std::vector<templates::Template>{t}, vo);
  if (!voxelised) return voxelised.status();
  auto images = make_registration_images(voxelised->image, t.label, nodes, patient, patient_label,
                                         options.images);
  if (!images) return images.status();
  r.seconds.distance_maps = seconds_since(stage);

  // 2-3. Registration.
  stage = Clock::now();
  RegistrationOptions registration_options = options.registration;
  if ((r.type == "femur" || r.type == "tibia") && options.bone_bspline_grid_mm > 0)
    registration_options.bspline_grid_mm = options.bone_bspline_grid_mm;
  auto registration = register_template(*images, registration_options);
  if (!registration) return registration.status();
  r.registration = registration->to_json();
  r.seconds.registration = seconds_since(stage);

  // 4. Node mapping, then the patient's label on every cell.
  stage = Clock::now();
  fit.point_map = registration->point_map();
  if (auto s = map_mesh_nodes(fit.point_map, &fit.mesh); !s) return s;
  std::fill(fit.mesh.labels.begin(), fit.mesh.labels.end(), patient_label);
  fit.mesh.label_names.clear();
  fit.mesh.label_names[patient_label] = t.name;
  r.seconds.mapping = seconds_since(stage);

  stage = Clock::now();
  if (auto s = score_stage(fit.mesh, patient, patient_label, options.score, &r.mapped_quality,
                           &r.mapped_score);
      !s)
    return s;
  r.seconds.score = seconds_since(stage);

  // 5. Repair.
  if (options.repair) {
    stage = Clock::now();
    auto repaired =
        repair_mapped_mesh(&fit.mesh, patient, patient_label, neighbours, options.repair_options);
    if (!repaired) return repaired.status();
    r.repair = repaired->to_json();
    r.seconds.repair = seconds_since(stage);
  }

  // 6. Score.
  stage = Clock::now();
  if (auto s = score_stage(fit.mesh, patient, patient_label, options.score, &r.fitted_quality,
                           &r.fitted_score);
      !s)
    return s;
  r.connectivity_kept = fit.mesh.connectivity == template_connectivity &&
                        fit.mesh.num_cells() == r.cells && fit.mesh.num_points() == r.nodes &&
                        fit.mesh.labels.size() == template_labels.size();
  r.seconds.score += seconds_since(stage);
  r.seconds.total = seconds_since(start);
  return fit;
}

}  // namespace voxmesh::fit
