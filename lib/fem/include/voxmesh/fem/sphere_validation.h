// Judging a mesh of a multi-layer sphere model by FE solutions against the analytic ones
// (shared/docs/validation.md): the uniform-field (l = 1) problem with exact Dirichlet data
// on the mesh boundary, and EEG dipoles (partial integration source, source.h) with the
// potentials at electrodes on the outer surface.
//
// Labels: shell k of the model (0 = innermost) is label k + 1, and `exterior_label`
// (default N + 1) is the medium around the spheres, as make_sphere_phantom labels them.
// Conductivities come from the model (the tensor of anisotropic shells is radial about the
// model's centre, per element centroid) and sigma_exterior.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/analytic.h"
#include "voxmesh/fem/assembly.h"
#include "voxmesh/fem/solve.h"
#include "voxmesh/fem/sphere_model.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::fem {

struct SphereValidationOptions {
  ShellModel model = standard_four_shell();
  Label exterior_label = 0;      // 0: model.num_shells() + 1
  double sigma_exterior = 0.33;  // S/m
  double e0 = 1.0;               // V/m along +z (embedded l = 1 problem)
  // Dipoles: positions at eccentricity e (distance from the centre / the innermost radius
  // R_0, the convention of the doc's check values) in `dipole_directions` directions
  // (sphere_directions), a radial and a tangential unit dipole (1 A m) at each.
  std::vector<double> eccentricities = {0.5, 0.9, 0.99};
  int dipole_directions = 6;
  int electrodes = 200;
  SolveOptions solve;
  AssemblyOptions assembly;
  Label resolved_exterior_label() const;
  Status validate() const;
};

// The l = 1 problem. With cells of the exterior label in the mesh: the embedded variant
// (exact potential as Dirichlet data on every boundary node: a voxel mesh's box faces);
// without: the Dirichlet-on-the-outer-sphere variant (u = cos t on r = R_N, its outer-shell
// expression continued to the boundary nodes, which a voxel mesh places off the sphere).
// Errors are measured on the sphere cells (labels 1..N) and their nodes.
struct UniformFieldResult {
  std::string variant;  // "embedded" or "dirichlet"
  std::int64_t nodes = 0, elements = 0, dirichlet_nodes = 0;
  double rel_l2 = 0;  // relative nodal L2 error over the nodes of sphere cells
  double energy = 0;  // relative energy-norm error over the sphere cells
  double assemble_s = 0;
  SolveReport solve;
  Eigen::VectorXd potential;  // the FE solution per mesh node, V
};
Result<UniformFieldResult> solve_uniform_field_problem(const mesh::Mesh& mesh,
                                                       const SphereValidationOptions& options);

// One (eccentricity, orientation) group of dipoles.
struct DipoleGroup {
  double eccentricity = 0;
  std::string orientation;         // "radial" or "tangential"
  std::vector<Vec3> positions_mm;  // per dipole
  std::vector<double> rdm, lnmag;  // per dipole, after average referencing
  int outside_source_shell = 0;    // dipoles whose containing cell is not label 1
  double rdm_median = 0, rdm_max = 0;
  double lnmag_median = 0, lnmag_max = 0;  // lnmag_max: the largest |lnMAG|, with its sign
};

// Dipoles in the sphere cells only (exterior cells, if any, are dropped first; zero normal
// current on the remaining boundary). Electrodes: for each of `electrodes` directions the
// boundary node whose direction from the centre is closest; the analytic potential is
// evaluated on the outer sphere in that node's own direction, so the electrode positions
// agree in angle and only the node's radius differs (max_electrode_offset_mm).
struct DipoleStudy {
  std::int64_t nodes = 0, elements = 0;
  int electrodes = 0;                  // distinct electrode nodes
  double max_electrode_offset_mm = 0;  // max | |x_node| - R_N |
  std::vector<DipoleGroup> groups;
  double assemble_s = 0, setup_s = 0, solve_s = 0;
  int max_iterations = 0;
};
Result<DipoleStudy> solve_dipole_problems(const mesh::Mesh& mesh,
                                          const SphereValidationOptions& options);

// The conductivity model of the labels above.
ConductivityModel sphere_conductivities(const SphereValidationOptions& options);

}  // namespace voxmesh::fem
