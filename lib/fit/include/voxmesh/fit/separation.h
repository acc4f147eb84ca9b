// Separation of the fitted structures of one mesh (fit_knee's last stage): nodes of one
// structure inside another's cells are moved out, onto the other's boundary surface plus
// a clearance, as far as the cells around them stay valid and no worse than a floor.
//
// Why a stage of its own: each structure is repaired against the *labels* of the others
// (repair.h: a non-penetration residual on each neighbour's smoothed label distance), so
// two structures sharing an interface (a cartilage on its bone) both end on one smoothed
// label surface, but each with its own nodes: their faces are different chords of that
// surface and cross it, so the nodes of one lie up to a chord's sagitta inside the other.
// Measured on the fitted synthetic knee (seed 1, 3 mm hexes): 0.17-0.33 mm, at bone /
// cartilage pairs, both directions. Here each structure is held against the others'
// fitted *meshes*: the exact distance to their boundary triangles (score.h's split).
//
// The structures are given in priority order: where two overlap, the later one gives
// way (fit_knee: bones, then cartilages, then menisci, so a bone never moves and the
// soft structure on it adapts). A round: for every node of one structure inside another
// deeper than `tolerance_mm` (measure_interpenetration's test) and not deeper than
// max_depth_mm, with q the nearest point of the other's boundary,
//   - the node's structure gives way: the node wants to move to q plus the clearance;
//   - the other gives way: every node of the boundary face q lies on wants to move by
//     (node - q) plus the clearance, so the face passes the node;
// a node wanted by several keeps the largest move; the nodes of the same structure within
// carry_rings rings of cells of a wanted node follow it, half as far per ring (a smooth
// bump: the cells between keep their shape). All of them move at once (the nodes
// of one interface move alike, so the cells between them keep their shape; one node at a
// time would shear them against the floors); then, while a cell around a moved node is
// inverted or below min(its scaled Jacobian before the round, floor), the step of each
// moved node of that cell is halved (1, 1/2, 1/4, 1/8, then 0: back where it was).
// The giving structure only recedes, so rounds repeat (on the moved geometry) until no
// node is inside, no node moved, or max_rounds.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::fit {

struct SeparationOptions {
  double clearance_mm = 0.01;          // targets this far outside the other structure (>= 0)
  double tolerance_mm = 1e-6;          // nodes deeper than this are moved (> 0)
  double floor_scaled_jacobian = 0.5;  // hexes and tets (repair's target), in [0, 1]
  // Nodes deeper than this are left where they are (and counted): an overlap that deep is
  // a fit's error, not two chords of one surface, and pushing it out would only hide it.
  double max_depth_mm = 1.0;  // > tolerance_mm
  int max_rounds = 8;         // >= 1
  // Rings of cells around each wanted node whose nodes follow it, half as far per ring
  // (>= 0; 0: the wanted nodes alone).
  int carry_rings = 0;
  // kInvalidArgument naming the field.
  Status validate() const;
};

struct SeparationStructure {
  Label label = 0;
  std::int64_t moved_nodes = 0;     // nodes moved at least once
  std::int64_t blocked_nodes = 0;   // inside another structure at the end (no valid step)
  std::int64_t too_deep_nodes = 0;  // of those, deeper than max_depth_mm
  double max_move_mm = 0;           // largest total displacement of a node
  nlohmann::json to_json() const;
};

struct SeparationReport {
  int rounds = 0;
  std::int64_t inside_before = 0, inside_after = 0;  // nodes inside another structure
  double max_depth_before_mm = 0, max_depth_after_mm = 0;
  std::vector<SeparationStructure> structures;  // one per label, in the order given
  double seconds = 0;
  nlohmann::json to_json() const;
};

// Moves nodes of the cells of `labels` (distinct, each a separate body: no node shared
// between two of them; in priority order) as above. Only nodes of those cells move.
// kInvalidArgument for bad options, fewer than 2 labels or a repeated label; a label without cells
// is left out.
Result<SeparationReport> separate_structures(mesh::Mesh* mesh, const std::vector<Label>& labels,
                                             const SeparationOptions& options = {});

}  // namespace voxmesh::fit
