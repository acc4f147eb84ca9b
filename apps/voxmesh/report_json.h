// JSON and text renderings of library reports, shared by subcommands.
#pragma once

#include <nlohmann/json.hpp>

#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::cli {

nlohmann::json quality_json(const quality::QualityStats& s);
nlohmann::json conformity_json(const validate::ConformityReport& r);
// Per-label table of a quality report on stdout.
void print_quality_table(const quality::QualityReport& q);

}  // namespace voxmesh::cli
