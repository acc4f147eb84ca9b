// Stage 5 of a fit: repair and surface fit of a mapped template mesh with the optimiser
// (optimize.h). After node mapping (node_mapping.h) the mesh has the template's
// connectivity but its boundary lies only near the patient's surface and a registration
// fold may have inverted some elements. Here:
//   * boundary nodes are held on the patient's surface of the structure's label
//     (optimize::label_boundary_field: the smoothed signed distance, negative inside);
//   * interior nodes move freely;
//   * every node is weakly anchored to where the mapping put it (the registration's
//     correspondence is kept where the surface and quality do not ask otherwise);
//   * boundary nodes are excluded from each neighbour's region (the non-penetration
//     residual of node_constraints.h, field: the neighbour's label_boundary_field).
// Feature nodes of the template's surface (nodes in two or more of its named surfaces,
// point data "surface_tags": meniscus rims and horns, cartilage edges) sit on sharp edges
// that one smooth field would round off; RepairOptions::features says what they do.
// Two optimiser passes (repair.cpp says why): when elements are inverted or below the
// targets, first with the boundary fixed, no anchors, around the bad elements (unfolds a
// registration fold locally); then the surface fit with every constraint above; then, only
// if a node is still inside a neighbour, the surface fit again with a lower quality target
// (RepairOptions::relaxed_target_scaled_jacobian).
// Connectivity, labels, sets and attributes are never touched; only node positions.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/optimize/label_surfaces.h"
#include "voxmesh/optimize/optimize.h"

