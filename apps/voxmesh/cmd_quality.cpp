// voxmesh quality MESH: per label and element type, dihedral angles, radius and aspect
// ratios, scaled Jacobians, volumes; histograms as text (and a PNG plot); the worst
// elements with ids and positions. Exit 4 when a requested bound is missed.
#include <cmath>
#include <cstdio>

#include "cli_common.h"
#include "report_json.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/io/plot.h"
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

nlohmann::json group_json(const quality::ElementGroup& g) {
  nlohmann::json j = {{"label", g.label},          {"type", mesh::cell_type_name(g.type)},
                      {"count", g.count},          {"inverted", g.inverted},
                      {"volume", g.volume},        {"min_volume", g.min_volume},
                      {"max_volume", g.max_volume}};
  if (g.type == mesh::CellType::kTetrahedron) {
    j["min_dihedral_deg"] = g.min_dihedral_deg;
    j["max_dihedral_deg"] = g.max_dihedral_deg;
    j["min_radius_ratio"] = g.min_radius_ratio;
    j["max_aspect_ratio"] = g.max_aspect_ratio;
    j["min_dihedral_histogram_10deg"] = g.min_dihedral_histogram;
  }
  if (g.type == mesh::CellType::kHexahedron) {
    j["min_scaled_jacobian_corner"] = g.min_scaled_jacobian_corner;
    j["min_scaled_jacobian_gauss"] = g.min_scaled_jacobian_gauss;
    j["scaled_jacobian_histogram_0.1"] = g.scaled_jacobian_histogram;
  }
  return j;
}

nlohmann::json worst_json(const std::vector<quality::WorstElement>& list) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& w : list) {
    out.push_back({{"id", w.id},
                   {"label", w.label},
                   {"type", mesh::cell_type_name(w.type)},
                   {"centroid", w.centroid},
                   {"value", w.value}});
  }
  return out;
}

void print_group(const quality::ElementGroup& g, const char* label) {
  std::printf("%6s %-11s %10lld %13.6g %10.3g", label, mesh::cell_type_name(g.type),
              static_cast<long long>(g.count), g.volume, g.min_volume);
  if (g.type == mesh::CellType::kTetrahedron) {
    std::printf(" %8.2f %8.2f %7.3f %8.2f %8s %8s", g.min_dihedral_deg, g.max_dihedral_deg,
                g.min_radius_ratio, g.max_aspect_ratio, "-", "-");
  } else if (g.type == mesh::CellType::kHexahedron) {
    std::printf(" %8s %8s %7s %8s %8.3f %8.3f", "-", "-", "-", "-", g.min_scaled_jacobian_corner,
                g.min_scaled_jacobian_gauss);
  } else {
    std::printf(" %8s %8s %7s %8s %8s %8s", "-", "-", "-", "-", "-", "-");
  }
  std::printf(" %8lld\n", static_cast<long long>(g.inverted));
}

void print_worst(const std::vector<quality::WorstElement>& list, const char* what) {
  if (list.empty()) return;
  std::printf("worst %s (id label centroid mm: %s):\n", mesh::cell_type_name(list[0].type), what);
  for (const auto& w : list) {
    std::printf("  %10lld %5u (%.3f, %.3f, %.3f): %.4g\n", static_cast<long long>(w.id), w.label,
                w.centroid[0], w.centroid[1], w.centroid[2], w.value);
  }
}

// Tets by smallest dihedral angle, one line per label and the total (log count axis).
Status write_histogram(const quality::ElementReport& r, const std::string& path,
                       const std::string& mesh_name) {
  io::LinePlot plot;
  plot.title = "Tetrahedra by smallest dihedral angle: " + mesh_name;
  plot.x_label = "smallest dihedral angle (degrees, 10-degree bins)";
  plot.y_label = "tetrahedra";
  plot.log_x = false;
  auto series = [](const quality::ElementGroup& g, const std::string& name) {
    io::PlotSeries s;
    s.name = name;
    for (std::size_t b = 0; b < g.min_dihedral_histogram.size(); ++b) {
      if (g.min_dihedral_histogram[b] == 0) continue;
      s.x.push_back(10.0 * static_cast<double>(b) + 5);
      s.y.push_back(static_cast<double>(g.min_dihedral_histogram[b]));
    }
    return s;
  };
  for (const auto& g : r.groups) {
    if (g.type != mesh::CellType::kTetrahedron || g.count == 0) continue;
    auto s = series(g, "label " + std::to_string(g.label));
    if (!s.x.empty()) plot.series.push_back(std::move(s));
  }
  for (const auto& g : r.totals) {
    if (g.type != mesh::CellType::kTetrahedron) continue;
    auto s = series(g, "all");
    if (!s.x.empty()) plot.series.push_back(std::move(s));
  }
  if (plot.series.empty()) {
    return Status::error(ErrorCode::kInvalidArgument, "--histogram: the mesh has no tetrahedra");
  }
  return io::write_line_plot_png(plot, path);
}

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
  std::printf("%6s %-11s %10s %13s %10s %8s %8s %7s %8s %8s %8s %8s\n", "label", "type", "count",
              "volume mm^3", "min vol", "min dih", "max dih", "min rr", "max ar", "SJ corn",
              "SJ gauss", "inverted");
  for (const auto& g : r.groups) print_group(g, std::to_string(g.label).c_str());
  for (const auto& g : r.totals) print_group(g, "all");
  for (const auto& g : r.totals) {
    if (g.type == mesh::CellType::kTetrahedron) {
      std::printf("tetrahedra by smallest dihedral angle:");
      for (std::size_t b = 0; b < g.min_dihedral_histogram.size(); ++b) {
        std::printf(" [%zu,%zu) %lld", 10 * b, 10 * b + 10,
                    static_cast<long long>(g.min_dihedral_histogram[b]));
      }
      std::printf("\n");
    }
    if (g.type == mesh::CellType::kHexahedron) {
      std::printf("hexahedra by corner scaled Jacobian:");
      for (std::size_t b = 0; b < g.scaled_jacobian_histogram.size(); ++b) {
        std::printf(" [%.1f,%.1f) %lld", 0.1 * b, 0.1 * b + 0.1,
                    static_cast<long long>(g.scaled_jacobian_histogram[b]));
      }
      std::printf("\n");
    }
  }
  print_worst(r.worst_tets, "smallest dihedral angle, degrees; -1: inverted");
  print_worst(r.worst_hexes, "corner scaled Jacobian");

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
    if (auto s = write_histogram(r, a.histogram, a.mesh); !s) return report_error(s);
  }
  if (!a.json.empty()) {
    nlohmann::json groups = nlohmann::json::array(), totals = nlohmann::json::array();
    for (const auto& g : r.groups) groups.push_back(group_json(g));
    for (const auto& g : r.totals) totals.push_back(group_json(g));
    nlohmann::json j = {{"mesh", a.mesh},
                        {"nodes", mesh->num_points()},
                        {"cells", mesh->num_cells()},
                        {"groups", groups},
                        {"totals", totals},
                        {"worst_tets", worst_json(r.worst_tets)},
                        {"worst_hexes", worst_json(r.worst_hexes)},
                        {"bounds", {{"min_dihedral_deg", a.min_dihedral}, {"min_sj", a.min_sj}}},
                        {"missed", missed},
                        {"ok", missed.empty()}};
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
