// JSON and text renderings of library reports, shared by subcommands.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/image/convention.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::cli {

nlohmann::json quality_json(const quality::QualityStats& s);
// Counts, problems() and "findings": one object per failed invariant (finding_json).
nlohmann::json conformity_json(const validate::ConformityReport& r);
// {"key", "count", "kind": "cell"|"node", "first": [{"id", "position": [x, y, z]}]};
// ids 0-based, positions mm (null for a non-finite coordinate).
nlohmann::json finding_json(const validate::Finding& f);
// What `voxmesh mesh` ran, beside the library's report.
struct MeshRunInfo {
  std::string input, output;
  int e_min;
  image::Convention frame;
  pipeline::VoxelMeshOptions options;
  std::vector<std::pair<std::string, double>> cli_phases;  // read, mesh, check, write
  std::int64_t peak_memory_bytes;
};
nlohmann::json mesh_report_json(const MeshRunInfo& run, const pipeline::VoxelMeshReport& rep);
// Per-label table of a quality report on stdout.
void print_quality_table(const quality::QualityReport& q);

}  // namespace voxmesh::cli
