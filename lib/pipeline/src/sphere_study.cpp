#include "voxmesh/pipeline/sphere_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>

#include "voxmesh/core/timer.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::pipeline {
namespace {

bool strip_suffix(std::string& name, const std::string& suffix) {
  if (name.size() <= suffix.size() ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return false;
  }
  name.resize(name.size() - suffix.size());
  return true;
}

Result<VoxelMeshOptions> method_options(const std::string& method, double shift_factor) {
  VoxelMeshOptions o;
  if (method == "marching" || method == "marching-smooth") {
    // `voxmesh mesh --element tet --boundary marching [--smooth-iterations 20]`, with its
    // default sliver repair (and, smoothed, its default field sigma 0).
    o.element = voxel::ElementType::kTet6;
    o.marching = MarchingSettings{};
    o.sliver_repair = boundary::SliverRepairOptions{};
    if (method == "marching-smooth") {
      o.smoothing.iterations = 20;
      o.marching->sigma_voxels = 0;
    }
    return o;
  }
  std::string element = method;
  const bool smooth = strip_suffix(element, "-smooth");
  const bool shift = smooth || strip_suffix(element, "-shift");
  // Graded (e_max = 8 e_min): tet6 or hybrid (the graded reading of hex).
  const bool graded = strip_suffix(element, "-graded");
  if (graded && element == "hybrid") element = "hex";
  if (graded && element != "tet6" && element != "hex") element = "?";
  auto type = voxel::parse_element_type(element);
  if (!type) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "validate sphere: unknown method '" + method + "'");
  }
  o.element = *type;
  if (graded) o.octree.max_level = 3;
  if (shift) {
    o.shift.surface_factor = shift_factor;
    o.shift.interface_factor = shift_factor;
  }
  if (smooth) {
    // `voxmesh mesh --shift S --improve --smooth-surface`: the optimiser slides surface and
    // interface nodes onto smooth label surfaces while keeping every element valid.
    ImproveSettings improve;
    improve.smooth_surface = true;
    o.improve = improve;
  }
  return o;
}

}  // namespace

const std::vector<std::string>& sphere_study_methods() {
  static const std::vector<std::string> methods = {"hex",
                                                   "hex-shift",
                                                   "hex-smooth",
                                                   "tet5",
                                                   "tet5-shift",
                                                   "tet6",
                                                   "tet6-shift",
                                                   "tet6-graded",
                                                   "tet6-graded-shift",
                                                   "hybrid-graded",
                                                   "hybrid-graded-shift",
                                                   "marching",
                                                   "marching-smooth"};
  return methods;
}

const std::vector<std::string>& sphere_study_default_methods() {
  static const std::vector<std::string> methods = {"hex",        "hex-shift", "tet5",
                                                   "tet5-shift", "tet6",      "tet6-shift"};
  return methods;
}

fem::ShellModel SphereStudyOptions::model() const {
  fem::ShellModel m = shells == 3 ? fem::standard_three_shell() : fem::standard_four_shell();
  // The skull is the second-outermost shell in both models.
  if (anisotropic_skull != 1)
    m = fem::with_anisotropic_shell(m, m.num_shells() - 2, anisotropic_skull);
  return m;
}

Status SphereStudyOptions::validate() const {
  auto bad = [](const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); };
  if (!(voxel_mm > 0) || !std::isfinite(voxel_mm))
    return bad("validate sphere: --voxel must be > 0 mm");
  if (shells != 3 && shells != 4) return bad("validate sphere: --shells must be 3 or 4");
  if (!(anisotropic_skull > 0) || !std::isfinite(anisotropic_skull)) {
    return bad("validate sphere: --anisotropic-skull must be a ratio > 0");
  }
  if (!(margin_mm >= 0) || !std::isfinite(margin_mm))
    return bad("validate sphere: margin must be >= 0 mm");
  if (!uniform_field && !dipoles) return bad("validate sphere: nothing to run");
  for (const std::string& m : methods) {
    const auto& all = sphere_study_methods();
    if (std::find(all.begin(), all.end(), m) == all.end()) {
      std::string list;
      for (const auto& a : all) list += (list.empty() ? "" : ", ") + a;
      return bad("validate sphere: unknown method '" + m + "' (methods: " + list + ")");
    }
  }
  if (Status s = method_options("hex-shift", shift_factor).value().shift.validate(); !s) return s;
  fem::SphereValidationOptions v = validation;
  v.model = model();
  return v.validate();
}

