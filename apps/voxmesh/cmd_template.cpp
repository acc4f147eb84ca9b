// voxmesh template info | voxelise (and the group that mesh and fit-params join).
#include "cmd_template.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "voxmesh/io/image_io.h"
#include "voxmesh/templates/measure.h"
#include "voxmesh/templates/parameters.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::cli {

namespace tpl = voxmesh::templates;

int report_input_error(const Status& status) {
  if (status.code() == ErrorCode::kInvalidArgument) {
    std::fprintf(stderr, "voxmesh: error: %s\n", status.message().c_str());
    return kExitInvalidInput;
  }
  return report_error(status);
}

Result<std::vector<tpl::Template>> read_templates_cli(const std::string& path, int* exit_code) {
  auto r = tpl::read_templates(path);
  if (!r) *exit_code = report_input_error(r.status());
  return r;
}

namespace {

nlohmann::json box_json(const tpl::Box& b) {
  return {{"lo", {b.lo.x(), b.lo.y(), b.lo.z()}},
          {"hi", {b.hi.x(), b.hi.y(), b.hi.z()}},
          {"size", {b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y(), b.hi.z() - b.lo.z()}}};
}

// ---- info ----

struct TemplateInfoArgs {
  std::string input;
  std::string json;
  double step_mm = tpl::MeasureOptions{}.grid_step_mm;
};

int run_template_info(const TemplateInfoArgs& args) {
  if (!(args.step_mm > 0) || !std::isfinite(args.step_mm)) {
    return report_error(Status::error(ErrorCode::kInvalidArgument, "--step: must be > 0 mm"));
  }
  if (auto s = check_outputs({{"input", args.input}}, {{"--json", args.json}}); !s) {
    return report_error(s);
  }
  int code = kExitOk;
  auto templates = read_templates_cli(args.input, &code);
  if (!templates) return code;
  nlohmann::json report;
  report["file"] = args.input;
  report["templates"] = nlohmann::json::array();
  double total_volume = 0, total_area = 0;
  tpl::Box all;
  bool first = true;
  for (const tpl::Template& t : *templates) {
    auto shape = tpl::make_shape(t);
    tpl::MeasureOptions mo;
    mo.grid_step_mm = args.step_mm;
    auto m = tpl::measure_shape(*shape, mo);
    if (!m) return report_error(m.status());
    nlohmann::json j;
    j["name"] = t.name;
    j["type"] = tpl::template_type_name(t.params);
    j["label"] = t.label;
    j["definition"] = tpl::template_to_json(t);
    nlohmann::json params = nlohmann::json::object();
    for (const auto& p : tpl::shape_parameters(t)) {
      params[p.key] = {{"value", p.value}, {"lower", p.lower}, {"upper", p.upper}};
    }
    j["shape_parameters"] = params;
    j["volume_quadrature_mm3"] = m->volume_mm3;
    j["area_mm2"] = m->area_mm2;
    j["bounding_box"] = box_json(m->bounding_box);
    j["quadrature_step_mm"] = m->grid_step_mm;
    std::printf("%s '%s' (label %d)\n", j["type"].get<std::string>().c_str(), t.name.c_str(),
                t.label);
    if (const auto* men = std::get_if<tpl::MeniscusParams>(&t.params)) {
      const double pappus = tpl::meniscus_volume_pappus(*men);
      j["volume_analytic_mm3"] = pappus;
      j["volume_relative_difference"] = (m->volume_mm3 - pappus) / pappus;
      std::printf("  side %s, Theta %.4g deg\n",
                  men->side == tpl::MeniscusParams::Side::kMedial ? "medial" : "lateral",
                  men->angle_deg);
      for (const auto& [key, q] :
           {std::pair{"r_inner", men->r_inner}, std::pair{"r_outer", men->r_outer},
            std::pair{"h_inner", men->h_inner}, std::pair{"h_outer", men->h_outer}}) {
        std::printf("  %-8s [%.6g, %.6g, %.6g] mm, mm/rad, mm/rad^2\n", key, q[0], q[1], q[2]);
      }
      const auto& f = men->frame;
      std::printf("  frame origin (%.4f, %.4f, %.4f) mm%s\n", f.origin.x(), f.origin.y(),
                  f.origin.z(), f.mirrored() ? ", mirrored" : "");
      std::printf("  volume: Pappus %.3f mm^3, quadrature %.3f mm^3 (%+.4f %%)\n", pappus,
                  m->volume_mm3, 100 * (m->volume_mm3 - pappus) / pappus);
    } else {
      for (const auto& p : tpl::shape_parameters(t)) {
        std::printf("  %-28s %.6g\n", p.key.c_str(), p.value);
      }
      std::printf("  volume: quadrature %.3f mm^3\n", m->volume_mm3);
    }
    const auto& b = m->bounding_box;
    std::printf("  surface area %.3f mm^2 (ray quadrature, step %.3g mm)\n", m->area_mm2,
                m->grid_step_mm);
    std::printf("  bounding box (%.2f, %.2f, %.2f) .. (%.2f, %.2f, %.2f) mm, %.2f x %.2f x %.2f\n",
                b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(), b.hi.y(), b.hi.z(), b.hi.x() - b.lo.x(),
                b.hi.y() - b.lo.y(), b.hi.z() - b.lo.z());
    total_volume += m->volume_mm3;
    total_area += m->area_mm2;
    if (first) {
      all = b;
      first = false;
    } else {
      all.lo = all.lo.cwiseMin(b.lo);
      all.hi = all.hi.cwiseMax(b.hi);
    }
    report["templates"].push_back(j);
  }
  report["totals"] = {{"templates", templates->size()},
                      {"volume_quadrature_mm3", total_volume},
                      {"area_mm2", total_area},
                      {"bounding_box", box_json(all)}};
  if (templates->size() > 1) {
    std::printf("total: %zu templates, volume %.3f mm^3, area %.3f mm^2\n", templates->size(),
                total_volume, total_area);
  }
  if (!args.json.empty()) {
    if (auto s = write_json(report, args.json); !s) return report_error(s);
  }
  return kExitOk;
}

// ---- voxelise ----

struct VoxeliseArgs {
  std::string input;
  std::string output;
  std::string json;
  tpl::VoxeliseOptions options;
};

int run_voxelise(const VoxeliseArgs& args, const GlobalOptions& global) {
  if (auto s = args.options.validate(); !s) return report_error(s);
  if (auto s = check_outputs({{"input", args.input}}, {{"-o", args.output}, {"--json", args.json}});
      !s) {
    return report_error(s);
  }
  int code = kExitOk;
  auto templates = read_templates_cli(args.input, &code);
  if (!templates) return code;
  auto r = tpl::voxelise(*templates, args.options);
  if (!r) return report_error(r.status());
  if (auto s = io::write_label_image(r->image, args.output); !s) return report_error(s);
  const auto& g = r->image.geometry();
  const double vv = g.voxel_volume();
  if (!global.quiet) {
    std::printf("wrote %s: %lld x %lld x %lld voxels of %.4g mm, supersample %d\n",
                args.output.c_str(), static_cast<long long>(g.size()[0]),
                static_cast<long long>(g.size()[1]), static_cast<long long>(g.size()[2]),
                args.options.voxel_mm, args.options.supersample);
  }
  nlohmann::json report;
  report["output"] = args.output;
  report["size"] = g.size();
  report["voxel_mm"] = args.options.voxel_mm;
  report["supersample"] = args.options.supersample;
  report["origin"] = {g.origin().x(), g.origin().y(), g.origin().z()};
  report["labels"] = nlohmann::json::array();
  for (const tpl::Template& t : *templates) {
    auto shape = tpl::make_shape(t);
    double analytic = 0;
    const char* how = "quadrature";
    if (const auto* men = std::get_if<tpl::MeniscusParams>(&t.params)) {
      analytic = tpl::meniscus_volume_pappus(*men);
      how = "Pappus";
    } else {
      auto m = tpl::measure_shape(*shape);
      if (!m) return report_error(m.status());
      analytic = m->volume_mm3;
    }
    const std::int64_t n = r->voxel_counts.at(t.label);
    const double vox = static_cast<double>(n) * vv;
    const double rel = (vox - analytic) / analytic;
    std::printf("  label %5d %-26s %10lld voxels %12.3f mm^3, %s %12.3f mm^3 (%+.3f %%)\n", t.label,
                t.name.c_str(), static_cast<long long>(n), vox, how, analytic, 100 * rel);
    report["labels"].push_back({{"label", t.label},
                                {"name", t.name},
                                {"voxels", n},
                                {"voxel_volume_mm3", vox},
                                {"analytic_volume_mm3", analytic},
                                {"analytic_method", how},
                                {"relative_difference", rel}});
  }
  report["overlap_samples"] = r->overlap_samples;
  report["overlaps"] = nlohmann::json::array();
  for (const auto& [pair, count] : r->overlap_pairs) {
    report["overlaps"].push_back({{"labels", {pair.first, pair.second}}, {"samples", count}});
    warn("templates with labels " + std::to_string(pair.first) + " and " +
         std::to_string(pair.second) + " overlap in " + std::to_string(count) +
         " samples (given to the earlier one in the file)");
  }
  if (!args.json.empty()) {
    if (auto s = write_json(report, args.json); !s) return report_error(s);
  }
  return kExitOk;
}

}  // namespace

