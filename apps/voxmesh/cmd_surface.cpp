// voxmesh surface MESH -o OUT: the boundary surfaces of a volume mesh's labels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "cli_common.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/surface.h"
#include "voxmesh/quality/report.h"

namespace voxmesh::cli {

namespace {

struct SurfaceArgs {
  std::string mesh;
  std::string output;
  std::vector<int> labels;
  bool interfaces = false;
  bool ras = false;
  bool ascii = false;
  std::string json;
  WriteOptionsGiven given;  // filled from the parser, for the warnings
};

int run_surface(const SurfaceArgs& a) {
  mesh::SurfaceOptions options;
  for (int v : a.labels) {
    if (v <= 0 || v > kMaxLabel) {
      return report_error(
          Status::error(ErrorCode::kInvalidArgument,
                        "--labels: label " + std::to_string(v) + " is outside 1..65535"));
    }
    options.labels.push_back(static_cast<Label>(v));
  }
  options.interfaces = a.interfaces;
  if (auto s = io::check_mesh_output_path(a.output); !s) {
    return report_error(Status::error(ErrorCode::kInvalidArgument, s.message()));
  }
  if (auto s = check_outputs({{"input", a.mesh}}, {{"-o", a.output}, {"--json", a.json}}); !s) {
    return report_error(s);
  }
  warn_unused_write_options(a.output, a.given);
  auto volume = io::read_mesh(a.mesh);
  if (!volume) return report_error(volume.status());
  auto surface = mesh::extract_surface(*volume, options);
  if (!surface) return report_error(surface.status());
  const auto measured = mesh::measure_surfaces(*surface, a.interfaces);
  const auto quality = quality::measure_quality(*volume);
  std::map<Label, double> volume_of;
  for (const auto& s : quality.per_label) volume_of[s.label] = s.volume;

  io::MeshWriteOptions write_options;
  write_options.binary = !a.ascii;
  write_options.frame = a.ras ? image::Convention::kRas : image::Convention::kLps;
  if (auto s = io::write_mesh(*surface, a.output, write_options); !s) return report_error(s);

  std::printf("voxmesh surface %s -> %s (%s, %s coordinates)\n", a.mesh.c_str(), a.output.c_str(),
              a.interfaces ? "interfaces once" : "one surface per label",
              image::convention_name(write_options.frame));
  std::printf("%lld nodes, %lld triangles, %lld quads\n",
              static_cast<long long>(surface->num_points()),
              static_cast<long long>(surface->count_cells(mesh::CellType::kTriangle)),
              static_cast<long long>(surface->count_cells(mesh::CellType::kQuad)));
  std::printf("%6s %10s %7s %16s %16s %11s\n", "label", "faces", "closed", "enclosed mm^3",
              "mesh mm^3", "rel. diff");
  bool ok = true;
  nlohmann::json labels = nlohmann::json::array();
  for (const auto& s : measured) {
    if (!options.labels.empty() &&
        std::find(options.labels.begin(), options.labels.end(), s.label) == options.labels.end()) {
      continue;  // a neighbour seen through an interface, not asked for
    }
    const double mesh_volume = volume_of.count(s.label) ? volume_of[s.label] : 0.0;
    const double rel =
        mesh_volume > 0 ? (s.enclosed_volume - mesh_volume) / mesh_volume : s.enclosed_volume;
    ok &= s.closed;
    std::printf("%6u %10lld %7s %16.6f %16.6f %11.3e\n", s.label, static_cast<long long>(s.faces),
                s.closed ? "yes" : "NO", s.enclosed_volume, mesh_volume, rel);
    labels.push_back({{"label", s.label},
                      {"faces", s.faces},
                      {"closed", s.closed},
                      {"open_edges", s.open_edges},
                      {"enclosed_volume_mm3", s.enclosed_volume},
                      {"mesh_volume_mm3", mesh_volume},
                      {"relative_difference", rel}});
  }
  if (!a.json.empty()) {
    nlohmann::json j = {{"mesh", a.mesh},
                        {"output", a.output},
                        {"interfaces", a.interfaces},
                        {"convention", image::convention_name(write_options.frame)},
                        {"nodes", surface->num_points()},
                        {"triangles", surface->count_cells(mesh::CellType::kTriangle)},
                        {"quads", surface->count_cells(mesh::CellType::kQuad)},
                        {"labels", labels},
                        {"ok", ok}};
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  std::printf("%s\n", ok ? "every surface closed" : "some surface is NOT closed");
  return ok ? kExitOk : kExitQuality;
}

}  // namespace

Command add_surface_command(CLI::App& root, const GlobalOptions&) {
  auto a = std::make_shared<SurfaceArgs>();
  CLI::App* app = root.add_subcommand(
      "surface", "Write the boundary surface of each label of a volume mesh (triangles, quads)");
  app->add_option("mesh", a->mesh, "Volume mesh (.vtu .vtk .v)")->required();
  app->add_option("-o,--output", a->output, "Surface mesh (.stl .obj .vtu .vtk .msh)")->required();
  app->add_option("--labels", a->labels, "Only these labels (comma separated)")->delimiter(',');
  app->add_flag("--interfaces", a->interfaces,
                "Each interface between two labels once, tagged with both (cell data "
                "other_label), instead of one closed surface per label");
  auto* ras = app->add_flag("--ras", a->ras, "Write RAS coordinates (x, y negated)");
  app->add_flag("--lps", "Write LPS coordinates (the default)")->excludes(ras);
  app->add_flag("--ascii", a->ascii, "ASCII instead of binary for .msh and .vtk");
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  set_help_footer(app, "voxmesh surface head.vtu -o head.stl --labels 1,2");
  return {app, [a, app] {
            a->given.ascii = app->count("--ascii") > 0;
            return run_surface(*a);
          }};
}

}  // namespace voxmesh::cli
