// Template pre-meshes: the mesh of a template (or of every template of a knee file) that
// later stages map onto a patient's segmentation with its connectivity kept.
//
//   meniscus            structured hexahedral sweep along the ring (meniscus_mesh.h)
//   femur, tibia        the voxel path on the voxelised template: voxelise at
//                       size_mm / bone_e_min, supersampled, then pipeline::mesh_label_image
//                       with node shifting (bone_mesh.h)
//   *_cartilage         the structured layer mesh over the bone's surface patch
//                       (layer_mesh.h)
// Tets (tet5, tet6): structured meshes are split (hex_split.h); bones come from the voxel
// path's own splits. Every mesh is in world mm with positive volumes, cells labelled with
// the template's label, label_names[label] = name, and the surface tags of
// surface_tags.h; point data "param" where the template has parametric coordinates
// (meniscus, cartilage; bones have none).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/templates/template.h"
#include "voxmesh/voxel/brick_mesher.h"

namespace voxmesh::templates {

struct TemplateMeshOptions {
  voxel::ElementType element = voxel::ElementType::kHex;
  // Target element edge length (mm), > 0: the sweep's and the layer mesh's in-surface
  // spacing, the bones' brick edge.
  double size_mm = 1.0;
  // Bones: voxels per brick edge (voxel = size_mm / bone_e_min) and sub-samples per voxel
  // and axis of the voxelisation (1..8). A brick's label is the majority of its voxels,
  // so the volume is quantised at the brick size whatever e_min: e_min = 1 with 2^3
  // sub-samples labels each brick by 8 samples of the exact solid at the same cost.
  int bone_e_min = 1;
  int bone_supersample = 2;
  // Bones: node shifting factor S at the surface, in [0, 0.3] (node_shift.h); the hex
  // scaled Jacobian bound is 1 - 3 S, so 0.2 keeps bone hexes >= 0.4 > the 0.3 target.
  double bone_shift = 0.2;
  // Quality targets (what `template mesh` exits 4 for when missed; 0 switches one off):
  double min_scaled_jacobian = 0.5;       // sweep and layer hexahedra, corners and Gauss
  double min_scaled_jacobian_bone = 0.3;  // voxel-path hexahedra
  double min_dihedral_deg = 15;           // every tet
  double max_volume_error = 0.01;         // |V_mesh - V_analytic| / V_analytic
  // Quadrature grid of the analytic volume where no closed form exists (mm, measure.h).
  double analytic_grid_mm = 0.25;
  Status validate() const;
};

// One template's mesh, measured.
struct TemplateMeshReport {
  std::string name;
  std::string type;    // the "type" key
  std::string method;  // "sweep", "voxel", "layer"
  Label label = 0;
  std::string element;  // hex, tet5, tet6
  std::int64_t nodes = 0;
  std::int64_t cells = 0;
  double volume_mm3 = 0;           // sum of element volumes
  double analytic_volume_mm3 = 0;  // of the template's exact solid
  std::string analytic_method;     // "pappus" or "quadrature"
  double volume_error = 0;         // (V_mesh - V_analytic) / V_analytic
  // Hexes: min scaled Jacobian over corners and over the 2x2x2 Gauss points (1 when none).
  double min_scaled_jacobian_corner = 1;
  double min_scaled_jacobian_gauss = 1;
  // Tets: dihedral angle range (degrees; 0 when none).
  double min_dihedral_deg = 0;
  double max_dihedral_deg = 0;
  std::int64_t inverted = 0;
  // Surface tag coverage (surface_tags.h): boundary faces, and those in no or in 2+ sets.
  std::int64_t boundary_faces = 0;
  std::int64_t untagged_faces = 0;
  std::int64_t multiply_tagged_faces = 0;
  // One line per missed target ("min scaled Jacobian 0.42 < 0.5").
  std::vector<std::string> missed;
  bool targets_met() const { return missed.empty(); }
  nlohmann::json to_json() const;
};

struct TemplateMesh {
  mesh::Mesh mesh;
  std::vector<TemplateMeshReport> reports;  // one per template meshed
};

// One template. `cartilages`: the cartilage templates whose interface tags the bone faces
// (bones only; a bone meshed alone has only _REST faces unless they are given).
Result<TemplateMesh> mesh_template(const Template& t, const TemplateMeshOptions& options,
                                   const std::vector<Template>& cartilages = {});

// Every template (a knee file's list), meshed on its own and appended into one mesh:
// labels and names kept, set names unique by their NAME_ prefix. Point data of the parts
// is concatenated: "surface_tags" (bits per the part's own surface list, 0 where a part
// has none) and "param" (-1, -1, -1 on nodes of parts without parametric coordinates).
// The parts are separate bodies: nodes on a bone-cartilage interface are not shared.
Result<TemplateMesh> mesh_templates(const std::vector<Template>& templates,
                                    const TemplateMeshOptions& options);

// The bones' pre-mesh by the voxel path (bone_mesh.cpp): voxelise `bone` alone at
// size_mm / bone_e_min (bone_supersample^3 sub-samples, a margin of two bricks), then
// pipeline::mesh_label_image (bricks of bone_e_min voxels, node shifting bone_shift at
// the surface, the element type's own split). Tags: a boundary face is on the cartilage
// interface when a point just outside it (centroid + d n for d = 1/4, 1/2, 1 voxel along
// the outward normal: the shifted staircase lies within about half a voxel of the true
// surface on either side) is inside one of `cartilages`; else _REST.
Result<mesh::Mesh> mesh_bone(const Template& bone, const TemplateMeshOptions& options,
                             const std::vector<Template>& cartilages);

// Measures a finished part and fills the report's quality, volume and coverage fields
// (and `missed` against the options' targets). `hex_target`: the scaled Jacobian target
// for this part's hexahedra.
void measure_template_mesh(const mesh::Mesh& mesh, const TemplateMeshOptions& options,
                           double hex_target, TemplateMeshReport* report);

}  // namespace voxmesh::templates
