// A whole knee in one mesh (`voxmesh fit knee`): every structure of a knee template file
// fitted onto its label of one segmentation (fit_structure.h), appended into one mesh with
// the patient's labels, names and the templates' named surfaces, and the contact pairs
// checked for interpenetration.
//
// Structures are named by their role, mapped to the knee file's templates by type (and side
// for the menisci and tibial cartilages):
//   femur                    type femur            (distal_femur)
//   tibia                    type tibia            (proximal_tibia)
//   femoral_cartilage        type femoral_cartilage
//   medial_tibial_cartilage  type tibial_cartilage, side medial
//   lateral_tibial_cartilage type tibial_cartilage, side lateral
//   medial_meniscus          type meniscus, side medial
//   lateral_meniscus         type meniscus, side lateral
// The default label map is pymskt's layout (femur=5, tibia=6, lateral_meniscus=9,
// medial_meniscus=10, femoral_cartilage=1, medial_tibial_cartilage=2,
// lateral_tibial_cartilage=3), the labels of `voxmesh phantom knee` too.
//
// Shared labels: structures given one label (the OAI masks label both tibial cartilages 4)
// are fitted onto the label's connected parts, the largest ones, one each, told apart by
// their bone's registration: the part nearest to the structure's template centroid mapped
// by the femur's (femoral cartilage) or tibia's (the rest) map. The bone must then be in
// the map. Their cells carry the shared label, named by the structures' common suffix
// ("tibial_cartilage"); their face sets keep their own names; each is scored against its
// part.
//
// Structures on a bone start from it: a cartilage (femoral on the femur, tibial on the
// tibia) is first registered together with its bone (the union of both templates, with the
// bone's patient length, onto the union of both labels: a thick shape where a thin shell
// alone is ill-posed) and then alone from there (FitContext::parent); a meniscus gets the
// tibia's linear map among its starts. Measured on the OAI knee 9001104 (femur, femoral
// cartilage): femoral cartilage Dice 0.19 on its own principal axes, 0.80 this way.
//
// Non-penetration: each structure is repaired with every other structure as an excluded
// region (repair.h): those fitted before it by their fitted meshes (structure_field.h),
// the others by their labels; then the fitted structures are separated against each
// other's meshes (separation.h: structures sharing a label interface, a cartilage on its
// bone, both end on that one surface with different nodes, whose faces cross it); the
// result is measured per pair in both directions (score.h, measure_interpenetration):
// nodes of one structure inside the other's cells and their depth, as fitted and as
// separated.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fit/fit_structure.h"
#include "voxmesh/fit/score.h"
#include "voxmesh/fit/separation.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::fit {

struct KneeStructure {
  std::string role;  // "femur", "medial_meniscus", ... (above)
  Label label = 0;   // its label in the segmentation
};

// The seven roles with pymskt's labels, in fitting order (bones, cartilages, menisci).
std::vector<KneeStructure> default_knee_map();
// The role names, in the order above.
const std::vector<std::string>& knee_roles();
// "femur=5,tibia=6,...": roles from knee_roles(), labels 1..65535, each role at most once.
// Roles left out are not fitted. kInvalidArgument naming the bad entry.
Result<std::vector<KneeStructure>> parse_knee_map(const std::string& text);
// The template of `role` in a knee file's list; kInvalidArgument when it has none.
Result<const templates::Template*> template_for_role(const std::vector<templates::Template>& knee,
                                                     const std::string& role);

struct KneeFitOptions {
  FitOptions structure;  // for every structure
  // A structure whose label has no voxel: skipped with a notice (the default map, where a
  // knee may lack menisci) or, false, an error (labels the user asked for).
  bool skip_empty = true;
  // Cartilage registered together with its bone first (above); false: alone, with the
  // bone's linear map among its starts (as a meniscus).
  bool cartilage_with_bone = true;
  // Each structure's repair excludes it from the structures fitted before it by their
  // fitted meshes (structure_field.h; overlaps deeper than separation.max_depth_mm are
  // not pushed), not their labels (above); false: by their labels.
  bool exclude_fitted_meshes = true;
  // The separation stage (above); its floor is the repair's quality target.
  bool separate = true;
  SeparationOptions separation;
  Status validate() const {
    if (Status s = structure.validate(); !s) return s;
    return separation.validate();
  }
};

struct KneeFitReport {
  std::vector<StructureFitReport> structures;  // fitted, in fitting order
  // Roles not fitted and why ("label 9 has no voxel in the segmentation").
  std::vector<std::pair<std::string, std::string>> skipped;
  std::vector<Interpenetration> interpenetration;  // per ordered pair, the final mesh
  double max_penetration_mm = 0;
  // As fitted, before the separation (empty without it), and the separation's report
  // (SeparationReport::to_json, each structure with its role and patient label, and for
  // those whose nodes moved their score before and after; null without it).
  std::vector<Interpenetration> interpenetration_fitted;
  double max_penetration_fitted_mm = 0;
  nlohmann::json separation;
  // The structures repaired once more against the fitted meshes of those after them
  // (fit_knee.cpp): role, label, their nodes inside those meshes before and after, seconds,
  // RepairReport::to_json. Null without exclude_fitted_meshes.
  nlohmann::json second_repairs;
  double seconds = 0;
  nlohmann::json to_json() const;
};

struct KneeFit {
  mesh::Mesh mesh;  // all fitted structures, appended (separate bodies)
  KneeFitReport report;
};

// `knee`: the templates of a knee file (templates::read_templates). A role whose label has
// no voxel in `patient` is skipped with a notice in the report (or kEmptyLabels, see
// skip_empty); a structure whose template the knee file lacks, or a shared label with fewer
// parts than structures, is kInvalidArgument. kEmptyLabels when nothing is left to fit.
Result<KneeFit> fit_knee(const std::vector<templates::Template>& knee,
                         const image::LabelImage& patient, const std::vector<KneeStructure>& map,
                         const KneeFitOptions& options);

}  // namespace voxmesh::fit
