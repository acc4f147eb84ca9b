// voxmesh phantom sphere4 -o head.nii.gz: the multi-layer sphere head phantom.
#include <cstdio>

#include "cli_common.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh::cli {

namespace {

struct PhantomArgs {
  std::string kind;
  std::string output;
  validate::SpherePhantomOptions options;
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

int run_phantom(const PhantomArgs& args) {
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

Command add_phantom_command(CLI::App& root, const GlobalOptions&) {
  auto args = std::make_shared<PhantomArgs>();
  CLI::App* app = root.add_subcommand(
      "phantom",
      "Write an analytic phantom label image (sphere4: brain/CSF/skull/scalp, 78/80/86/92 mm)");
  app->add_option("kind", args->kind, "Phantom kind")
      ->required()
      ->check(CLI::IsMember({"sphere4"}));
  app->add_option("-o,--output", args->output, "Output image (.nii.gz .nii .nrrd .mha .v ...)")
      ->required();
  app->add_option("--voxel", args->options.voxel_mm, "Voxel edge in mm")->capture_default_str();
  app->add_option("--radii", args->options.radii,
                  "Shell radii in mm, increasing (labels 1..N inside out)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--extent", args->options.extent_mm, "Cube edge in mm")->capture_default_str();
  set_help_footer(app, "voxmesh phantom sphere4 -o head.nii.gz --voxel 1");
  return {app, [args] { return run_phantom(*args); }};
}

}  // namespace voxmesh::cli
