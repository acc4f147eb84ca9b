#include "voxmesh/fit/repair.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bitset>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "voxmesh/core/timer.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/templates/surface_tags.h"

namespace voxmesh::fit {

namespace {

using Clock = std::chrono::steady_clock;

Status bad_options(const std::string& m) {
  return Status::error(ErrorCode::kInvalidArgument, "repair options: " + m);
}

nlohmann::json snapshot_json(const optimize::QualitySnapshot& s) {
  return {{"cells", s.cells},
          {"inverted_cells", s.inverted_cells},
          {"inverted_corners", s.inverted_corners},
          {"inverted_gauss_points", s.inverted_gauss_points},
          {"hexes", s.hexes},
          {"tets", s.tets},
          {"min_scaled_jacobian", s.min_scaled_jacobian},
          {"p1_scaled_jacobian", s.p1_scaled_jacobian},
          {"p5_scaled_jacobian", s.p5_scaled_jacobian},
          {"min_dihedral_deg", s.min_dihedral_deg},
          {"below_targets", s.below_targets},
          {"held_nodes", s.held_nodes},
          {"surface_distance_mean_mm", s.surface_distance_mean},
          {"surface_distance_max_mm", s.surface_distance_max},
          {"excluded_nodes", s.excluded_nodes},
          {"penetrating_nodes", s.penetrating_nodes},
          {"violating_nodes", s.violating_nodes},
          {"max_penetration_mm", s.max_penetration_mm}};
}

// The patient image cropped to the index box of the mesh's nodes and of `label`'s voxels,
// grown by `margin_mm` (a whole knee at 0.5 mm is ~10^8 voxels; every field of one
// structure needs only its surroundings: the Maurer maps run over the crop, not the knee).
Result<image::LabelImage> crop_around(const image::LabelImage& patient, const mesh::Mesh& mesh,
                                      Label label, double margin_mm) {
  const image::ImageGeometry& g = patient.geometry();
  const auto& n = patient.size();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (std::int64_t p = 0; p < mesh.num_points(); ++p) {
    const Eigen::Vector3d i = g.physical_to_index(Eigen::Map<const Eigen::Vector3d>(mesh.point(p)));
    lo = lo.cwiseMin(i);
    hi = hi.cwiseMax(i);
  }
  for (std::int64_t k = 0; k < n[2]; ++k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        if (patient.at(i, j, k) != label) continue;
        const Eigen::Vector3d v{static_cast<double>(i), static_cast<double>(j),
                                static_cast<double>(k)};
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
    }
  }
  std::array<std::int64_t, 3> a{}, b{}, size{};
  for (int d = 0; d < 3; ++d) {
    const double m = std::ceil(margin_mm / g.spacing()[d]);
    a[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(lo[d] - m)), 0, n[d] - 1);
    b[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(hi[d] + m)), 0, n[d] - 1);
    if (b[d] < a[d]) std::swap(a[d], b[d]);
    size[d] = b[d] - a[d] + 1;
  }
  if (a == std::array<std::int64_t, 3>{0, 0, 0} && size == n) return patient;
  auto cg = image::ImageGeometry::create(
      size, g.spacing(),
      g.index_to_physical(Eigen::Vector3d(double(a[0]), double(a[1]), double(a[2]))),
      g.direction());
  if (!cg) return cg.status();
  image::LabelImage out(*cg);
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        out.at(i, j, k) = patient.at(a[0] + i, a[1] + j, a[2] + k);
      }
    }
  }
  return out;
}

