// voxmesh check MESH: the project's own invariant checks on any mesh it can read.
#include <cmath>
#include <cstdio>

#include "cli_common.h"
#include "report_json.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"

namespace voxmesh::cli {

namespace {

struct CheckArgs {
  std::string mesh;
  std::string image;
  bool ras = false;
  bool centroids = false;
  double volume_tol = 1e-6;
  std::vector<double> sphere_radii;
  std::string json;
  std::string frame;  // --frame for --image: "", "sform" or "qform"
};

int run_check(const CheckArgs& a) {
  if (auto s = check_outputs({{"input", a.mesh}, {"--image", a.image}}, {{"--json", a.json}}); !s) {
    return report_error(s);
  }
  if (a.centroids && a.image.empty()) warn("--centroids does nothing without --image");
  io::ReadMeshOptions read_options;
  if (a.ras) read_options.frame = image::Convention::kRas;
  auto read = io::read_mesh_with_frame(a.mesh, read_options);
  if (!read) return report_error(read.status());
  const mesh::Mesh* mesh = &read->mesh;  // LPS from here on
  const auto conformity = validate::check_conformity(*mesh);
  const auto quality = quality::measure_quality(*mesh);
  bool ok = conformity.ok() && quality.all_valid();
  std::printf("mesh %s: %lld nodes, %lld cells\n", a.mesh.c_str(),
              static_cast<long long>(mesh->num_points()),
              static_cast<long long>(mesh->num_cells()));
  const char* frame_source = a.ras ? "from --ras" : read->recorded_frame ? "recorded" : "no record";
  std::printf("frame: %s (%s)\n", image::convention_name(read->frame), frame_source);
  if (a.ras && read->recorded_frame && *read->recorded_frame != read->frame) {
    std::fprintf(stderr, "voxmesh: warning: %s records frame %s; --ras overrides it\n",
                 a.mesh.c_str(), image::convention_name(*read->recorded_frame));
  }
  print_quality_table(quality);
  std::printf("valid elements: %s (%lld inverted)\n", quality.all_valid() ? "ok" : "FAILED",
              static_cast<long long>(quality.total.inverted));
  std::printf("conformity: %s (%lld faces, %lld on the boundary)\n",
              conformity.ok() ? "ok" : "FAILED", static_cast<long long>(conformity.faces),
              static_cast<long long>(conformity.boundary_faces));
  for (const auto& p : conformity.problems()) std::printf("  %s\n", p.c_str());
  nlohmann::json j = {{"mesh", a.mesh},
                      {"nodes", mesh->num_points()},
                      {"cells", mesh->num_cells()},
                      {"frame", image::convention_name(read->frame)},
                      {"conformity", conformity_json(conformity)},
                      {"quality", quality_json(quality.total)}};

  if (!a.image.empty()) {
    io::ImageReadReport read_report;
    auto image = read_label_image_cli(a.image, a.frame, &read_report);
    if (!image) return report_error(image.status());
    std::printf("image %s placed by its %s\n", a.image.c_str(),
                io::frame_source_name(read_report.frame));
    j["image_placed_by"] = io::frame_source_name(read_report.frame);
    nlohmann::json vols = nlohmann::json::array();
    std::printf("%6s %16s %16s %12s\n", "label", "mesh mm^3", "image mm^3", "rel. error");
    for (const auto& [label, v] : validate::compare_label_volumes(*mesh, *image)) {
      const double rel = v.image > 0 ? (v.mesh - v.image) / v.image : (v.mesh > 0 ? 1.0 : 0.0);
      const bool good = std::abs(rel) <= a.volume_tol;
      ok &= good;
      std::printf("%6u %16.6f %16.6f %12.3e%s\n", label, v.mesh, v.image, rel,
                  good ? "" : "  FAILED");
      vols.push_back({{"label", label},
                      {"mesh_mm3", v.mesh},
                      {"image_mm3", v.image},
                      {"relative_error", rel}});
    }
    j["volumes"] = vols;
    if (a.centroids) {
      const auto c = validate::check_centroid_labels(*mesh, *image);
      ok &= c.ok();
      std::printf(
          "centroids in a voxel of their own label: %s (%lld outside the image, %lld wrong "
          "label)\n",
          c.ok() ? "ok" : "FAILED", static_cast<long long>(c.outside_image),
          static_cast<long long>(c.wrong_label));
      j["centroids"] = {
          {"ok", c.ok()}, {"outside_image", c.outside_image}, {"wrong_label", c.wrong_label}};
    }
  }
  if (!a.sphere_radii.empty()) {
    const auto e =
        validate::sphere_interface_error(*mesh, Eigen::Vector3d::Zero(), a.sphere_radii, 1.0);
    std::printf(
        "sphere interface nodes %lld: distance to true radius mean %.4f mm, rms %.4f, max %.4f\n",
        static_cast<long long>(e.nodes), e.mean, e.rms, e.max);
    j["sphere_error_mm"] = {{"nodes", e.nodes}, {"mean", e.mean}, {"rms", e.rms}, {"max", e.max}};
  }
  j["ok"] = ok;
  if (!a.json.empty()) {
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  std::printf("%s\n", ok ? "check passed" : "check FAILED");
  return ok ? kExitOk : kExitQuality;
}

}  // namespace

Command add_check_command(CLI::App& root, const GlobalOptions&) {
  auto a = std::make_shared<CheckArgs>();
  CLI::App* app = root.add_subcommand(
      "check",
      "Check a mesh: positive volumes/Jacobians, conformity, unused/duplicate nodes, volumes");
  app->add_option("mesh", a->mesh, "Mesh file (.vtu .vtk .v)")->required();
  app->add_option("--image", a->image, "Label image: compare per-label volumes");
  add_frame_option(app, &a->frame);
  app->add_flag(
      "--centroids", a->centroids,
      "With --image: every element centroid must lie in a voxel of its label (e_min 1, unshifted)");
  app->add_flag("--ras", a->ras,
                "The mesh has RAS coordinates: for files without a frame record (the frame a "
                "file records is used otherwise; --ras overrides it)");
  app->add_option("--volume-tol", a->volume_tol, "Relative per-label volume tolerance")
      ->capture_default_str();
  app->add_option(
         "--sphere", a->sphere_radii,
         "Radii (mm) of a nested-sphere phantom centred at 0: report interface node distances")
      ->delimiter(',');
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  set_help_footer(app, "voxmesh check head.vtu --image head.nii.gz --json check.json");
  return {app, [a] { return run_check(*a); }};
}

}  // namespace voxmesh::cli
