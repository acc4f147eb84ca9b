// JSON and text renderings of library reports, shared by subcommands.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/image/convention.h"
#include "voxmesh/optimize/optimize.h"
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
  double voxel_mm = 0;  // mean voxel edge of the image, for surface distances in voxels
};
nlohmann::json mesh_report_json(const MeshRunInfo& run, const pipeline::VoxelMeshReport& rep);
// The optimiser's quality snapshot; surface distances also in voxels when `voxel_mm` > 0.
nlohmann::json snapshot_json(const optimize::QualitySnapshot& s, double voxel_mm = 0);
// The optimiser's report: outcome, before/after, free nodes, stages, notes.
nlohmann::json optimize_report_json(const optimize::OptimizeReport& r, double voxel_mm = 0);
// Before/after table, stages and notes of an optimiser run on stdout (`voxmesh improve`,
// `voxmesh mesh --improve`).
void print_optimize_report(const optimize::OptimizeReport& r, double voxel_mm = 0);
// Per-label table of a quality report on stdout.
void print_quality_table(const quality::QualityReport& q);

}  // namespace voxmesh::cli
