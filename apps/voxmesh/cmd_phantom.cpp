// voxmesh phantom sphere4 -o head.nii.gz: the multi-layer sphere head phantom.
// voxmesh phantom knee -o knee.nii.gz: the synthetic knee with ground truth
// (templates/knee_phantom.h).
#include <cstdio>

#include "cli_common.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/templates/knee_phantom.h"
#include "voxmesh/validate/phantom.h"

#ifndef VOXMESH_TEMPLATES_DIR
#define VOXMESH_TEMPLATES_DIR "templates"
#endif

namespace voxmesh::cli {

namespace {

struct PhantomArgs {
  std::string kind;
  std::string output;
  validate::SpherePhantomOptions options;
  // knee
  templates::KneePhantomOptions knee;
  std::string side = "right";
  std::string truth;
  // Which options were given, to refuse those of the other kind.
  CLI::Option* voxel = nullptr;
  std::vector<std::pair<CLI::Option*, const char*>> sphere_only, knee_only;
};

// The options checked one at a time against the (valid) defaults, so that a refusal
// is reported under the flag whose value the library refused.
Status validate_phantom_options(const validate::SpherePhantomOptions& options) {
  const validate::SpherePhantomOptions defaults;
  auto only = [&](const char* flag, auto set) -> Status {
    validate::SpherePhantomOptions o = defaults;
    set(o);
    if (auto s = o.validate(); !s) {
      return Status::error(s.code(), std::string(flag) + ": " + s.message());
    }
    return Status::ok();
  };
  VOXMESH_RETURN_IF_ERROR(only("--radii", [&](auto& o) { o.radii = options.radii; }));
  VOXMESH_RETURN_IF_ERROR(only("--voxel", [&](auto& o) { o.voxel_mm = options.voxel_mm; }));
  VOXMESH_RETURN_IF_ERROR(only("--extent", [&](auto& o) { o.extent_mm = options.extent_mm; }));
  return options.validate();
}

Status usage(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

int run_knee(PhantomArgs& args, const GlobalOptions& global) {
  for (const auto& [opt, name] : args.sphere_only) {
    if (opt->count() > 0)
      return report_error(usage(std::string(name) + " is for sphere4, not knee"));
  }
  templates::KneePhantomOptions& o = args.knee;
  if (args.voxel->count() > 0) o.voxel_mm = args.options.voxel_mm;
  o.side = args.side == "left" ? templates::KneePhantomOptions::Side::kLeft
                               : templates::KneePhantomOptions::Side::kRight;
  if (auto s = o.validate(); !s) {
    const std::string flag = s.message().find("voxel") != std::string::npos ? "--voxel: " : "";
    return report_error(Status::error(s.code(), flag + s.message()));
  }
  if (auto s = check_outputs({}, {{"-o", args.output}, {"--truth", args.truth}}); !s) {
    return report_error(s);
  }
  auto ph = templates::make_knee_phantom(o, make_progress(global));
  if (!ph) return report_error(ph.status());
  if (auto s = io::write_label_image(ph->image, args.output); !s) return report_error(s);
  if (!args.truth.empty()) {
    if (auto s = write_json(ph->truth, args.truth); !s) return report_error(s);
  }
  const auto& n = ph->image.size();
  const double vv = ph->image.geometry().voxel_volume();
  std::printf("wrote %s: %lld x %lld x %lld voxels of %.4g mm, %s knee, seed %llu\n",
              args.output.c_str(), static_cast<long long>(n[0]), static_cast<long long>(n[1]),
              static_cast<long long>(n[2]), o.voxel_mm, args.side.c_str(),
              static_cast<unsigned long long>(o.seed));
  std::map<Label, std::string> names;
  for (const auto& t : ph->posed) names[t.label] = t.name;
  std::printf("%6s  %-26s %12s %10s\n", "label", "template", "volume mm^3", "voxels");
  for (const auto& [label, count] : ph->voxel_counts) {
    std::printf("%6u  %-26s %12.1f %10lld\n", static_cast<unsigned>(label), names[label].c_str(),
                static_cast<double>(count) * vv, static_cast<long long>(count));
  }
  std::printf("overlaps: %lld voxels inside two or more templates\n",
              static_cast<long long>(ph->overlap_voxels));
  if (!args.truth.empty()) std::printf("truth: %s\n", args.truth.c_str());
  if (ph->overlap_voxels > 0) {
    return report_error(
        Status::error(ErrorCode::kQualityFailure,
                      "templates overlap in " + std::to_string(ph->overlap_voxels) + " voxels"));
  }
  return kExitOk;
}

int run_phantom(PhantomArgs& args, const GlobalOptions& global) {
  if (args.kind == "knee") return run_knee(args, global);
  for (const auto& [opt, name] : args.knee_only) {
    if (opt->count() > 0)
      return report_error(usage(std::string(name) + " is for knee, not sphere4"));
  }
  if (auto s = validate_phantom_options(args.options); !s) return report_error(s);
  if (auto s = check_outputs({}, {{"-o", args.output}}); !s) return report_error(s);
  auto image = validate::make_sphere_phantom(args.options);
  if (!image) return report_error(image.status());
  if (auto s = io::write_label_image(*image, args.output); !s) return report_error(s);
  const auto& n = image->size();
  std::printf("wrote %s: %lld^3 voxels of %.4g mm, %zu shells (radii", args.output.c_str(),
              static_cast<long long>(n[0]), args.options.voxel_mm, args.options.radii.size());
  for (double r : args.options.radii) std::printf(" %.4g", r);
  std::printf(" mm), centre (0, 0, 0)\n");
  return kExitOk;
}

}  // namespace

Command add_phantom_command(CLI::App& root, const GlobalOptions& global) {
  auto args = std::make_shared<PhantomArgs>();
  CLI::App* app = root.add_subcommand(
      "phantom",
      "Write a phantom label image (sphere4: brain/CSF/skull/scalp, 78/80/86/92 mm; knee: a "
      "synthetic knee from the default templates, perturbed, posed and deformed per seed)");
  app->add_option("kind", args->kind, "Phantom kind")
      ->required()
      ->check(CLI::IsMember({"sphere4", "knee"}));
  app->add_option("-o,--output", args->output, "Output image (.nii.gz .nii .nrrd .mha .v ...)")
      ->required();
  args->voxel = app->add_option("--voxel", args->options.voxel_mm,
                                "Voxel edge in mm (sphere4: 1 by default; knee: 0.5)")
                    ->capture_default_str();
  args->sphere_only.emplace_back(
      app->add_option("--radii", args->options.radii,
                      "sphere4: shell radii in mm, increasing (labels 1..N inside out)")
          ->delimiter(',')
          ->capture_default_str(),
      "--radii");
  args->sphere_only.emplace_back(
      app->add_option("--extent", args->options.extent_mm, "sphere4: cube edge in mm")
          ->capture_default_str(),
      "--extent");
  args->knee.templates = VOXMESH_TEMPLATES_DIR;
  args->knee_only.emplace_back(
      app->add_option("--seed", args->knee.seed, "knee: random seed (same seed, same bytes)")
          ->capture_default_str(),
      "--seed");
  args->knee_only.emplace_back(
      app->add_option("--side", args->side, "knee: right, or left (the right knee mirrored)")
          ->check(CLI::IsMember({"right", "left"}))
          ->capture_default_str(),
      "--side");
  args->knee_only.emplace_back(
      app->add_option("--truth", args->truth,
                      "knee: write the ground truth JSON (templates, pose, deformation, volumes)"),
      "--truth");
  args->knee_only.emplace_back(
      app->add_option("--templates", args->knee.templates,
                      "knee: knee file, or directory holding default_right_knee.json")
          ->capture_default_str(),
      "--templates");
  set_help_footer(app,
                  "voxmesh phantom sphere4 -o head.nii.gz --voxel 1\n"
                  "  voxmesh phantom knee -o knee.nii.gz --seed 3 --side left --truth truth.json");
  return {app, [args, &global] { return run_phantom(*args, global); }};
}

}  // namespace voxmesh::cli
