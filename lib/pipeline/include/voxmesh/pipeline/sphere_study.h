// `voxmesh validate sphere`: builds the multi-layer sphere phantom, meshes it with each
// meshing method, and judges every mesh by FE solutions against the analytic ones
// (fem/sphere_validation.h): the l = 1 uniform-field problem on the phantom embedded in a
// box of exterior medium, and EEG dipoles on the spheres alone.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/sphere_validation.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::pipeline {

// The meshing methods, in table order: staircase and node-shifted (S = 0.3) hexahedra,
// shifted hexahedra whose surface and interface nodes the optimiser then slides onto the
// smooth label surfaces (`mesh --shift 0.3 --improve --smooth-surface`), 5- and 6-tet
// splits, staircase and shifted; graded meshes (e_max = 8 e_min, voxel/octree.h) of
// tetrahedra and of hexahedra with tet/pyramid transitions, staircase and shifted;
// marching tetrahedra on the separating tet6 background with sliver repair, and the same
// with cuts on the voxel faces (sigma 0) and 20 iterations of guarded boundary smoothing.
//   hex, hex-shift, hex-smooth, tet5, tet5-shift, tet6, tet6-shift,
//   tet6-graded, tet6-graded-shift, hybrid-graded, hybrid-graded-shift,
//   marching, marching-smooth
const std::vector<std::string>& sphere_study_methods();
// The isotropic methods but hex-smooth, whose optimiser takes minutes already at 4 mm
// (224 s for the two meshes of the 4 mm phantom): what an empty method list runs.
const std::vector<std::string>& sphere_study_default_methods();

struct SphereStudyOptions {
  double voxel_mm = 2;           // isotropic phantom voxel, e_min = 1
  int shells = 4;                // 4: standard_four_shell, 3: standard_three_shell (no CSF)
  double anisotropic_skull = 1;  // skull tangential:radial ratio (volume constraint); 1: isotropic
  std::vector<std::string> methods;  // empty: sphere_study_default_methods()
  // Exterior medium between the scalp and the box faces, mm; 0: max(2 voxels, 4 mm).
  double margin_mm = 0;
  double shift_factor = 0.3;  // of the *-shift methods
  bool uniform_field = true;  // run the l = 1 problem
  bool dipoles = true;        // run the dipole problems
  bool keep_meshes = false;   // keep each method's l = 1 mesh (for --write-solutions)
  // Model, exterior, dipoles, electrodes and solver; model is replaced from shells and
  // anisotropic_skull.
  fem::SphereValidationOptions validation;
  Status validate() const;
  // The model the options describe.
  fem::ShellModel model() const;
};

struct SphereMethodResult {
  std::string method;
  std::int64_t nodes = 0, elements = 0;  // of the sphere mesh (no exterior)
  double mesh_s = 0;                     // both meshes
  double solve_s = 0;                    // assembly + solves, both problems
  std::optional<fem::UniformFieldResult> uniform_field;
  std::optional<fem::DipoleStudy> dipoles;
  std::optional<mesh::Mesh> embedded_mesh;  // keep_meshes: the l = 1 mesh (with exterior)
};

struct SphereStudy {
  fem::ShellModel model;
  double voxel_mm = 0;
  double box_mm = 0;  // edge of the embedded phantom's cube
  std::vector<SphereMethodResult> methods;
};

// `log` gets a line per finished step (may be empty). Errors: an unknown method, bad
// options, and those of the phantom, mesher and solver.
Result<SphereStudy> run_sphere_study(const SphereStudyOptions& options,
                                     const std::function<void(const std::string&)>& log = {});

}  // namespace voxmesh::pipeline
