// voxmesh template mesh T.json -o T.vtu: the pre-mesh of a template or of a knee file's
// templates (lib/templates/premesh.h), written in any volume mesh format io writes.
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "cmd_template.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/templates/premesh.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::cli {

namespace {

struct TemplateMeshArgs {
  std::string input;
  std::string output;
  std::string element = "hex";
  double size_mm = templates::TemplateMeshOptions{}.size_mm;
  std::string json;
};

void print_report(const templates::TemplateMeshReport& r) {
  std::printf("%s (%s, label %u): %s, %lld %s cells, %lld nodes\n", r.name.c_str(), r.type.c_str(),
              static_cast<unsigned>(r.label), r.method.c_str(), static_cast<long long>(r.cells),
              r.element.c_str(), static_cast<long long>(r.nodes));
  std::printf("  volume %.6g mm^3, analytic %.6g mm^3 (%s): %+.3f%%\n", r.volume_mm3,
              r.analytic_volume_mm3, r.analytic_method.c_str(), 100 * r.volume_error);
  if (r.element == "hex")
    std::printf("  min scaled Jacobian %.3f at corners, %.3f at Gauss points\n",
                r.min_scaled_jacobian_corner, r.min_scaled_jacobian_gauss);
  else
    std::printf("  dihedral angles %.2f .. %.2f deg\n", r.min_dihedral_deg, r.max_dihedral_deg);
  std::printf("  surface tags: %lld boundary faces, %lld untagged, %lld tagged twice\n",
              static_cast<long long>(r.boundary_faces), static_cast<long long>(r.untagged_faces),
              static_cast<long long>(r.multiply_tagged_faces));
}

int run_template_mesh(const TemplateMeshArgs& a) {
  if (auto s = check_outputs({{"input", a.input}}, {{"-o", a.output}, {"--json", a.json}}); !s)
    return report_error(s);
  templates::TemplateMeshOptions options;
  auto element = voxel::parse_element_type(a.element);
  if (!element) return report_error(element.status());
  options.element = *element;
  options.size_mm = a.size_mm;
  if (auto s = options.validate(); !s) return report_error(s);
  if (auto s = io::check_mesh_output_path(a.output, 3); !s) return report_error(s);
  int exit_code = kExitOk;
  auto list = read_templates_cli(a.input, &exit_code);
  if (!list) return exit_code;
  auto meshed = templates::mesh_templates(*list, options);
  if (!meshed) return report_input_error(meshed.status());
  if (auto s = io::write_mesh(meshed->mesh, a.output); !s) return report_error(s);
  bool met = true;
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& r : meshed->reports) {
    print_report(r);
    for (const auto& m : r.missed) warn(r.name + ": quality target missed: " + m);
    met &= r.targets_met();
    parts.push_back(r.to_json());
  }
  std::printf("wrote %s: %lld cells, %lld nodes, %zu face sets\n", a.output.c_str(),
              static_cast<long long>(meshed->mesh.num_cells()),
              static_cast<long long>(meshed->mesh.num_points()), meshed->mesh.face_sets.size());
  if (!a.json.empty()) {
    nlohmann::json j = {{"input", a.input},
                        {"output", a.output},
                        {"element", a.element},
                        {"size_mm", a.size_mm},
                        {"cells", meshed->mesh.num_cells()},
                        {"nodes", meshed->mesh.num_points()},
                        {"targets_met", met},
                        {"templates", parts}};
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  return met ? kExitOk : kExitQuality;
}

}  // namespace

TemplateSub add_template_mesh(CLI::App* group, const GlobalOptions&) {
  auto args = std::make_shared<TemplateMeshArgs>();
  CLI::App* app = group->add_subcommand("mesh",
                                        "Pre-mesh a template or a knee file (meniscus sweep, bones "
                                        "by the voxel path, cartilage layers)");
  app->add_option("template", args->input, "Template or knee file (.json)")->required();
  app->add_option("-o,--output", args->output, "Volume mesh file (.vtu .vtk .msh .inp .mesh .v)")
      ->required();
  app->add_option("--element", args->element, "hex, tet5 or tet6 (default hex)");
  app->add_option("--size", args->size_mm, "Target element edge length in mm (default 1)");
  app->add_option("--json", args->json, "Also write the report as JSON to this file");
  set_help_footer(app,
                  "voxmesh template mesh templates/medial_meniscus.json -o meniscus.inp "
                  "--element hex --size 1");
  return {app, [args] { return run_template_mesh(*args); }};
}

}  // namespace voxmesh::cli
