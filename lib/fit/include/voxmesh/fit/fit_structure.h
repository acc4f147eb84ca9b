// Fitting one template onto one structure of a patient's segmentation (`voxmesh fit`):
// the template's pre-mesh deformed onto the patient with its connectivity kept.
//
//   0. template mesh      the given one, or templates::mesh_template (premesh.h)
//   1. distance maps      the template voxelised (templates/voxelise.h) and the patient's
//                         label, as signed distance maps on isotropic grids
//                         (registration_images.h)
//   2-3. registration     template = fixed, patient = moving: moments + principal axes,
//                         rigid, similarity, affine, B-spline (registration.h)
//        open ends        a bone's shaft is cut where the template's source image ended
//                         (templates/open_ends.h). After a linear first pass the
//                         patient's label is followed past the mapped cut along the mapped
//                         shaft axis; the cut is moved to where the label ends (longer or
//                         shorter), the template re-voxelised and re-meshed, and the
//                         registration run again from the first pass's map (affine,
//                         B-spline). Measured on the OAI femurs: their shafts are 6-45 mm
//                         longer than the default template's.
//        parents          (FitContext) a structure on a bone may be placed by the bone's
//                         map first, or registered together with the bone first
//   4. node mapping       every node through the composite map (node_mapping.h)
//   5. repair             the optimiser: valid, well-shaped elements, boundary nodes on the
//                         patient's surface, anchored to the mapping (repair.h)
//   6. score              Dice, surface distances, volumes, quality (score.h)
// Each stage is timed. The fitted mesh carries the PATIENT's label on every cell (so it
// overlays the segmentation label by label), label_names[patient label] = the template's
// name, and the template mesh's sets and point data ("param", "surface_tags") unchanged.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/fit/node_mapping.h"
#include "voxmesh/fit/registration.h"
#include "voxmesh/fit/registration_images.h"
#include "voxmesh/fit/repair.h"
#include "voxmesh/fit/score.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/templates/premesh.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::fit {

struct FitOptions {
  // Stage 0, when no template mesh is given. Default: hexahedra of 1.5 mm (a knee in
  // minutes; `voxmesh fit --size` changes it).
  templates::TemplateMeshOptions mesh = [] {
    templates::TemplateMeshOptions m;
    m.size_mm = 1.5;
    return m;
  }();
  // Stage 1: the template's voxelisation has the registration grids' spacing (0 there:
  // the automatic rule of registration_images.h) and this many sub-samples per axis.
  int template_supersample = 2;
  RegistrationImageOptions images;
  RegistrationOptions registration;
  // B-spline control-point spacing (mm) for bone templates (femur, tibia) instead of
  // registration.bspline_grid_mm: the bones are large and smooth, and the stage's cost grows
  // with the control points (femur of the 0.5 mm phantom: Dice 0.988 in 7-17 s at 40 mm,
  // 0.995 in 49 s at 20 mm; the repair closes the rest). 0: registration's own.
  double bone_bspline_grid_mm = 40;
  // Open ends (above): adapted when the template has one and its mesh can be re-made
  // (no given template mesh without a TemplateMesher). A move smaller than
  // open_end_tolerance_mm is not made.
  bool adapt_open_ends = true;
  double open_end_tolerance_mm = 2.0;
  // Stage 5; off: the mapped mesh is the result (its inverted elements are reported).
  bool repair = true;
  RepairOptions repair_options;
  ScoreOptions score;
  Status validate() const;
};

// Time of each stage (seconds, wall clock).
struct StageTimes {
  double template_mesh = 0, distance_maps = 0, registration = 0, mapping = 0, repair = 0, score = 0,
         total = 0;
  nlohmann::json to_json() const;
};

struct StructureFitReport {
  std::string name;  // the template's
  std::string type;  // the template's type key
  Label template_label = 0, patient_label = 0;
  std::int64_t nodes = 0, cells = 0;
  bool connectivity_kept = false;  // cells and node ids identical to the template mesh
  QualitySummary template_quality, mapped_quality, fitted_quality;
  LabelAgreement mapped_score;  // after node mapping, before repair
  LabelAgreement fitted_score;  // the result
  nlohmann::json registration;  // RegistrationResult::to_json
  nlohmann::json repair;        // RepairReport::to_json (null when off)
  // Per open end: key, template level, patient's level, adapted or why not (null: none).
  nlohmann::json open_ends;
  // With FitContext::parent: the registration of the union (RegistrationResult::to_json).
  nlohmann::json parent_registration;
  StageTimes seconds;
  nlohmann::json to_json() const;
};

struct StructureFit {
  mesh::Mesh mesh;  // the fitted mesh (patient labels)
  StructureFitReport report;
  PointMapFunction point_map;  // the whole map, template -> patient (mm)
  // The registration's own map (with a FitContext::premap: the part after it).
  std::shared_ptr<const RegistrationTransform> transform;
  // The template the mesh was made from: `t`, or t with its open ends moved.
  templates::Template fitted_template;
};

// Makes a template's pre-mesh (fit_knee: with the cartilages that tag a bone's faces).
using TemplateMesher = std::function<Result<mesh::Mesh>(const templates::Template&)>;

// Starts the registration tries besides its own (registration.h): a parent bone's map
// for the structures on it (fit_knee).
struct FitContext {
  std::vector<LinearCandidate> candidates;
  // A parent's whole map (fit_knee: the femoral cartilage on the femur's), applied to the
  // template mesh before the registration, which then registers the placed mesh's
  // voxelisation; the fit's map is registration o premap. Empty: none. No open-end
  // adaptation then (the structures on a bone have none).
  PointMapFunction premap;
  std::string premap_name = "parent's map";
  // A parent bone to register with: the template together with the bone's template, onto
  // the patient's structure together with the bone's label (parent_label), a thick shape
  // where a thin shell alone is ill-posed; that map is then the premap of the structure's
  // own registration. Null: none.
  const templates::Template* parent = nullptr;
  Label parent_label = 0;
  // Re-meshes an adapted template (open ends); empty: templates::mesh_template with
  // options.mesh when no template mesh is given, else no adaptation.
  TemplateMesher mesher;
  // Neighbours fitted already: the repair excludes the structure from their meshes, not
  // their labels (repair.h).
  std::vector<FittedNeighbour> fitted_neighbours;
};

// `template_mesh`: the template's pre-mesh (null: meshed here with options.mesh), in the
// template's space; any cell labels (they are replaced by patient_label). `neighbours`:
// labels of `patient` the structure must not enter (repair.h; empty for one structure).
// Errors: kInvalidArgument (options; a template mesh without volume cells; no overlap after
// the initialisation), kEmptyLabels (patient_label has no voxel), the stages' own.
Result<StructureFit> fit_structure(const templates::Template& t, const mesh::Mesh* template_mesh,
                                   const image::LabelImage& patient, Label patient_label,
                                   const std::vector<Label>& neighbours, const FitOptions& options,
                                   const FitContext& context = {});

}  // namespace voxmesh::fit
