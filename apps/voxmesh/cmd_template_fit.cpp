// voxmesh template fit-params T.json --segmentation S --label L -o T_fitted.json: fits the
// template's own parameters and a rigid (or similarity) pose to one segmented structure
// (templates/fit_params.h) and writes the fitted template file.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <variant>

#include "cli_common.h"
#include "cmd_template.h"
#include "voxmesh/templates/fit_params.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::cli {

namespace {

struct FitArgs {
  std::string input;
  std::string segmentation;
  std::string frame;
  int label = 0;
  std::string output;
  std::string json;
  std::string pose = "rigid";
  templates::FitParamsOptions options;
};

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

int run_fit(const FitArgs& a, const GlobalOptions& global) {
  if (a.label <= 0 || a.label > kMaxLabel) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument,
                      "--label: " + std::to_string(a.label) + " is outside 1..65535"));
  }
  templates::FitParamsOptions options = a.options;
  if (a.pose == "similarity") {
    options.pose = templates::FitParamsOptions::Pose::kSimilarity;
  } else if (a.pose != "rigid") {
    return report_error(Status::error(ErrorCode::kInvalidArgument,
                                      "--pose: expected rigid or similarity, got " + a.pose));
  }
  if (global.threads > 0 && options.threads == 1) options.threads = global.threads;
  if (auto s = options.validate(); !s) return report_error(s);
  if (auto s = check_outputs({{"template", a.input}, {"--segmentation", a.segmentation}},
                             {{"-o", a.output}, {"--json", a.json}});
      !s) {
    return report_error(s);
  }
  int exit_code = kExitOk;
  auto read = read_templates_cli(a.input, &exit_code);
  if (!read) return exit_code;
  if (read->size() != 1) {
    return report_input_error(Status::error(
        ErrorCode::kInvalidArgument, a.input + ": fit-params fits one template; this file lists " +
                                         std::to_string(read->size()) +
                                         " (give one of the knee's template files)"));
  }
  const templates::Template& start = read->front();
  auto seg = read_label_image_cli(a.segmentation, a.frame);
  if (!seg) return report_error(seg.status());
  const Label label = static_cast<Label>(a.label);
  auto fit = templates::fit_template_parameters(start, *seg, label, options);
  if (!fit) {
    const Status& s = fit.status();
    if (s.code() == ErrorCode::kEmptyLabels) {
      return report_error(Status::error(
          s.code(), a.segmentation + ": label " + std::to_string(label) + " has no voxels"));
    }
    if (s.code() == ErrorCode::kInvalidArgument) return report_input_error(s);
    return report_error(s);
  }
  templates::Template fitted = fit->fitted;
  const double voxel_volume = seg->geometry().voxel_volume();
  fitted.provenance = {
      {"method", std::holds_alternative<templates::MeniscusParams>(start.params)
                     ? "voxmesh template fit-params (Ceres: template surface samples in the "
                       "segmentation's signed distance map + segmentation boundary points in "
                       "the template's section distance, Cauchy loss)"
                     : "voxmesh template fit-params (Ceres, generic path: the template's level "
                       "at segmentation boundary points, Cauchy loss, numeric derivatives)"},
      {"pose", a.pose},
      {"start_template", a.input},
      {"image", a.segmentation},
      {"label", label},
      {"dice", fit->dice},
      {"surface_distance_mm",
       {{"mean", fit->distance.mean}, {"rms", fit->distance.rms}, {"max", fit->distance.max}}},
      {"segmentation_volume_mm3", voxel_volume * static_cast<double>(fit->segmentation_voxels)},
      {"template_voxels_volume_mm3", voxel_volume * static_cast<double>(fit->template_voxels)},
      {"date", utc_now()}};
  if (const auto* m = std::get_if<templates::MeniscusParams>(&fitted.params)) {
    fitted.provenance["analytic_volume_mm3"] = templates::meniscus_volume_pappus(*m);
  }
  nlohmann::json file = templates::template_to_json(fitted);
  if (auto s = write_json(file, a.output); !s) return report_error(s);

  std::printf("voxmesh template fit-params %s -> %s (%s, label %u of %s)\n", a.input.c_str(),
              a.output.c_str(), templates::template_type_name(fitted.params), label,
              a.segmentation.c_str());
  std::printf("Dice %.4f (start %.4f, candidate %s)\n", fit->dice, fit->initial_dice,
              fit->candidate.c_str());
  std::printf("surface distance: mean %.3f mm, RMS %.3f mm, max %.3f mm\n", fit->distance.mean,
              fit->distance.rms, fit->distance.max);
  std::printf("%d iterations, %s, %.2f s\n", fit->iterations, fit->termination.c_str(),
              fit->seconds);
  if (!a.json.empty()) {
    nlohmann::json j = {{"template", a.input},
                        {"segmentation", a.segmentation},
                        {"label", label},
                        {"output", a.output},
                        {"pose", a.pose},
                        {"dice", fit->dice},
                        {"initial_dice", fit->initial_dice},
                        {"candidate", fit->candidate},
                        {"segmentation_voxels", fit->segmentation_voxels},
                        {"template_voxels", fit->template_voxels},
                        {"surface_distance_mm",
                         {{"mean", fit->distance.mean},
                          {"rms", fit->distance.rms},
                          {"max", fit->distance.max},
                          {"points", fit->distance.count}}},
                        {"iterations", fit->iterations},
                        {"termination", fit->termination},
                        {"initial_cost", fit->initial_cost},
                        {"final_cost", fit->final_cost},
                        {"scale", fit->scale},
                        {"seconds", fit->seconds},
                        {"fitted", file}};
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  return kExitOk;
}

}  // namespace

TemplateSub add_template_fit(CLI::App* group, const GlobalOptions& global) {
  auto a = std::make_shared<FitArgs>();
  CLI::App* app = group->add_subcommand(
      "fit-params",
      "Fit a template's parameters and pose to one label of a segmentation (Ceres); write "
      "the fitted template file and report Dice and surface distance");
  app->add_option("template", a->input, "Template file (.json, one template)")->required();
  app->add_option("--segmentation", a->segmentation, "Label image of the structure")->required();
  app->add_option("--label", a->label, "The structure's label in the segmentation")->required();
  app->add_option("-o,--output", a->output, "Fitted template file (.json)")->required();
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  app->add_option("--pose", a->pose, "rigid (default) or similarity (+ a uniform scale)");
  app->add_option("--max-iterations", a->options.max_iterations,
                  "Ceres iterations of the final solve (default 100)");
  app->add_option("--loss-scale", a->options.loss_scale_mm,
                  "Cauchy loss scale in mm (default 0: the largest voxel spacing)");
  app->add_option("--angular-samples", a->options.angular_samples,
                  "Template surface samples along the ring (default 72)");
  app->add_option("--section-samples", a->options.section_samples,
                  "Template surface samples across each face (default 8)");
  app->add_option("--boundary-points", a->options.boundary_points,
                  "Segmentation boundary points pulled onto the template (default 4000; 0: off)");
  app->add_option("--fit-threads", a->options.threads, "Ceres threads (default 1)");
  add_frame_option(app, &a->frame);
  set_help_footer(app,
                  "voxmesh template fit-params templates/medial_meniscus.json "
                  "--segmentation knee.nrrd --label 10 -o medial_fitted.json");
  return {app, [a, &global] { return run_fit(*a, global); }};
}

}  // namespace voxmesh::cli
