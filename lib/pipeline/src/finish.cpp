#include "voxmesh/pipeline/finish.h"

#include <sstream>

#include "voxmesh/core/timer.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/order/bandwidth.h"
#include "voxmesh/order/renumber.h"

namespace voxmesh::pipeline {

const char* outcome_name(Outcome o) {
  static constexpr const char* kNames[] = {"done", "target missed", "failed"};
  return kNames[static_cast<int>(o)];
}

const char* renumbering_name(Renumbering r) { return r == Renumbering::kKeep ? "keep" : "rcm"; }

Result<Renumbering> parse_renumbering(const std::string& name) {
  if (name == "keep") return Renumbering::kKeep;
  if (name == "rcm") return Renumbering::kReverseCuthillMcKee;
  return Status::error(ErrorCode::kInvalidArgument,
                       "unknown node renumbering '" + name + "' (expected keep or rcm)");
}

Status QualityTargets::validate() const {
  if (!(min_dihedral_deg >= 0 && min_dihedral_deg < 70.5)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "target minimum dihedral angle must lie in [0, 70.5) degrees "
                         "(a regular tetrahedron has 70.53)");
  }
  if (!(min_scaled_jacobian >= 0 && min_scaled_jacobian <= 1)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "target minimum scaled Jacobian must lie in [0, 1]");
  }
  return Status::ok();
}

Status FinishOptions::validate() const {
  VOXMESH_RETURN_IF_ERROR(targets.validate());
  if (max_repair_rounds < 0) {
    return Status::error(ErrorCode::kInvalidArgument, "repair rounds must be >= 0");
  }
  return Status::ok();
}

namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

Result<FinishReport> finish_mesh(mesh::Mesh& mesh, const FinishOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  if (Status s = mesh.check_invariants(); !s) {
    return Status::error(ErrorCode::kInternal,
                         "the producer's mesh is inconsistent: " + s.message());
  }
  PhaseTimer timer;
  FinishReport r;
  r.quality = quality::measure_quality(mesh);
  r.cells_invalid_before_repair = r.quality.total.inverted;
  timer.lap("verify");
  if (!r.quality.all_valid() && options.repair) {
    for (int round = 0; round < options.max_repair_rounds && !r.quality.all_valid(); ++round) {
      const std::int64_t moved = options.repair(mesh, quality::find_invalid_cells(mesh));
      if (moved == 0) break;
      ++r.repair_rounds;
      r.nodes_repaired += moved;
      r.quality = quality::measure_quality(mesh);
    }
    timer.lap("repair");
  }
  for (const std::string& name : options.consumed_point_attributes) mesh.point_data.remove(name);

  if (!r.quality.all_valid()) {
    r.outcome = Outcome::kFailed;
    r.missed.push_back(std::to_string(r.quality.total.inverted) +
                       " elements have a non-positive volume or Jacobian");
  } else {
    const quality::QualityStats& t = r.quality.total;
    if (options.targets.min_dihedral_deg > 0 && t.tets > 0 &&
        t.min_dihedral_deg < options.targets.min_dihedral_deg) {
      r.missed.push_back("smallest dihedral angle " + format_number(t.min_dihedral_deg) +
                         " degrees is below the target " +
                         format_number(options.targets.min_dihedral_deg));
    }
    if (options.targets.min_scaled_jacobian > 0 && t.hexes > 0 &&
        t.min_scaled_jacobian_corner < options.targets.min_scaled_jacobian) {
      r.missed.push_back("smallest hex scaled Jacobian " +
                         format_number(t.min_scaled_jacobian_corner) + " is below the target " +
                         format_number(options.targets.min_scaled_jacobian));
    }
    if (!r.missed.empty()) r.outcome = Outcome::kTargetMissed;
  }

  r.bandwidth_before = order::bandwidth(mesh);
  r.bandwidth = r.bandwidth_before;
  if (options.renumbering == Renumbering::kReverseCuthillMcKee && mesh.num_points() > 0) {
    const mesh::Graph graph = mesh::node_graph(mesh, mesh::node_cells(mesh));
    VOXMESH_RETURN_IF_ERROR(mesh::permute_nodes(mesh, order::reverse_cuthill_mckee(graph)));
    r.bandwidth = order::bandwidth(mesh);
    timer.lap("renumber");
  } else {
    timer.lap("bandwidth");
  }
  r.phase_seconds = timer.phases();
  return r;
}

}  // namespace voxmesh::pipeline
