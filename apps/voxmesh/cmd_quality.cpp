// voxmesh quality MESH: per label and element type, dihedral angles, radius and aspect
// ratios, scaled Jacobians, volumes; histograms as text (and a PNG plot); the worst
// elements with ids and positions. Exit 4 when a requested bound is missed.
#include <cmath>
#include <cstdio>

#include "cli_common.h"
#include "element_report_cli.h"
#include "report_json.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/quality/element_report.h"

namespace voxmesh::cli {

namespace {

struct QualityArgs {
  std::string mesh;
  std::string json;
  std::string histogram;  // PNG
  double min_dihedral = 0;
  double min_sj = 0;
  int worst = 10;
  bool ras = false;
};

int run_quality(const QualityArgs& a) {
  if (a.worst < 0 || a.worst > 100000) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument, "--worst must be in [0, 100000]"));
  }
  if (a.min_dihedral < 0 || a.min_dihedral > 70.53 || a.min_sj < 0 || a.min_sj > 1) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument,
                      "--min-dihedral must be in [0, 70.53] degrees and --min-sj in [0, 1]"));
  }
  if (auto s =
          check_outputs({{"input", a.mesh}}, {{"--json", a.json}, {"--histogram", a.histogram}});
      !s) {
    return report_error(s);
  }
  if (!a.histogram.empty() && io::file_extension(a.histogram) != ".png") {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument, "--histogram writes a .png file"));
  }
  io::ReadMeshOptions read_options;
  if (a.ras) read_options.frame = image::Convention::kRas;
  read_options.skip_foreign_cells = true;
  auto mesh = io::read_mesh(a.mesh, read_options);
  if (!mesh) return report_error(mesh.status());
  const quality::ElementReport r = quality::analyse_elements(*mesh, a.worst);
  if (r.groups.empty()) {
    return report_error(Status::error(ErrorCode::kEmptyLabels, a.mesh + ": no volume cells"));
  }

  std::printf("voxmesh quality %s: %lld nodes, %lld cells\n", a.mesh.c_str(),
              static_cast<long long>(mesh->num_points()),
              static_cast<long long>(mesh->num_cells()));
  print_element_report(r);

  std::vector<std::string> missed;
  if (r.inverted() > 0) missed.push_back(std::to_string(r.inverted()) + " inverted cells");
  for (const auto& g : r.totals) {
    if (a.min_dihedral > 0 && g.type == mesh::CellType::kTetrahedron &&
        g.min_dihedral_deg < a.min_dihedral) {
      missed.push_back("smallest dihedral angle " + std::to_string(g.min_dihedral_deg) +
                       " degrees is below --min-dihedral " + std::to_string(a.min_dihedral));
    }
    if (a.min_sj > 0 && g.type == mesh::CellType::kHexahedron &&
        g.min_scaled_jacobian_corner < a.min_sj) {
      missed.push_back("smallest corner scaled Jacobian " +
                       std::to_string(g.min_scaled_jacobian_corner) + " is below --min-sj " +
                       std::to_string(a.min_sj));
    }
  }
  for (const auto& m : missed) std::printf("missed: %s\n", m.c_str());
  std::printf("%s\n", missed.empty() ? "quality ok" : "quality target MISSED");

  if (!a.histogram.empty()) {
    if (auto s = write_quality_histogram(r, a.histogram, a.mesh); !s) return report_error(s);
  }
  if (!a.json.empty()) {
    nlohmann::json j = element_report_json(r);
    j["mesh"] = a.mesh;
    j["nodes"] = mesh->num_points();
    j["cells"] = mesh->num_cells();
    j["bounds"] = {{"min_dihedral_deg", a.min_dihedral}, {"min_sj", a.min_sj}};
    j["missed"] = missed;
    j["ok"] = missed.empty();
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  return missed.empty() ? kExitOk : kExitQuality;
}

}  // namespace

Command add_quality_command(CLI::App& root, const GlobalOptions&) {
  auto a = std::make_shared<QualityArgs>();
  CLI::App* app = root.add_subcommand(
      "quality",
      "Element quality of a mesh: per label and type dihedral angles, radius and aspect "
      "ratios, scaled Jacobians (corners, Gauss points), volumes; histograms; worst elements");
  app->add_option("mesh", a->mesh, "Mesh file (.vtu .vtk .v .msh .inp .mesh)")->required();
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  app->add_option("--histogram", a->histogram,
                  "Write a PNG plot of tets by smallest dihedral angle (per label, log count)");
  app->add_option("--min-dihedral", a->min_dihedral,
                  "Exit 4 unless every tet's smallest dihedral angle is at least this (degrees)");
  app->add_option("--min-sj", a->min_sj,
                  "Exit 4 unless every hex's corner scaled Jacobian is at least this");
  app->add_option("--worst", a->worst, "How many of the worst tets and hexes to list")
      ->capture_default_str();
  app->add_flag("--ras", a->ras, "The mesh has RAS coordinates (for files without a frame record)");
  set_help_footer(app,
                  "voxmesh quality head.vtu --json q.json --histogram q.png --min-dihedral 10");
  return {app, [a] { return run_quality(*a); }};
}

}  // namespace voxmesh::cli