namespace voxmesh::fit {

// What the feature nodes of the template's surface do (see the header comment).
// Measured (before the pre-fit existed) on a mapped meniscus (test_repair.cpp,
// DISABLED_RepairMeasureOptions), |phi|
// at the boundary nodes in patient voxels, mean / max, target scaled Jacobian 0.5 (0.3):
//   hold    0.010 / 0.40  (0.022 / 0.80)
//   anchor  0.008 / 0.39  (0.003 / 0.22)   the default
//   free    0.111 / 1.66  (0.095 / 1.34)   a free rim drifts off the surface, its faces
//                                          pulling the neighbouring nodes with it
// (the template mesh itself, unmapped: 0.20 / 1.02 against the same smoothed field).
enum class RepairFeatures {
  kHold,    // held on the patient's surface like every other boundary node
  kAnchor,  // on the surface too, but anchored with feature_anchor_weight (stronger)
  kFree,    // not held: free, anchored with feature_anchor_weight
};
const char* repair_features_name(RepairFeatures f);
Result<RepairFeatures> parse_repair_features(const std::string& name);  // hold|anchor|free

// The optimiser's defaults for mapped template meshes (repair.cpp says why, measured).
optimize::OptimizeOptions repair_optimize_defaults();

struct RepairOptions {
  optimize::OptimizeOptions optimize = repair_optimize_defaults();
  optimize::LabelSurfaceOptions surface;  // the patient's surface field (and neighbours')
  bool surface_fit = true;  // boundary nodes held on the patient's surface (else fixed)
  // Every node anchored to its mapped position: residual anchor_weight x |x - x0| / h (h:
  // the node's mean edge length), beside the surface residual surface_weight x phi / h and
  // the shape residuals mu - 1 (order 1 per corner): 0.1 lets a node leave its mapped
  // place by about a few h where the shape or surface ask for it. 0 = no anchors.
  // (Measured, meniscus above, hold: 1.0 instead of 0.1 keeps rims nearer their mapped
  // place, mean |phi| 0.011 vs 0.010 voxels: the surface dominates either way.)
  double anchor_weight = 0.1;
  RepairFeatures features = RepairFeatures::kAnchor;
  double feature_anchor_weight = 1.0;  // kAnchor / kFree: the feature nodes' anchor weight
  // Non-penetration: weight of w max(0, c - phi_neighbour) / h on the boundary nodes, and
  // the clearance c (mm) they keep from each neighbour's region.
  double exclusion_weight = 10;
  double exclusion_clearance_mm = 0;
  // Pre-fit (before the optimiser): every held boundary node projected onto the patient's
  // surface (Newton steps on phi), the displacements extended to the interior nodes by
  // prefit_iterations Jacobi sweeps of Laplace's equation (a harmonic correction of the
  // registration's smooth residual), at the largest fraction (1, 1/2, 1/4) that inverts no
  // more elements and keeps the worst above min(its mapped value, 0.2); else not at all.
  // Measured (test_repair.cpp DISABLED_RepairMeasurePhantom: knee phantom seed 1, 1 mm
  // voxels, 2 mm template meshes, the truth map plus a smooth error of up to 1.5 mm), off
  // -> on: femur |phi| mean / max 0.079 / 1.45 -> 0.057 / 0.35 mm, deepest penetration
  // 0.17 -> 0.04 mm, 56 -> 32 s; lateral meniscus 0.21 / 1.44 -> 0.09 / 1.09 mm, deepest
  // 0.18 -> 0.08 mm; the medial meniscus's pre-fit inverts elements at every fraction
  // (its thin inner rim) and is dropped: 0.26 / 1.25 mm either way. Feature nodes take
  // the harmonic displacement of their neighbours instead of their own projection
  // (lateral meniscus: 0.09 / 1.09 mm, min scaled Jacobian 0.43, 3 nodes inside a
  // neighbour -> 0.15 / 1.26 mm, 0.50, none inside).
  bool prefit = true;
  int prefit_iterations = 100;
  // Pass 1 (repair.cpp: untangle and shape with the boundary fixed where elements are
  // inverted or below the targets) before the surface fit; false: straight to the surface
  // fit (a mesh repaired already, fit_knee's repair against the structures fitted after it).
  bool unfold_pass = true;
  // When nodes are still inside a neighbour after the surface fit (its never-worse
  // floors at optimize.target_scaled_jacobian stop the elements that would have to shear),
  // one more pass with this lower hex target (in [0, 1]; >= the target: no such pass).
  double relaxed_target_scaled_jacobian = 0.3;
  Status validate() const;
};

struct RepairReport {
  optimize::OptimizeReport optimize;
  std::int64_t boundary_nodes = 0, interior_nodes = 0, anchored_nodes = 0, excluded_nodes = 0;
  std::int64_t feature_nodes = 0;  // nodes in two or more template surfaces
  double field_seconds = 0;        // the patient's and neighbours' surface fields
  double seconds = 0;              // fields + optimisation
  nlohmann::json to_json() const;
};

// `mesh`: one structure's template mesh after node mapping (its cells may carry any
// labels: the whole mesh is that one structure); `patient`, `label`: its segmentation;
// `neighbours`: labels of the patient image whose regions the structure must not enter
// (its neighbours in a knee; empty for one structure; `label` itself and labels without
// voxels are skipped). Boundary nodes of the mesh are held on the patient's surface of
// `label`, interior nodes free, all anchored to where the mapping put them; boundary
// nodes excluded from each neighbour's region. Every element valid at the end or the
// report's optimize.outcome and notes say why not.
// `fitted`: neighbours already fitted (fit_knee: the structures before this one), excluded
// against their fitted meshes (structure_field.h) instead of their labels.
// Errors: kInvalidArgument (options, a mesh without volume cells, non-finite nodes),
// kEmptyLabels (`label` has no voxel), kTooLarge (fields).
struct FittedNeighbour {
  Label label = 0;  // its label in `patient`
  std::shared_ptr<const optimize::SurfaceField> field;
};
Result<RepairReport> repair_mapped_mesh(mesh::Mesh* mesh, const image::LabelImage& patient,
                                        Label label, const std::vector<Label>& neighbours,
                                        const RepairOptions& options = {},
                                        const std::vector<FittedNeighbour>& fitted = {});

}  // namespace voxmesh::fit