// The pre-fit (RepairOptions::prefit). Returns whether it was kept.
bool harmonic_prefit(mesh::Mesh* mesh, const mesh::NodeCells& inc,
                     const optimize::NodeConstraints& c, const std::vector<char>& feature,
                     int iterations, const optimize::OptimizeOptions& opt, double* fraction) {
  const std::int64_t np = mesh->num_points();
  std::vector<double> d(3 * static_cast<std::size_t>(np), 0.0);
  std::vector<char> known(static_cast<std::size_t>(np), 0);
  for (std::int64_t p = 0; p < np; ++p) {
    if (c.role[p] == optimize::NodeRole::kFixed) {
      known[p] = 1;  // stays: zero displacement
      continue;
    }
    // Feature nodes (rims, horns) follow their neighbours: projected on their own, the
    // thin wedge of a meniscus's inner rim crosses to the opposite surface.
    if (c.role[p] != optimize::NodeRole::kOnSurface || feature[p]) continue;
    known[p] = 1;
    const optimize::SurfaceField& f = *c.surfaces[c.surface[p][0]];
    Eigen::Vector3d x = Eigen::Map<const Eigen::Vector3d>(mesh->point(p));
    const Eigen::Vector3d x0 = x;
    for (int it = 0; it < 6; ++it) {
      Eigen::Vector3d g;
      const double phi = f.value(x.data(), g.data());
      const double g2 = g.squaredNorm();
      if (std::abs(phi) < 1e-4 || g2 < 1e-12) break;
      x -= phi * g / g2;
    }
    for (int k = 0; k < 3; ++k) d[3 * p + k] = x[k] - x0[k];
  }
  // The boundary displacements smoothed over their boundary neighbours (5 sweeps, half
  // weight): independent projections differ from node to node along the surface.
  for (int it = 0; it < 5; ++it) {
    std::vector<double> sm = d;
    tbb::parallel_for(std::int64_t{0}, np, [&](std::int64_t p) {
      if (c.role[p] != optimize::NodeRole::kOnSurface) return;
      const Index node = static_cast<Index>(p);
      double sum[3] = {0, 0, 0};
      int n = 0;
      for (const Index* cell = inc.begin(node); cell != inc.end(node); ++cell) {
        const Index* v = mesh->cell_nodes(*cell);
        for (int k = 0; k < mesh->cell_size(*cell); ++k) {
          if (v[k] == node || c.role[v[k]] != optimize::NodeRole::kOnSurface) continue;
          for (int e = 0; e < 3; ++e) sum[e] += d[3 * v[k] + e];
          ++n;
        }
      }
      if (n == 0) return;
      for (int e = 0; e < 3; ++e) sm[3 * p + e] = 0.5 * d[3 * p + e] + 0.5 * sum[e] / n;
    });
    d.swap(sm);
  }
  // Node neighbours: the nodes of the cells around each node.
  std::vector<double> next = d;
  for (int it = 0; it < iterations; ++it) {
    tbb::parallel_for(std::int64_t{0}, np, [&](std::int64_t p) {
      if (known[p]) return;
      const Index node = static_cast<Index>(p);
      double sum[3] = {0, 0, 0};
      int n = 0;
      for (const Index* cell = inc.begin(node); cell != inc.end(node); ++cell) {
        const Index* v = mesh->cell_nodes(*cell);
        for (int k = 0; k < mesh->cell_size(*cell); ++k) {
          if (v[k] == node) continue;
          for (int e = 0; e < 3; ++e) sum[e] += d[3 * v[k] + e];
          ++n;
        }
      }
      for (int e = 0; e < 3; ++e) next[3 * p + e] = n > 0 ? sum[e] / n : 0.0;
    });
    d.swap(next);
    for (std::int64_t p = 0; p < np; ++p) {
      if (known[p]) {
        for (int e = 0; e < 3; ++e) next[3 * p + e] = d[3 * p + e];
      }
    }
  }
  // The largest fraction of the displacement (1, 1/2, 1/4) that inverts no element more.
  const optimize::QualitySnapshot before = optimize::measure_snapshot(*mesh, c, opt);
  const std::vector<double> saved = mesh->points;
  for (double t = 1; t >= 0.25; t *= 0.5) {
    for (std::size_t i = 0; i < d.size(); ++i) mesh->points[i] = saved[i] + t * d[i];
    const optimize::QualitySnapshot after = optimize::measure_snapshot(*mesh, c, opt);
    if (after.inverted_cells <= before.inverted_cells &&
        after.min_scaled_jacobian >= std::min(before.min_scaled_jacobian, 0.2)) {
      *fraction = t;
      return true;
    }
  }
  mesh->points = saved;
  return false;
}

}  // namespace

const char* repair_features_name(RepairFeatures f) {
  switch (f) {
    case RepairFeatures::kHold:
      return "hold";
    case RepairFeatures::kAnchor:
      return "anchor";
    case RepairFeatures::kFree:
      return "free";
  }
  return "unknown";
}

Result<RepairFeatures> parse_repair_features(const std::string& name) {
  if (name == "hold") return RepairFeatures::kHold;
  if (name == "anchor") return RepairFeatures::kAnchor;
  if (name == "free") return RepairFeatures::kFree;
  return Status::error(ErrorCode::kInvalidArgument,
                       "feature nodes must be 'hold', 'anchor' or 'free', got '" + name + "'");
}

