// voxmesh fit --template T.json --segmentation S --label L -o OUT: a template's pre-mesh
// deformed onto one segmented structure (lib/fit/fit_structure.h);
// voxmesh fit knee --segmentation S -o knee.vtu: every structure of a knee in one mesh
// (lib/fit/fit_knee.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "cmd_template.h"
#include "voxmesh/fit/fit_knee.h"
#include "voxmesh/fit/fit_structure.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/templates/template.h"

#ifndef VOXMESH_TEMPLATES_DIR
#define VOXMESH_TEMPLATES_DIR "templates"
#endif

namespace voxmesh::cli {

namespace {

// Options both forms share.
struct FitCommonArgs {
  std::string segmentation;
  std::string frame;
  std::string output;
  std::string json;
  std::string element = "hex";
  double size_mm = fit::FitOptions{}.mesh.size_mm;
  double spacing_mm = 0;
  bool no_repair = false;
  bool no_bspline = false;
  bool no_surface_fit = false;
  double bspline_grid_mm = fit::FitOptions{}.registration.bspline_grid_mm;
  double bone_bspline_grid_mm = fit::FitOptions{}.bone_bspline_grid_mm;
  int bspline_levels = static_cast<int>(fit::FitOptions{}.registration.bspline_shrink.size());
  int bspline_iterations = fit::FitOptions{}.registration.bspline_iterations;
};

struct FitArgs {
  FitCommonArgs common;
  std::string template_file;
  std::string template_mesh;
  int label = 0;
  // knee
  std::string knee_file = std::string(VOXMESH_TEMPLATES_DIR) + "/default_right_knee.json";
  std::string map;
  bool cartilage_alone = false;
  bool no_separation = false;
  bool label_exclusion = false;
};

void add_common_options(CLI::App* app, FitCommonArgs* a) {
  app->add_option("--segmentation", a->segmentation, "Patient label image")->required();
  add_frame_option(app, &a->frame);
  app->add_option("-o,--output", a->output,
                  "Fitted volume mesh (.vtu .vtk .msh .inp .feb .mesh .v)")
      ->required();
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  app->add_option("--element", a->element,
                  "Element type of the template pre-mesh: hex, tet5 or tet6 (default hex)");
  app->add_option("--size", a->size_mm,
                  "Element edge length of the template pre-mesh in mm (default 1.5)");
  app->add_option("--spacing", a->spacing_mm,
                  "Registration grid spacing in mm (default: the segmentation's largest "
                  "spacing, clamped to 0.5..2)");
  app->add_flag("--no-repair", a->no_repair,
                "Skip the optimiser: the mapped mesh as the registration left it");
  app->add_flag("--no-bspline", a->no_bspline, "Linear registration only (no B-spline stage)");
  app->add_option("--bspline-grid", a->bspline_grid_mm,
                  "B-spline control-point spacing of the first level in mm (default 20)");
  app->add_option("--bone-bspline-grid", a->bone_bspline_grid_mm,
                  "The same for the femur and tibia (default 40; 0: --bspline-grid)");
  app->add_option("--bspline-levels", a->bspline_levels,
                  "B-spline levels, each halving the spacing (1..4, default 2)");
  app->add_option("--bspline-iterations", a->bspline_iterations,
                  "B-spline optimiser iterations per level (default 50)");
  app->add_flag("--no-surface-fit", a->no_surface_fit,
                "Repair only validity and shape; boundary nodes stay where the mapping put them");
}

Result<fit::FitOptions> fit_options(const FitCommonArgs& a, const GlobalOptions& global) {
  fit::FitOptions o;
  auto element = voxel::parse_element_type(a.element);
  if (!element) return element.status();
  o.mesh.element = *element;
  o.mesh.size_mm = a.size_mm;
  o.images.spacing_mm = a.spacing_mm;
  o.registration.bspline = !a.no_bspline;
  o.registration.bspline_grid_mm = a.bspline_grid_mm;
  o.bone_bspline_grid_mm = a.bone_bspline_grid_mm;
  o.registration.bspline_iterations = a.bspline_iterations;
  if (a.bspline_levels < 1 || a.bspline_levels > 4) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "fit: --bspline-levels must be in 1..4, got " + std::to_string(a.bspline_levels));
  }
  // Coarse levels on a shrunk grid, the finest two at full resolution and half of it.
  o.registration.bspline_shrink.assign(static_cast<std::size_t>(a.bspline_levels), 1);
  o.registration.bspline_smoothing_mm.assign(static_cast<std::size_t>(a.bspline_levels), 0.0);
  for (int l = 0; l + 1 < a.bspline_levels; ++l) {
    o.registration.bspline_shrink[static_cast<std::size_t>(l)] = 2;
    o.registration.bspline_smoothing_mm[static_cast<std::size_t>(l)] = 1.0;
  }
  o.registration.threads = global.threads;
  o.repair = !a.no_repair;
  o.repair_options.surface_fit = !a.no_surface_fit;
  o.repair_options.optimize.num_threads = global.threads;
  if (auto s = o.validate(); !s) return s;
  return o;
}

