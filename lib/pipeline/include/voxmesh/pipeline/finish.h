// The finishing stage every producer's mesh goes through: verify every element, repair
// invalid ones with the producer's strategy, check quality targets, renumber nodes, and
// report. Producers (the brick mesher today; octree, marching tetrahedra and template
// fitting next) hand over a Mesh in physical LPS coordinates plus whatever the repair
// needs (e.g. boundary::kUnshiftedPositionAttribute); attributes the stage consumed are
// removed before the mesh is handed on.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/quality/report.h"

namespace voxmesh::pipeline {

// done: every element valid and every target met; target missed: valid, but a quality
// target (or a producer's own goal, see FinishReport::missed) was not reached; failed:
// invalid elements remain after repair.
enum class Outcome { kDone, kTargetMissed, kFailed };
const char* outcome_name(Outcome o);

// Repairs the given invalid cells in place; returns how many nodes it moved (0 means
// it has nothing more to try, which ends the repair loop).
using RepairStrategy =
    std::function<std::int64_t(mesh::Mesh& mesh, const std::vector<std::int64_t>& cells)>;

enum class Renumbering {
  kKeep,                // the producer's numbering (the brick mesher's is slice order)
  kReverseCuthillMcKee  // order::reverse_cuthill_mckee on the node graph
};
const char* renumbering_name(Renumbering r);
// "keep" or "rcm"; kInvalidArgument otherwise.
Result<Renumbering> parse_renumbering(const std::string& name);

struct QualityTargets {
  double min_dihedral_deg = 0;     // tets: smallest dihedral angle, degrees (0: no target)
  double min_scaled_jacobian = 0;  // hexes: smallest scaled Jacobian at corners (0: none)
  Status validate() const;
};

struct FinishOptions {
  RepairStrategy repair;      // empty: no repair, invalid elements fail the mesh
  int max_repair_rounds = 8;  // measure -> repair rounds before giving up
  QualityTargets targets;
  Renumbering renumbering = Renumbering::kKeep;
  // Attributes the producer handed over for this stage only; removed at the end.
  std::vector<std::string> consumed_point_attributes;
  Status validate() const;
};

struct FinishReport {
  Outcome outcome = Outcome::kDone;
  std::vector<std::string> missed;  // one line per missed target or failure
  int repair_rounds = 0;            // rounds in which the strategy moved nodes
  std::int64_t nodes_repaired = 0;
  std::int64_t cells_invalid_before_repair = 0;
  quality::QualityReport quality;
  std::int64_t bandwidth_before = 0;  // of the producer's numbering
  std::int64_t bandwidth = 0;         // after renumbering
  std::vector<std::pair<std::string, double>> phase_seconds;
};

// Errors: option errors (kInvalidArgument), storage invariants broken (the Status of
// Mesh::check_invariants, as kInternal: a producer bug). An invalid mesh is not an
// error here: the report says kFailed and the caller decides.
Result<FinishReport> finish_mesh(mesh::Mesh& mesh, const FinishOptions& options);

}  // namespace voxmesh::pipeline