// Mapped template meshes, measured on the mapped meniscus of tests/fit/test_repair.cpp
// (DISABLED_RepairMeasureOptions: 1.5 mm hexes, 0.75 mm patient voxels, an affine map
// error and three folded nodes): a target scaled Jacobian of 0.5 instead of 0.3 makes the
// shape stage's never-worse floor 0.5 for every element that starts above it, so the
// surface fit can no longer flatten hexes to 0.3 at the rims (with 0.3: min 0.300, 6.3 %
// of the hexes below 0.5; with 0.5: min 0.500, none below) at the price of a slightly
// larger surface error where a rim cannot follow the smoothed field (mean |phi| 0.003 ->
// 0.008 voxels, max 0.22 -> 0.39). Region kAll shapes the whole mesh in the first round:
// the same numbers as kBad here (every boundary node starts off the surface, so kBad's
// region is nearly the whole mesh anyway) in 3.2 s instead of 5.4 s.
optimize::OptimizeOptions repair_optimize_defaults() {
  optimize::OptimizeOptions o;
  o.region = optimize::Region::kAll;
  o.target_scaled_jacobian = 0.5;
  return o;
}

Status RepairOptions::validate() const {
  if (Status s = optimize.validate(); !s) return s;
  if (Status s = surface.validate(); !s) return s;
  if (!(std::isfinite(anchor_weight) && anchor_weight >= 0)) {
    return bad_options("anchor weight must be finite and >= 0");
  }
  if (!(std::isfinite(feature_anchor_weight) && feature_anchor_weight >= 0)) {
    return bad_options("feature anchor weight must be finite and >= 0");
  }
  if (!(std::isfinite(exclusion_weight) && exclusion_weight > 0)) {
    return bad_options("exclusion weight must be finite and positive");
  }
  if (!(std::isfinite(exclusion_clearance_mm) && exclusion_clearance_mm >= 0)) {
    return bad_options("exclusion clearance must be finite and >= 0 mm");
  }
  if (prefit_iterations < 0) return bad_options("prefit iterations must be >= 0");
  if (!(relaxed_target_scaled_jacobian >= 0 && relaxed_target_scaled_jacobian <= 1)) {
    return bad_options("relaxed target scaled Jacobian must be in [0, 1]");
  }
  if (features != RepairFeatures::kHold && features != RepairFeatures::kAnchor &&
      features != RepairFeatures::kFree) {
    return bad_options("unknown feature mode");
  }
  return Status::ok();
}

nlohmann::json RepairReport::to_json() const {
  nlohmann::json stages = nlohmann::json::array();
  for (const optimize::StageReport& s : optimize.stages) {
    stages.push_back({{"name", s.name},
                      {"iterations", s.iterations},
                      {"seconds", s.seconds},
                      {"initial_cost", s.initial_cost},
                      {"final_cost", s.final_cost},
                      {"termination", s.termination}});
  }
  return {{"boundary_nodes", boundary_nodes},
          {"interior_nodes", interior_nodes},
          {"anchored_nodes", anchored_nodes},
          {"excluded_nodes", excluded_nodes},
          {"feature_nodes", feature_nodes},
          {"field_seconds", field_seconds},
          {"seconds", seconds},
          {"optimize",
           {{"outcome", optimize::optimize_outcome_name(optimize.outcome)},
            {"before", snapshot_json(optimize.before)},
            {"after", snapshot_json(optimize.after)},
            {"free_nodes", optimize.free_nodes},
            {"problem_cells", optimize.problem_cells},
            {"rounds", optimize.rounds},
            {"stages", stages},
            {"notes", optimize.notes},
            {"seconds", optimize.seconds}}}};
}