void print_structure(const fit::StructureFitReport& r) {
  const auto& q = r.fitted_quality;
  const auto& f = r.fitted_score;
  std::printf("%s -> label %u: %lld cells, %lld nodes, %.1f s\n", r.name.c_str(),
              static_cast<unsigned>(r.patient_label), static_cast<long long>(r.cells),
              static_cast<long long>(r.nodes), r.seconds.total);
  std::printf("  Dice %.4f (mapped %.4f), surface distance mean %.3f / p95 %.3f / max %.3f mm\n",
              f.dice, r.mapped_score.dice, f.distance.mean, f.distance.p95, f.distance.max);
  std::printf("  volume %.6g mm^3 (label %.6g), inverted %lld after mapping, %lld after repair\n",
              f.mesh_volume_mm3, f.label_volume_mm3,
              static_cast<long long>(r.mapped_quality.inverted),
              static_cast<long long>(q.inverted));
  if (q.hexes > 0)
    std::printf("  hex scaled Jacobian min %.3f, 1%% %.3f, 5%% %.3f, %.1f%% >= 0.5\n", q.hex_min_sj,
                q.hex_p1_sj, q.hex_p5_sj, 100 * q.hex_fraction_sj_05);
  if (q.tets > 0)
    std::printf("  tet scaled Jacobian min %.3f, min dihedral %.2f deg\n", q.tet_min_sj,
                q.tet_min_dihedral_deg);
  const auto& t = r.seconds;
  std::printf(
      "  seconds: template mesh %.1f, distance maps %.1f, registration %.1f, mapping %.2f, "
      "repair %.1f, score %.1f\n",
      t.template_mesh, t.distance_maps, t.registration, t.mapping, t.repair, t.score);
}

