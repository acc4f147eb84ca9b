#include "element_report_cli.h"

#include <cstdio>
#include <string>

#include "voxmesh/io/plot.h"

namespace voxmesh::cli {

namespace {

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

}  // namespace

void print_element_report(const quality::ElementReport& r) {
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
}

nlohmann::json element_report_json(const quality::ElementReport& r) {
  nlohmann::json groups = nlohmann::json::array(), totals = nlohmann::json::array();
  for (const auto& g : r.groups) groups.push_back(group_json(g));
  for (const auto& g : r.totals) totals.push_back(group_json(g));
  return {{"groups", groups},
          {"totals", totals},
          {"worst_tets", worst_json(r.worst_tets)},
          {"worst_hexes", worst_json(r.worst_hexes)}};
}

// Tets by smallest dihedral angle, one line per label and the total (log count axis).
Status write_quality_histogram(const quality::ElementReport& r, const std::string& path,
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

}  // namespace voxmesh::cli