Result<RepairReport> repair_mapped_mesh(mesh::Mesh* mesh, const image::LabelImage& patient,
                                        Label label, const std::vector<Label>& neighbours,
                                        const RepairOptions& options,
                                        const std::vector<FittedNeighbour>& fitted) {
  const auto t0 = Clock::now();
  if (mesh == nullptr) return Status::error(ErrorCode::kInvalidArgument, "repair: no mesh");
  if (Status s = options.validate(); !s) return s;
  if (mesh->dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument, "repair: the mesh has no volume cells");
  }
  const std::map<Label, std::int64_t> counts = image::label_counts(patient);
  const auto voxels = [&](Label l) {
    const auto it = counts.find(l);
    return it == counts.end() ? std::int64_t{0} : it->second;
  };
  if (label == 0 || voxels(label) == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "repair: label " + std::to_string(label) +
                                                      " has no voxel in the patient image");
  }

  for (double v : mesh->points) {
    if (!std::isfinite(v)) {
      return Status::error(ErrorCode::kInvalidArgument, "repair: a node coordinate is not finite");
    }
  }
  // Fields: the structure's surface (index 0), then one per neighbour present, on the
  // image cropped around the structure: its label's voxels and the mapped nodes, grown by
  // the field's margin, its smoothing (3 sigma) and two voxels.
  const double crop_margin =
      options.surface.margin_mm +
      3 * options.surface.smoothing_voxels * patient.geometry().spacing().maxCoeff() +
      2 * patient.geometry().spacing().maxCoeff();
  auto cropped = crop_around(patient, *mesh, label, crop_margin);
  if (!cropped) return cropped.status();
  const image::LabelImage& local = *cropped;
  const std::map<Label, std::int64_t> local_counts = image::label_counts(local);
  RepairReport report;
  optimize::NodeConstraints c;
  {
    auto f = optimize::label_boundary_field(local, label, options.surface);
    if (!f) return f.status();
    c.surfaces.push_back(std::move(*f));
  }
  std::vector<std::string> notes;
  std::vector<Label> done;
  for (const Label n : neighbours) {
    if (n == label || n == 0 || std::find(done.begin(), done.end(), n) != done.end()) continue;
    done.push_back(n);
    if (voxels(n) == 0) {
      notes.push_back("neighbour label " + std::to_string(n) + " has no voxel: not excluded");
      continue;
    }
    if (local_counts.count(n) == 0) continue;  // no voxel near this structure
    const auto mesh_field = std::find_if(fitted.begin(), fitted.end(), [&](const auto& f) {
      return f.label == n && f.field != nullptr;
    });
    if (mesh_field != fitted.end()) {
      c.surfaces.push_back(mesh_field->field);
      continue;
    }
    auto f = optimize::label_boundary_field(local, n, options.surface);
    if (!f) return f.status();
    c.surfaces.push_back(std::move(*f));
  }
  report.field_seconds = seconds_since(t0);

  // Boundary nodes: on faces of one cell only. The whole mesh is one structure, so faces
  // between its own labels (a template's parts) are interior.
  const std::int64_t np = mesh->num_points();
  const mesh::NodeCells inc = mesh::node_cells(*mesh);
  const mesh::FaceTable faces = mesh::build_faces(*mesh, inc, mesh::FaceSelection::kBoundary);
  std::vector<char> boundary(static_cast<std::size_t>(np), 0);
  for (const mesh::Face& f : faces.faces) {
    for (const Index p : mesh::face_nodes(*mesh, f)) {
      if (p >= 0) boundary[p] = 1;
    }
  }
  // Feature nodes: in two or more of the template's named surfaces.
  std::vector<char> feature(static_cast<std::size_t>(np), 0);
  if (const mesh::Attribute* tags = mesh->point_data.find(templates::kSurfaceTagsAttribute);
      tags != nullptr && tags->type == mesh::AttributeType::kInt32 && tags->components == 1 &&
      tags->count() == np) {
    for (std::int64_t p = 0; p < np; ++p) {
      const auto bits = static_cast<std::uint32_t>(tags->integer[p]);
      feature[p] = boundary[p] && std::bitset<32>(bits).count() >= 2 ? 1 : 0;
    }
  }

  c.role.assign(static_cast<std::size_t>(np), optimize::NodeRole::kFree);
  c.surface.assign(static_cast<std::size_t>(np), {-1, -1});
  c.exclusion_clearance_mm = options.exclusion_clearance_mm;
  for (std::int64_t p = 0; p < np; ++p) {
    const Index node = static_cast<Index>(p);
    if (inc.degree(node) == 0) {
      c.role[p] = optimize::NodeRole::kFixed;  // no cell: nothing to repair
      continue;
    }
    const bool feat = feature[p] != 0 && options.features != RepairFeatures::kHold;
    if (boundary[p]) {
      ++report.boundary_nodes;
      report.feature_nodes += feature[p] ? 1 : 0;
      if (!options.surface_fit) {
        c.role[p] = optimize::NodeRole::kFixed;
      } else if (!(feat && options.features == RepairFeatures::kFree)) {
        c.role[p] = optimize::NodeRole::kOnSurface;
        c.surface[p] = {0, -1};
      }
      for (int k = 1; k < static_cast<int>(c.surfaces.size()); ++k) {
        c.exclusions.push_back({node, k, options.exclusion_weight});
      }
      report.excluded_nodes += c.surfaces.size() > 1 ? 1 : 0;
    } else {
      ++report.interior_nodes;
    }
    if (c.role[p] == optimize::NodeRole::kFixed) continue;
    const double w = feat ? options.feature_anchor_weight : options.anchor_weight;
    if (w > 0) {
      const double* x = mesh->point(p);
      c.anchors.push_back({node, {x[0], x[1], x[2]}, w});
      ++report.anchored_nodes;
    }
  }

  // Pass 1, only when elements are inverted or below the targets: untangle and shape with
  // the boundary fixed and the region around the bad elements (a registration fold is
  // local). Measured on a mapped meniscus (1.5 mm hexes, 3 folded nodes, 20 inverted
  // cells): in one pass the untangling runs over the whole mesh without the surface
  // residuals (21 s), leaves elements just above its threshold (min scaled Jacobian 0.02)
  // and held nodes off their surface, and the shape stage's never-worse floors then block
  // every step. Pass 2 (surface fit) starts from valid elements above their targets.
  const optimize::QualitySnapshot mapped = optimize::measure_snapshot(*mesh, c, options.optimize);
  optimize::OptimizeReport first;
  bool two_passes = false;
  {
    optimize::OptimizeOptions o1 = options.optimize;
    o1.region = optimize::Region::kBad;
    const optimize::QualitySnapshot s0 = optimize::measure_snapshot(*mesh, c, o1);
    if (options.unfold_pass && s0.below_targets > 0) {
      optimize::NodeConstraints fixed = c;
      fixed.exclusions.clear();
      for (std::int64_t p = 0; p < np; ++p) {
        if (boundary[p]) {
          fixed.role[p] = optimize::NodeRole::kFixed;
          fixed.surface[p] = {-1, -1};
        }
      }
      // No anchors either: the optimiser's Laplacian start (which unfolds a node pushed
      // past its neighbours) moves only unanchored nodes.
      fixed.anchors.clear();
      auto r1 = optimize::optimize_mesh(*mesh, fixed, o1);
      if (!r1) return r1.status();
      first = std::move(*r1);
      two_passes = true;
    }
  }
  // The pre-fit, after the unfolding (a fold would make it fail).
  bool prefit_kept = false;
  double prefit_fraction = 0;
  if (options.prefit && options.surface_fit) {
    prefit_kept = harmonic_prefit(mesh, inc, c, feature, options.prefit_iterations,
                                  options.optimize, &prefit_fraction);
  }
  // Pass 2: the surface fit with every constraint.
  auto r = optimize::optimize_mesh(*mesh, c, options.optimize);
  if (!r) return r.status();
  report.optimize = std::move(*r);
  // Pass 3: nodes still inside a neighbour, the quality target lowered.
  if (report.optimize.after.violating_nodes > 0 &&
      options.relaxed_target_scaled_jacobian < options.optimize.target_scaled_jacobian) {
    optimize::OptimizeOptions o3 = options.optimize;
    o3.target_scaled_jacobian = options.relaxed_target_scaled_jacobian;
    o3.region = optimize::Region::kBad;
    auto r3 = optimize::optimize_mesh(*mesh, c, o3);
    if (!r3) return r3.status();
    optimize::OptimizeReport& o = report.optimize;
    for (std::string& n : o.notes) n = "surface-fit pass: " + n;
    for (optimize::StageReport st : r3->stages) {
      st.name = "relaxed " + st.name;
      o.stages.push_back(std::move(st));
    }
    o.notes.push_back("nodes inside a neighbour after the surface fit: a pass with target " +
                      std::to_string(o3.target_scaled_jacobian) + " followed");
    for (const std::string& n : r3->notes) o.notes.push_back("relaxed pass: " + n);
    o.after = r3->after;
    o.outcome = r3->outcome == optimize::OptimizeOutcome::kUnchanged
                    ? optimize::OptimizeOutcome::kTargetMissed
                    : r3->outcome;
    o.rounds += r3->rounds;
    o.seconds += r3->seconds;
  }
  if (two_passes) {
    optimize::OptimizeReport& o = report.optimize;
    std::vector<optimize::StageReport> stages;
    for (optimize::StageReport st : first.stages) {
      st.name = "boundary-fixed " + st.name;
      stages.push_back(std::move(st));
    }
    stages.insert(stages.end(), o.stages.begin(), o.stages.end());
    o.stages = std::move(stages);
    std::vector<std::string> n1;
    for (const std::string& n : first.notes) n1.push_back("boundary-fixed pass: " + n);
    o.notes.insert(o.notes.begin(), n1.begin(), n1.end());
    o.rounds += first.rounds;
    o.seconds += first.seconds;
  }
  report.optimize.before = mapped;  // as mapped, with every constraint (passes saw less)
  for (std::string& n : notes) report.optimize.notes.push_back(std::move(n));
  if (options.prefit && options.surface_fit) {
    report.optimize.notes.push_back(prefit_kept ? "pre-fit applied (fraction " +
                                                      std::to_string(prefit_fraction) + ")"
                                                : "pre-fit discarded: it inverted elements");
  }
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace voxmesh::fit