int run_fit_structure(const FitArgs& a, const GlobalOptions& global) {
  if (a.template_file.empty())
    return report_error(Status::error(ErrorCode::kInvalidArgument,
                                      "fit: --template is required (or use 'voxmesh fit knee')"));
  if (a.label <= 0 || a.label > kMaxLabel) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument,
                      "fit: --label is required, a structure label in 1..65535 (got " +
                          std::to_string(a.label) + ")"));
  }
  auto options = fit_options(a.common, global);
  if (!options) return report_error(options.status());
  if (auto s = check_outputs({{"--template", a.template_file},
                              {"--segmentation", a.common.segmentation},
                              {"--template-mesh", a.template_mesh}},
                             {{"-o", a.common.output}, {"--json", a.common.json}});
      !s) {
    return report_error(s);
  }
  if (auto s = io::check_mesh_output_path(a.common.output, 3); !s) return report_error(s);
  int exit_code = kExitOk;
  auto list = read_templates_cli(a.template_file, &exit_code);
  if (!list) return exit_code;
  if (list->size() != 1) {
    return report_error(Status::error(
        ErrorCode::kInvalidArgument,
        "fit: " + a.template_file + " holds " + std::to_string(list->size()) +
            " templates; give one template (or use 'voxmesh fit knee' for a knee file)"));
  }
  std::optional<mesh::Mesh> template_mesh;
  if (!a.template_mesh.empty()) {
    auto m = io::read_mesh(a.template_mesh);
    if (!m) return report_error(m.status());
    template_mesh = std::move(*m);
  }
  auto image = read_label_image_cli(a.common.segmentation, a.common.frame);
  if (!image) return report_error(image.status());
  auto fitted = fit::fit_structure((*list)[0], template_mesh ? &*template_mesh : nullptr, *image,
                                   static_cast<Label>(a.label), {}, *options);
  if (!fitted) return report_input_error(fitted.status());
  if (auto s = io::write_mesh(fitted->mesh, a.common.output); !s) return report_error(s);
  print_structure(fitted->report);
  std::printf("wrote %s\n", a.common.output.c_str());
  if (!a.common.json.empty()) {
    nlohmann::json j = {{"segmentation", a.common.segmentation},
                        {"template", a.template_file},
                        {"output", a.common.output},
                        {"structure", fitted->report.to_json()}};
    if (auto s = write_json(j, a.common.json); !s) return report_error(s);
  }
  return fitted->report.fitted_quality.inverted == 0 ? kExitOk : kExitQuality;
}

int run_fit_knee(const FitArgs& a, const GlobalOptions& global) {
  auto options = fit_options(a.common, global);
  if (!options) return report_error(options.status());
  fit::KneeFitOptions knee_options;
  knee_options.structure = *options;
  knee_options.cartilage_with_bone = !a.cartilage_alone;
  knee_options.separate = !a.no_separation;
  knee_options.exclude_fitted_meshes = !a.label_exclusion;
  knee_options.separation.floor_scaled_jacobian =
      options->repair_options.optimize.target_scaled_jacobian;
  std::vector<fit::KneeStructure> map = fit::default_knee_map();
  if (!a.map.empty()) {
    auto parsed = fit::parse_knee_map(a.map);
    if (!parsed) return report_error(parsed.status());
    map = std::move(*parsed);
    knee_options.skip_empty = false;  // labels the user asked for must be there
  }
  if (auto s =
          check_outputs({{"--templates", a.knee_file}, {"--segmentation", a.common.segmentation}},
                        {{"-o", a.common.output}, {"--json", a.common.json}});
      !s) {
    return report_error(s);
  }
  if (auto s = io::check_mesh_output_path(a.common.output, 3); !s) return report_error(s);
  int exit_code = kExitOk;
  auto knee = read_templates_cli(a.knee_file, &exit_code);
  if (!knee) return exit_code;
  auto image = read_label_image_cli(a.common.segmentation, a.common.frame);
  if (!image) return report_error(image.status());
  auto fitted = fit::fit_knee(*knee, *image, map, knee_options);
  if (!fitted) return report_input_error(fitted.status());
  for (const auto& [role, why] : fitted->report.skipped)
    std::printf("skipped %s: %s\n", role.c_str(), why.c_str());
  bool valid = true;
  for (const auto& r : fitted->report.structures) {
    print_structure(r);
    valid &= r.fitted_quality.inverted == 0;
  }
  if (knee_options.separate && !fitted->report.separation.is_null()) {
    const nlohmann::json& sep = fitted->report.separation;
    std::printf(
        "separation: %lld nodes inside another structure (max %.3f mm) -> %lld (max %.3f "
        "mm), %d round(s), %.1f s\n",
        static_cast<long long>(sep["inside_before"].get<std::int64_t>()),
        sep["max_depth_before_mm"].get<double>(),
        static_cast<long long>(sep["inside_after"].get<std::int64_t>()),
        sep["max_depth_after_mm"].get<double>(), sep["rounds"].get<int>(),
        sep["seconds"].get<double>());
  }
  std::printf("interpenetration: max depth %.3f mm\n", fitted->report.max_penetration_mm);
  if (auto s = io::write_mesh(fitted->mesh, a.common.output); !s) return report_error(s);
  std::printf("wrote %s: %lld cells, %lld nodes, %zu face sets, %.1f s\n", a.common.output.c_str(),
              static_cast<long long>(fitted->mesh.num_cells()),
              static_cast<long long>(fitted->mesh.num_points()), fitted->mesh.face_sets.size(),
              fitted->report.seconds);
  if (!a.common.json.empty()) {
    nlohmann::json j = {{"segmentation", a.common.segmentation},
                        {"templates", a.knee_file},
                        {"output", a.common.output},
                        {"knee", fitted->report.to_json()}};
    if (auto s = write_json(j, a.common.json); !s) return report_error(s);
  }
  return valid ? kExitOk : kExitQuality;
}

}  // namespace

