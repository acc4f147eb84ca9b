#include "voxmesh/fit/fit_structure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "voxmesh/core/timer.h"
#include "voxmesh/fit/node_mapping.h"
#include "voxmesh/templates/open_ends.h"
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
  if (!(open_end_tolerance_mm >= 0) || !std::isfinite(open_end_tolerance_mm)) {
    return Status::error(ErrorCode::kInvalidArgument, "fit: open end tolerance must be >= 0 mm");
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
          {"open_ends", open_ends},
          {"parent_registration", parent_registration},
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

Status check_template_mesh(const mesh::Mesh& mesh, const templates::Template& t) {
  if (mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "fit: the template mesh of " + t.name + " has no volume cells");
  }
  return mesh.check_invariants();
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

// Stage 1 and 2-3 for one template: its voxelisation, both distance maps, the registration.
// With `placed` (the template mesh moved by a parent's map, FitContext::premap) the fixed
// image is that mesh voxelised, not the template.
struct Registered {
  RegistrationResult registration;
  double maps_seconds = 0, registration_seconds = 0;
};
Result<Registered> register_structure(const templates::Template& t, const mesh::Mesh& mesh,
                                      const mesh::Mesh* placed, const image::LabelImage& patient,
                                      Label patient_label, const FitOptions& options,
                                      const RegistrationOptions& ro,
                                      const templates::Template* with = nullptr) {
  Registered out;
  auto stage = Clock::now();
  templates::VoxeliseOptions vo;
  const Eigen::AlignedBox3d nodes = node_box(placed != nullptr ? *placed : mesh);
  vo.voxel_mm = template_voxel_mm(patient, nodes, options.images);
  vo.supersample = options.template_supersample;
  vo.margin_mm = 2 * vo.voxel_mm;
  image::LabelImage fixed_labels;
  if (placed != nullptr) {
    std::array<std::int64_t, 3> size{};
    const Eigen::Vector3d origin = nodes.min().array() - vo.margin_mm;
    for (int a = 0; a < 3; ++a)
      size[static_cast<std::size_t>(a)] =
          static_cast<std::int64_t>(
              std::ceil((nodes.sizes()[a] + 2 * vo.margin_mm) / vo.voxel_mm)) +
          1;
    auto grid =
        image::ImageGeometry::axis_aligned(size, Eigen::Vector3d::Constant(vo.voxel_mm), origin);
    if (!grid) return grid.status();
    auto voxelised = voxelise_mesh_label(*placed, placed->labels.front(), *grid, t.label);
    if (!voxelised) return voxelised.status();
    fixed_labels = std::move(*voxelised);
  } else {
    // `with`: voxelised too, under t's label (the union with a parent bone).
    std::vector<templates::Template> list{t};
    if (with != nullptr) list.push_back(*with);
    auto voxelised = templates::voxelise(list, vo);
    if (!voxelised) return voxelised.status();
    fixed_labels = std::move(voxelised->image);
    if (with != nullptr)
      for (Label& l : fixed_labels.labels())
        if (l == with->label) l = t.label;
  }
  auto images = make_registration_images(fixed_labels, t.label, nodes, patient, patient_label,
                                         options.images);
  if (!images) return images.status();
  out.maps_seconds = seconds_since(stage);
  stage = Clock::now();
  auto registration = register_template(*images, ro);
  if (!registration) return registration.status();
  out.registration = std::move(*registration);
  out.registration_seconds = seconds_since(stage);
  return out;
}

// The part of a shaft next to an open end left out of the first pass's metric (mm).
constexpr double kOpenEndMarginMm = 15;

// How far the patient's label goes on past an open end of the template under `map`
// (patient mm along the mapped shaft axis; negative: it stops short), or NaN when the
// label is not seen around the mapped shaft. The label's voxels within 1.25 shaft radii of
// the mapped axis are binned along it (bins of the patient's largest spacing). The label
// ends at the first bin, going outwards from kOpenEndMarginMm inside the end (the part the
// first pass registered), that holds fewer than half the voxels of the template's end
// section scaled by the map (a reference count from the label itself fails when the
// patient stops short of the template's end, and further in the femur's trochlea is
// within reach).
double patient_extent_past(const templates::OpenEnd& end, const PointMapFunction& map,
                           const image::LabelImage& patient, Label label, double* scale_out) {
  const Eigen::Vector3d p0 = map(end.axis_world(0));
  const Eigen::Vector3d p1 = map(end.axis_world(10));
  const double scale = (p0 - p1).norm() / 10;
  *scale_out = scale;
  if (!(scale > 0)) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d d = (p0 - p1).normalized();
  const double reach = 1.25 * end.radius * scale;
  const image::ImageGeometry& g = patient.geometry();
  const double bin = g.spacing().maxCoeff();
  const double back = (kOpenEndMarginMm + 5) * scale, ahead = 200;
  const auto bins = static_cast<std::size_t>(std::ceil((back + ahead) / bin));
  std::vector<std::int64_t> count(bins, 0);
  const auto& n = patient.size();
  const auto& labels = patient.labels();
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        if (labels[static_cast<std::size_t>(i + n[0] * (j + n[1] * k))] != label) continue;
        const Eigen::Vector3d x =
            g.index_to_physical(Eigen::Vector3d(double(i), double(j), double(k)));
        const double along = (x - p0).dot(d);
        if (along < -back || along >= ahead) continue;
        if (((x - p0) - along * d).norm() > reach) continue;
        ++count[static_cast<std::size_t>((along + back) / bin)];
      }
  const double voxel_volume = g.spacing().prod();
  const double section = M_PI * end.radii[0] * end.radii[1] * scale * scale;
  const double expected = section * bin / voxel_volume;
  if (!(expected > 0)) return std::numeric_limits<double>::quiet_NaN();
  const auto full = [&](std::size_t b) { return 2 * double(count[b]) >= expected; };
  const auto first = static_cast<std::size_t>(5 * scale / bin);
  if (full(first)) {
    for (std::size_t b = first + 1; b < bins; ++b)
      if (!full(b)) return double(b) * bin - back;
    return ahead;
  }
  // It stops before the margin: the last full bin below.
  for (std::size_t b = first; b-- > 0;)
    if (full(b)) return double(b + 1) * bin - back;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Result<StructureFit> fit_structure(const templates::Template& t, const mesh::Mesh* template_mesh,
                                   const image::LabelImage& patient, Label patient_label,
                                   const std::vector<Label>& neighbours, const FitOptions& options,
                                   const FitContext& context) {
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
  const TemplateMesher mesher =
      context.mesher
          ? context.mesher
          : TemplateMesher([&options](const templates::Template& tt) -> Result<mesh::Mesh> {
              auto meshed = templates::mesh_template(tt, options.mesh);
              if (!meshed) return meshed.status();
              return std::move(meshed->mesh);
            });
  if (template_mesh != nullptr) {
    fit.mesh = *template_mesh;
  } else {
    auto meshed = mesher(t);
    if (!meshed) return meshed.status();
    fit.mesh = std::move(*meshed);
  }
  if (auto s = check_template_mesh(fit.mesh, t); !s) return s;
  r.seconds.template_mesh = seconds_since(stage);

  // 1-3. Distance maps and registration; with open ends a linear first pass, the ends
  // moved to the patient's, and the full registration of the adapted template from it.
  RegistrationOptions registration_options = options.registration;
  if ((r.type == "femur" || r.type == "tibia") && options.bone_bspline_grid_mm > 0)
    registration_options.bspline_grid_mm = options.bone_bspline_grid_mm;
  registration_options.candidates.insert(registration_options.candidates.end(),
                                         context.candidates.begin(), context.candidates.end());
  const std::vector<templates::OpenEnd> ends = templates::open_ends(t);
  const bool can_remesh = template_mesh == nullptr || static_cast<bool>(context.mesher);
  const bool placed_by_parent = static_cast<bool>(context.premap) || context.parent != nullptr;
  const bool adapt = options.adapt_open_ends && !ends.empty() && can_remesh && !placed_by_parent;
  if (!ends.empty() && !adapt) {
    r.open_ends = {{"adapted", false},
                   {"why", !options.adapt_open_ends ? "off"
                           : placed_by_parent       ? "placed by a parent's map"
                                                    : "a given template mesh cannot be re-made"}};
  }
  templates::Template fitted_template = t;
  std::optional<RegistrationResult> first_pass;
  if (adapt) {
    // The first pass leaves out the last 15 mm of each shaft and beyond: the patient's length
    // there is unknown, and a wrong one biases the linear map along the shaft (a femur cut
    // 13 mm lower than the template's came out 8 mm too long without this).
    RegistrationOptions linear = registration_options;
    linear.bspline = false;
    for (const templates::OpenEnd& end : ends) {
      const Eigen::Vector3d out = (end.axis_world(0) - end.axis_world(1)).normalized();
      linear.ignore.push_back({out, out.dot(end.axis_world(kOpenEndMarginMm))});
    }
    auto pass = register_structure(t, fit.mesh, nullptr, patient, patient_label, options, linear);
    if (!pass) return pass.status();
    r.seconds.distance_maps += pass->maps_seconds;
    r.seconds.registration += pass->registration_seconds;
    stage = Clock::now();
    nlohmann::json report = nlohmann::json::array();
    bool moved = false;
    for (const templates::OpenEnd& end : ends) {
      double scale = 1;
      const double past =
          patient_extent_past(end, pass->registration.point_map(), patient, patient_label, &scale);
      nlohmann::json e = {{"key", end.key}, {"template_level", end.level}};
      if (!std::isfinite(past)) {
        e["adapted"] = false;
        e["why"] = "the label is not seen around the mapped shaft";
      } else {
        e["patient_past_end_mm"] = past;
        const double level = end.level + end.direction * past / scale;
        e["fitted_level"] = level;
        if (std::abs(past) < options.open_end_tolerance_mm) {
          e["adapted"] = false;
          e["why"] = "within the tolerance";
        } else if (auto moved_t = templates::with_open_end(fitted_template, end.key, level);
                   !moved_t) {
          e["adapted"] = false;
          e["why"] = moved_t.status().message();
        } else {
          fitted_template = std::move(*moved_t);
          e["adapted"] = true;
          moved = true;
        }
      }
      report.push_back(e);
    }
    r.open_ends = report;
    if (moved) {
      auto meshed = mesher(fitted_template);
      if (!meshed) return meshed.status();
      fit.mesh = std::move(*meshed);
      if (auto s = check_template_mesh(fit.mesh, t); !s) return s;
      // The second pass starts from the first one's linear map.
      registration_options.centres = false;
      registration_options.principal_axes = false;
      registration_options.rigid = false;
      registration_options.similarity = false;
      registration_options.candidates = {{"first pass",
                                          pass->registration.transform->linear_matrix(),
                                          pass->registration.transform->linear_offset()}};
      r.seconds.template_mesh += seconds_since(stage);
    } else {
      r.seconds.template_mesh += seconds_since(stage);
      if (!registration_options.bspline) first_pass = std::move(pass->registration);
    }
  }
  r.nodes = fit.mesh.num_points();
  r.cells = fit.mesh.num_cells();
  r.template_quality = summarize_quality(fit.mesh);
  const std::vector<Index> template_connectivity = fit.mesh.connectivity;
  const std::vector<Label> template_labels = fit.mesh.labels;
  RegistrationResult registration;
  PointMapFunction premap = context.premap;
  std::string premap_name = context.premap_name;
  if (first_pass) {
    registration = std::move(*first_pass);
  } else {
    // With a parent bone (FitContext::parent): the union of structure and bone registered
    // first, on both sides, its map the premap.
    if (context.parent != nullptr) {
      image::LabelImage joined = patient;
      for (Label& l : joined.labels())
        if (l == context.parent_label) l = patient_label;
      RegistrationOptions union_options = registration_options;
      union_options.bspline_grid_mm = options.bone_bspline_grid_mm > 0
                                          ? options.bone_bspline_grid_mm
                                          : registration_options.bspline_grid_mm;
      auto pass = register_structure(fitted_template, fit.mesh, nullptr, joined, patient_label,
                                     options, union_options, context.parent);
      if (!pass) return pass.status();
      r.seconds.distance_maps += pass->maps_seconds;
      r.seconds.registration += pass->registration_seconds;
      r.parent_registration = pass->registration.to_json();
      premap = pass->registration.point_map();
      premap_name = "with " + context.parent->name;
    }
    // A parent's map first (premap): the registration starts where it left the template,
    // from there only (a thin shell's own starts can score a lower mean squares far off:
    // an OAI medial tibial cartilage took a flipped one, Dice 0.70).
    // When that start does not overlap the label at all (a thin shell placed 1-2 mm off:
    // an OAI medial tibial cartilage), the own starts are scored with it after all.
    std::optional<mesh::Mesh> placed;
    RegistrationOptions own_starts = registration_options;
    if (premap) {
      placed = fit.mesh;
      if (auto s = map_mesh_nodes(premap, &*placed); !s) return s;
      const LinearCandidate identity{premap_name, Eigen::Matrix3d::Identity(),
                                     Eigen::Vector3d::Zero()};
      registration_options.centres = registration_options.principal_axes = false;
      registration_options.candidates = {identity};
      own_starts.candidates.insert(own_starts.candidates.begin(), identity);
    }
    auto pass = register_structure(fitted_template, fit.mesh, placed ? &*placed : nullptr, patient,
                                   patient_label, options, registration_options);
    bool fell_back = false;
    if (!pass && placed && pass.status().code() == ErrorCode::kInvalidArgument &&
        pass.status().message().find("do not overlap") != std::string::npos) {
      pass = register_structure(fitted_template, fit.mesh, &*placed, patient, patient_label,
                                options, own_starts);
      fell_back = true;
    }
    if (!pass) return pass.status();
    if (fell_back) {
      pass->registration.options["fallback"] =
          "the parent's placement did not overlap the label; its own starts were scored too";
    }
    r.seconds.distance_maps += pass->maps_seconds;
    r.seconds.registration += pass->registration_seconds;
    registration = std::move(pass->registration);
  }
  r.registration = registration.to_json();

  // 4. Node mapping, then the patient's label on every cell.
  stage = Clock::now();
  fit.point_map = registration.point_map();
  if (premap) {
    fit.point_map = [own = fit.point_map, premap](const Eigen::Vector3d& x) {
      return own(premap(x));
    };
  }
  fit.transform = registration.transform;
  fit.fitted_template = fitted_template;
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
    auto repaired = repair_mapped_mesh(&fit.mesh, patient, patient_label, neighbours,
                                       options.repair_options, context.fitted_neighbours);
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
