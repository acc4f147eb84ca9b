// voxmesh info IMAGE: geometry and labels of a label image.
#include <cstdio>

#include "cli_common.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::cli {

namespace {

struct InfoArgs {
  std::string image;
  std::string json;
  std::string frame;  // --frame: "", "sform" or "qform"
};

int run_info(const InfoArgs& args) {
  if (auto s = check_outputs({{"input", args.image}}, {{"--json", args.json}}); !s) {
    return report_error(s);
  }
  io::ImageReadReport read_report;
  auto image = read_label_image_cli(args.image, args.frame, &read_report);
  if (!image) return report_error(image.status());
  const char* placed_by = io::frame_source_name(read_report.frame);
  const auto& g = image->geometry();
  const auto counts = image::label_counts(*image);
  std::printf("image      %s\n", args.image.c_str());
  std::printf("size       %lld x %lld x %lld voxels\n", static_cast<long long>(g.size()[0]),
              static_cast<long long>(g.size()[1]), static_cast<long long>(g.size()[2]));
  std::printf("spacing    %.6g %.6g %.6g mm\n", g.spacing()[0], g.spacing()[1], g.spacing()[2]);
  std::printf("placed by  %s\n", placed_by);
  std::printf("origin     %.6g %.6g %.6g mm (LPS, centre of voxel 0)\n", g.origin()[0] + 0.0,
              g.origin()[1] + 0.0, g.origin()[2] + 0.0);
  for (int r = 0; r < 3; ++r) {
    // + 0.0 turns -0 into 0 for printing.
    std::printf("%s %9.6f %9.6f %9.6f\n", r == 0 ? "direction " : "          ",
                g.direction()(r, 0) + 0.0, g.direction()(r, 1) + 0.0, g.direction()(r, 2) + 0.0);
  }
  std::printf("labels     %zu (background included)\n", counts.size());
  std::printf("%8s %14s %16s\n", "label", "voxels", "volume mm^3");
  nlohmann::json labels = nlohmann::json::array();
  for (auto [label, count] : counts) {
    const double volume = count * g.voxel_volume();
    std::printf("%8u %14lld %16.6g\n", label, static_cast<long long>(count), volume);
    labels.push_back({{"label", label}, {"voxels", count}, {"volume_mm3", volume}});
  }
  if (!args.json.empty()) {
    nlohmann::json j = {{"image", args.image},
                        {"size", g.size()},
                        {"spacing_mm", {g.spacing()[0], g.spacing()[1], g.spacing()[2]}},
                        {"origin_mm", {g.origin()[0], g.origin()[1], g.origin()[2]}},
                        {"direction_rows",
                         {{g.direction()(0, 0), g.direction()(0, 1), g.direction()(0, 2)},
                          {g.direction()(1, 0), g.direction()(1, 1), g.direction()(1, 2)},
                          {g.direction()(2, 0), g.direction()(2, 1), g.direction()(2, 2)}}},
                        {"convention", "LPS"},
                        {"placed_by", placed_by},
                        {"labels", labels}};
    if (auto s = write_json(j, args.json); !s) return report_error(s);
  }
  return kExitOk;
}

}  // namespace

Command add_info_command(CLI::App& root, const GlobalOptions&) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* app = root.add_subcommand(
      "info", "Print geometry and labels (voxel counts, volumes) of a label image");
  app->add_option("image", args->image, "Label image (.nii .nii.gz .nrrd .nhdr .mha .mhd .hdr .v)")
      ->required();
  app->add_option("--json", args->json, "Also write the report as JSON to this file");
  set_help_footer(app, "voxmesh info head.nii.gz --json info.json");
  add_frame_option(app, &args->frame);
  return {app, [args] { return run_info(*args); }};
}

}  // namespace voxmesh::cli