Command add_fit_command(CLI::App& root, const GlobalOptions& global) {
  auto args = std::make_shared<FitArgs>();
  CLI::App* app = root.add_subcommand(
      "fit",
      "Deform a template's pre-mesh onto a segmented structure (registration, node "
      "mapping, repair), or a whole knee with 'fit knee'");
  app->require_subcommand(0, 1);
  app->add_option("--template", args->template_file, "Template file (.json), one template");
  app->add_option("--label", args->label, "The structure's label in the segmentation");
  app->add_option("--template-mesh", args->template_mesh,
                  "The template's pre-mesh (default: meshed from the template, 'template "
                  "mesh')");
  // The structure form's own options are not required by CLI11: 'fit knee' has none of
  // them; run_fit_structure checks them.
  auto common = std::make_shared<FitCommonArgs>();
  CLI::App* knee = app->add_subcommand(
      "knee", "Fit every structure of a knee file onto one segmentation, in one mesh");
  knee->add_option("--templates", args->knee_file,
                   "Knee file (default: the bundled templates/default_right_knee.json)");
  knee->add_option("--map", args->map,
                   "ROLE=LABEL,... (default femur=5,tibia=6,femoral_cartilage=1,"
                   "medial_tibial_cartilage=2,lateral_tibial_cartilage=3,medial_meniscus=10,"
                   "lateral_meniscus=9; roles left out are not fitted)");
  knee->add_flag("--cartilage-alone", args->cartilage_alone,
                 "Register each cartilage on its own, its bone's linear map among the starts "
                 "(default: together with its bone first)");
  knee->add_flag("--label-exclusion", args->label_exclusion,
                 "Exclude each structure from the others by their labels only (default: from "
                 "the structures fitted before it by their fitted meshes)");
  knee->add_flag("--no-separation", args->no_separation,
                 "Leave the fitted structures as repaired (default: nodes inside another "
                 "structure are moved out onto its surface, cells kept valid)");
  add_common_options(knee, &args->common);
  set_help_footer(knee, "voxmesh fit knee --segmentation knee.nii.gz -o knee.vtu --json r.json");
  // The structure form parses the same options into its own copy (CLI11 options belong to
  // one app); the chosen form's copy is used.
  add_common_options(app, common.get());
  for (CLI::Option* o : app->get_options())
    if (o->get_required() && o->get_name() != "--help") o->required(false);
  set_help_footer(app,
                  "voxmesh fit --template templates/medial_meniscus.json --segmentation "
                  "knee.nii.gz --label 10 -o meniscus.vtu --json r.json");
  return {app, [args, common, knee, &global] {
            if (knee->parsed()) return run_fit_knee(*args, global);
            FitArgs a = *args;
            a.common = *common;
            if (a.common.segmentation.empty() || a.common.output.empty())
              return report_error(Status::error(ErrorCode::kInvalidArgument,
                                                "fit: --segmentation and -o are required"));
            return run_fit_structure(a, global);
          }};
}

}  // namespace voxmesh::cli
