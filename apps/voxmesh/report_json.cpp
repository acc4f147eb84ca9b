#include "report_json.h"

#include <cstdio>

namespace voxmesh::cli {

nlohmann::json quality_json(const quality::QualityStats& s) {
  return {{"label", s.label},
          {"tets", s.tets},
          {"hexes", s.hexes},
          {"other_cells", s.other_cells},
          {"volume_mm3", s.volume},
          {"min_cell_volume_mm3", s.min_volume},
          {"max_cell_volume_mm3", s.max_volume},
          {"min_dihedral_deg", s.min_dihedral_deg},
          {"max_dihedral_deg", s.max_dihedral_deg},
          {"min_scaled_jacobian_corner", s.min_scaled_jacobian_corner},
          {"min_scaled_jacobian_gauss", s.min_scaled_jacobian_gauss},
          {"inverted", s.inverted}};
}

nlohmann::json conformity_json(const validate::ConformityReport& r) {
  return {{"ok", r.ok()},
          {"faces", r.faces},
          {"boundary_faces", r.boundary_faces},
          {"invalid_node_ids", r.invalid_node_ids},
          {"degenerate_cells", r.degenerate_cells},
          {"overshared_faces", r.overshared_faces},
          {"misoriented_faces", r.misoriented_faces},
          {"boundary_faces_inside", r.boundary_faces_inside},
          {"unused_nodes", r.unused_nodes},
          {"duplicate_nodes", r.duplicate_nodes},
          {"problems", r.problems()}};
}

void print_quality_table(const quality::QualityReport& q) {
  std::printf("%6s %11s %11s %15s %12s %12s %9s %9s %8s %8s\n", "label", "tets", "hexes",
              "volume mm^3", "min vol", "max vol", "min dih", "max dih", "SJ corn", "SJ gauss");
  auto row = [](const quality::QualityStats& s, const char* name) {
    char label[16];
    if (name) {
      std::snprintf(label, sizeof label, "%s", name);
    } else {
      std::snprintf(label, sizeof label, "%u", s.label);
    }
    std::printf("%6s %11lld %11lld %15.6g %12.4g %12.4g %9.2f %9.2f %8.3f %8.3f\n", label,
                static_cast<long long>(s.tets), static_cast<long long>(s.hexes), s.volume,
                s.min_volume, s.max_volume, s.min_dihedral_deg, s.max_dihedral_deg,
                s.min_scaled_jacobian_corner, s.min_scaled_jacobian_gauss);
  };
  for (const auto& s : q.per_label) row(s, nullptr);
  row(q.total, "all");
}

}  // namespace voxmesh::cli
