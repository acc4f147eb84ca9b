// The per-element quality report (quality/element_report.h) as the CLI prints and writes
// it: `voxmesh quality` and `voxmesh mesh --quality-report`.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/quality/element_report.h"

namespace voxmesh::cli {

// The table per label and cell type, the histograms and the worst elements, on stdout.
void print_element_report(const quality::ElementReport& r);
// {"groups", "totals", "worst_tets", "worst_hexes"}.
nlohmann::json element_report_json(const quality::ElementReport& r);
// Tets by smallest dihedral angle, one line per label and the total, as a PNG.
Status write_quality_histogram(const quality::ElementReport& r, const std::string& path,
                               const std::string& mesh_name);

}  // namespace voxmesh::cli