TemplateSub add_template_info(CLI::App* group, const GlobalOptions&) {
  auto args = std::make_shared<TemplateInfoArgs>();
  CLI::App* app = group->add_subcommand(
      "info",
      "Print a template's parameters, volume (Pappus for menisci, ray quadrature for all), "
      "surface area and bounding box; a knee file: each template and the totals");
  app->add_option("template", args->input, "Template or knee file (.json)")->required();
  app->add_option("--json", args->json, "Also write the report as JSON");
  app->add_option("--step", args->step_mm, "Ray grid step of the quadrature (mm)")
      ->capture_default_str();
  set_help_footer(app, "voxmesh template info templates/medial_meniscus.json --json info.json");
  return {app, [args] { return run_template_info(*args); }};
}

TemplateSub add_template_voxelise(CLI::App* group, const GlobalOptions& global) {
  auto args = std::make_shared<VoxeliseArgs>();
  CLI::App* app = group->add_subcommand(
      "voxelise",
      "Write a label image of the template(s): voxel centre inside, or the majority of K^3 "
      "sub-samples; a knee file gives all of its templates in one image");
  app->add_option("template", args->input, "Template or knee file (.json)")->required();
  app->add_option("-o,--output", args->output, "Output image (.nii.gz .nii .nrrd .mha .v ...)")
      ->required();
  app->add_option("--voxel", args->options.voxel_mm, "Voxel edge (mm)")->capture_default_str();
  app->add_option("--supersample", args->options.supersample,
                  "K: majority of K^3 sub-samples per voxel (1: the voxel centre)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  app->add_option("--margin", args->options.margin_mm, "Background around the templates (mm)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--json", args->json, "Also write the report as JSON");
  set_help_footer(app,
                  "voxmesh template voxelise templates/medial_meniscus.json -o m.nii.gz --voxel "
                  "0.25 --supersample 2");
  return {app, [args, &global] { return run_voxelise(*args, global); }};
}

Command add_template_command(CLI::App& root, const GlobalOptions& global) {
  CLI::App* group = root.add_subcommand(
      "template", "Knee templates: inspect, voxelise, pre-mesh and fit parameterised shapes");
  group->require_subcommand(1);
  // One line per subcommand: add_template_mesh(group, global) (cmd_template_mesh.cpp) and
  // add_template_fit(group, global) (cmd_template_fit.cpp, "fit-params") join the list.
  auto subs = std::make_shared<std::vector<TemplateSub>>(std::vector<TemplateSub>{
      add_template_info(group, global),
      add_template_voxelise(group, global),
      add_template_mesh(group, global),
      add_template_fit(group, global),
  });
  set_help_footer(group, "voxmesh template info templates/default_right_knee.json");
  return {group, [subs] {
            for (const auto& s : *subs) {
              if (s.app->parsed()) return s.run();
            }
            return static_cast<int>(kExitUsage);
          }};
}

}  // namespace voxmesh::cli