Result<SphereStudy> run_sphere_study(const SphereStudyOptions& options,
                                     const std::function<void(const std::string&)>& log) {
  if (Status s = options.validate(); !s) return s;
  SphereStudy study;
  study.model = options.model();
  study.voxel_mm = options.voxel_mm;
  fem::SphereValidationOptions validation = options.validation;
  validation.model = study.model;
  const Label exterior = validation.resolved_exterior_label();

  // An even number of voxels per axis: the centre (origin) is a voxel corner, so the
  // phantom is symmetric under the octant reflections.
  const double margin =
      options.margin_mm > 0 ? options.margin_mm : std::max(2 * options.voxel_mm, 4.0);
  const double half = std::ceil((study.model.radii_mm.back() + margin) / options.voxel_mm - 1e-9);
  study.box_mm = 2 * half * options.voxel_mm;
  validate::SpherePhantomOptions phantom;
  phantom.radii = study.model.radii_mm;
  phantom.voxel_mm = options.voxel_mm;
  phantom.extent_mm = study.box_mm;
  auto spheres = validate::make_sphere_phantom(phantom);
  if (!spheres) return spheres.status();
  image::LabelImage embedded = *spheres;
  for (Label& l : embedded.labels()) {
    if (l == kBackground) l = exterior;
  }

  const std::vector<std::string>& methods =
      options.methods.empty() ? sphere_study_default_methods() : options.methods;
  for (const std::string& method : methods) {
    SphereMethodResult result;
    result.method = method;
    auto mesher = method_options(method, options.shift_factor);
    if (!mesher) return mesher.status();
    if (options.uniform_field) {
      auto t0 = std::chrono::steady_clock::now();
      auto meshed = mesh_label_image(embedded, *mesher);
      if (!meshed) return meshed.status();
      result.mesh_s += seconds_since(t0);
      t0 = std::chrono::steady_clock::now();
      auto l1 = fem::solve_uniform_field_problem(meshed->mesh, validation);
      if (!l1) return Status::error(l1.status().code(), method + ": " + l1.status().message());
      result.solve_s += seconds_since(t0);
      result.uniform_field = std::move(*l1);
      if (options.keep_meshes) result.embedded_mesh = std::move(meshed->mesh);
      if (log) {
        log(method + ": l = 1 on " + std::to_string(result.uniform_field->nodes) + " nodes, " +
            std::to_string(result.uniform_field->solve.iterations) + " CG iterations");
      }
    }
    auto t0 = std::chrono::steady_clock::now();
    auto meshed = mesh_label_image(*spheres, *mesher);
    if (!meshed) return meshed.status();
    result.mesh_s += seconds_since(t0);
    result.nodes = meshed->mesh.num_points();
    result.elements = meshed->mesh.num_cells();
    if (options.dipoles) {
      t0 = std::chrono::steady_clock::now();
      auto dipoles = fem::solve_dipole_problems(meshed->mesh, validation);
      if (!dipoles)
        return Status::error(dipoles.status().code(), method + ": " + dipoles.status().message());
      result.solve_s += seconds_since(t0);
      result.dipoles = std::move(*dipoles);
      if (log) {
        log(method + ": " +
            std::to_string(result.dipoles->groups.size() * validation.dipole_directions) +
            " dipoles on " + std::to_string(result.nodes) + " nodes");
      }
    }
    study.methods.push_back(std::move(result));
  }
  return study;
}

}  // namespace voxmesh::pipeline
