#include "voxmesh/fem/sphere_validation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "voxmesh/core/timer.h"
#include "voxmesh/fem/error_norms.h"
#include "voxmesh/fem/measures.h"
#include "voxmesh/fem/source.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::fem {
namespace {

// Nodes on faces of one cell only.
std::vector<Index> boundary_nodes(const mesh::Mesh& mesh) {
  const mesh::NodeCells incidence = mesh::node_cells(mesh);
  const mesh::FaceTable faces = mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundary);
  std::vector<char> on(static_cast<std::size_t>(mesh.num_points()), 0);
  for (const mesh::Face& f : faces.faces) {
    const auto nodes = mesh::face_nodes(mesh, f);
    for (Index n : nodes) {
      if (n >= 0) on[n] = 1;
    }
  }
  std::vector<Index> out;
  for (Index p = 0; p < static_cast<Index>(on.size()); ++p) {
    if (on[p]) out.push_back(p);
  }
  return out;
}

Vec3 point_of(const mesh::Mesh& mesh, Index p) {
  const double* x = mesh.point(p);
  return {x[0], x[1], x[2]};
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A unit vector perpendicular to u: the direction of increasing polar angle where defined,
// else x.
Vec3 tangent_of(const Vec3& u) {
  const double rho = std::hypot(u[0], u[1]);
  if (rho < 1e-9) return {1, 0, 0};
  // e_theta = (cos t cos p, cos t sin p, -sin t)
  return {u[2] * u[0] / rho, u[2] * u[1] / rho, -rho};
}

}  // namespace

Label SphereValidationOptions::resolved_exterior_label() const {
  return exterior_label != 0 ? exterior_label : static_cast<Label>(model.num_shells() + 1);
}

Status SphereValidationOptions::validate() const {
  if (Status s = model.validate(); !s) return s;
  auto bad = [](const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); };
  if (model.num_shells() + 1 > kMaxLabel) return bad("sphere validation: too many shells");
  if (exterior_label != 0 && exterior_label <= model.num_shells()) {
    return bad("sphere validation: the exterior label " + std::to_string(exterior_label) +
               " is a shell's label (1.." + std::to_string(model.num_shells()) + ")");
  }
  if (!std::isfinite(sigma_exterior) || sigma_exterior <= 0) {
    return bad("sphere validation: the exterior conductivity must be > 0 S/m");
  }
  if (!std::isfinite(e0) || e0 == 0) return bad("sphere validation: E0 must be finite and != 0");
  for (double e : eccentricities) {
    if (!(e > 0 && e < 1)) {
      return bad("sphere validation: eccentricities must lie in (0, 1), got " + std::to_string(e));
    }
  }
  if (dipole_directions < 1) return bad("sphere validation: dipole directions must be >= 1");
  if (electrodes < 3) return bad("sphere validation: at least 3 electrodes");
  if (Status s = solve.validate(); !s) return s;
  return assembly.validate();
}

ConductivityModel sphere_conductivities(const SphereValidationOptions& options) {
  ConductivityModel sigma;
  sigma.centre_mm = options.model.centre_mm;
  for (int k = 0; k < options.model.num_shells(); ++k) {
    sigma.by_label[static_cast<Label>(k + 1)] = {options.model.sigma_radial[k],
                                                 options.model.sigma_tangential[k]};
  }
  sigma.by_label[options.resolved_exterior_label()] = {options.sigma_exterior,
                                                       options.sigma_exterior};
  return sigma;
}

Result<UniformFieldResult> solve_uniform_field_problem(const mesh::Mesh& mesh,
                                                       const SphereValidationOptions& options) {
  if (Status s = options.validate(); !s) return s;
  const ConductivityModel sigma = sphere_conductivities(options);
  if (Status s = sigma.validate_for(mesh); !s) return s;
  const Label exterior = options.resolved_exterior_label();
  const bool embedded =
      std::find(mesh.labels.begin(), mesh.labels.end(), exterior) != mesh.labels.end();
  auto analytic =
      solve_uniform_field(options.model,
                          embedded ? UniformFieldSolution::Variant::kEmbedded
                                   : UniformFieldSolution::Variant::kDirichletOuterSphere,
                          options.sigma_exterior, embedded ? options.e0 : 1.0);
  if (!analytic) return analytic.status();

  UniformFieldResult out;
  out.variant = embedded ? "embedded" : "dirichlet";
  out.nodes = mesh.num_points();
  out.elements = mesh.num_cells();
  auto t0 = std::chrono::steady_clock::now();
  auto k = assemble_stiffness(mesh, sigma, options.assembly);
  if (!k) return k.status();
  out.assemble_s = seconds_since(t0);

  DirichletCondition dirichlet;
  dirichlet.nodes = boundary_nodes(mesh);
  dirichlet.values.reserve(dirichlet.nodes.size());
  for (Index p : dirichlet.nodes)
    dirichlet.values.push_back(analytic->potential(point_of(mesh, p)));
  out.dirichlet_nodes = static_cast<std::int64_t>(dirichlet.nodes.size());
  Eigen::VectorXd load = Eigen::VectorXd::Zero(mesh.num_points());
  auto u = solve_linear_system(*k, load, dirichlet, options.solve, &out.solve);
  if (!u) return u.status();

  // Errors on the spheres: cells of labels 1..N and their nodes.
  std::vector<char> in_spheres(static_cast<std::size_t>(mesh.num_cells()), 0);
  std::vector<char> sphere_node(static_cast<std::size_t>(mesh.num_points()), 0);
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (mesh.labels[c] >= 1 && mesh.labels[c] <= options.model.num_shells()) {
      in_spheres[c] = 1;
      const Index* nodes = mesh.cell_nodes(c);
      for (int i = 0; i < mesh.cell_size(c); ++i) sphere_node[nodes[i]] = 1;
    }
  }
  std::vector<double> numeric, exact;
  for (Index p = 0; p < mesh.num_points(); ++p) {
    if (!sphere_node[p]) continue;
    numeric.push_back((*u)[p]);
    exact.push_back(analytic->potential(point_of(mesh, p)));
  }
  if (numeric.empty()) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "sphere validation: the mesh has no cells of the shell labels 1.." +
                             std::to_string(options.model.num_shells()));
  }
  out.rel_l2 = relative_l2(numeric, exact);
  const UniformFieldSolution& a = *analytic;
  auto energy = energy_norm_error(
      mesh, sigma, *u, [&a](const Vec3& x) { return a.gradient(x); }, in_spheres, options.assembly);
  if (!energy) return energy.status();
  out.energy = energy->relative();
  out.potential = std::move(*u);
  return out;
}

Result<DipoleStudy> solve_dipole_problems(const mesh::Mesh& input,
                                          const SphereValidationOptions& options) {
  if (Status s = options.validate(); !s) return s;
  const int num_shells = options.model.num_shells();
  // The sphere cells only.
  std::vector<Label> shell_labels;
  for (int k = 1; k <= num_shells; ++k) shell_labels.push_back(static_cast<Label>(k));
  auto extracted = mesh::extract_labels(input, shell_labels);
  if (!extracted) return extracted.status();
  const mesh::Mesh& mesh = extracted->mesh;
  if (mesh.num_cells() == 0) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "sphere validation: the mesh has no cells of the shell labels 1.." +
                             std::to_string(num_shells));
  }
  const ConductivityModel sigma = sphere_conductivities(options);
  if (Status s = sigma.validate_for(mesh); !s) return s;

  DipoleStudy out;
  out.nodes = mesh.num_points();
  out.elements = mesh.num_cells();

  // Electrodes: the boundary node closest in direction to each of the requested directions.
  const std::vector<Index> surface = boundary_nodes(mesh);
  const Vec3 centre = options.model.centre_mm;
  std::vector<Vec3> surface_dir(surface.size());
  std::vector<double> surface_r(surface.size());
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const Vec3 x = point_of(mesh, surface[i]);
    const Vec3 d = {x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]};
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    surface_r[i] = r;
    surface_dir[i] = r > 0 ? Vec3{d[0] / r, d[1] / r, d[2] / r} : Vec3{0, 0, 1};
  }
  std::vector<std::size_t> chosen;
  for (const Vec3& e : sphere_directions(options.electrodes)) {
    std::size_t best = 0;
    double best_dot = -2;
    for (std::size_t i = 0; i < surface.size(); ++i) {
      const double d =
          e[0] * surface_dir[i][0] + e[1] * surface_dir[i][1] + e[2] * surface_dir[i][2];
      if (d > best_dot) {
        best_dot = d;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<Index> electrode_nodes;
  std::vector<Vec3> electrode_dirs;
  const double outer = options.model.radii_mm.back();
  for (std::size_t i : chosen) {
    electrode_nodes.push_back(surface[i]);
    electrode_dirs.push_back(surface_dir[i]);
    out.max_electrode_offset_mm =
        std::max(out.max_electrode_offset_mm, std::abs(surface_r[i] - outer));
  }
  out.electrodes = static_cast<int>(electrode_nodes.size());

  auto t0 = std::chrono::steady_clock::now();
  auto k = assemble_stiffness(mesh, sigma, options.assembly);
  if (!k) return k.status();
  out.assemble_s = seconds_since(t0);
  auto locator = CellLocator::build(mesh);
  if (!locator) return locator.status();

  // Pure Neumann: the first electrode is held at 0 V (any reference: the potentials are
  // average-referenced before comparing).
  t0 = std::chrono::steady_clock::now();
  SolveReport setup_report;
  auto solver = LinearSolver::prepare(*k, {electrode_nodes.front()}, options.solve, &setup_report);
  if (!solver) return solver.status();
  out.setup_s = seconds_since(t0);

  const double r_inner = options.model.radii_mm.front();
  const std::vector<Vec3> source_dirs = sphere_directions(options.dipole_directions);
  for (double ecc : options.eccentricities) {
    for (const char* orientation : {"radial", "tangential"}) {
      DipoleGroup group;
      group.eccentricity = ecc;
      group.orientation = orientation;
      for (const Vec3& s : source_dirs) {
        Dipole dipole;
        for (int a = 0; a < 3; ++a) dipole.position_mm[a] = centre[a] + ecc * r_inner * s[a];
        dipole.moment_am = std::string(orientation) == "radial" ? s : tangent_of(s);
        double xi[3];
        const std::int64_t cell = locator->locate(dipole.position_mm.data(), xi);
        if (cell >= 0 && mesh.labels[cell] != 1) ++group.outside_source_shell;
        Eigen::VectorXd load = Eigen::VectorXd::Zero(mesh.num_points());
        if (Status st =
                add_dipole_partial_integration(mesh, *locator, dipole, options.assembly, load);
            !st) {
          return st;
        }
        SolveReport report;
        t0 = std::chrono::steady_clock::now();
        auto u = solver->solve(load, {0.0}, &report);
        if (!u) return u.status();
        out.solve_s += seconds_since(t0);
        out.max_iterations = std::max(out.max_iterations, report.iterations);
        std::vector<double> numeric;
        numeric.reserve(electrode_nodes.size());
        for (Index p : electrode_nodes) numeric.push_back((*u)[p]);
        auto exact = dipole_surface_potentials(options.model, dipole, electrode_dirs);
        if (!exact) return exact.status();
        const TopographyErrors e =
            topography_errors(average_referenced(numeric), average_referenced(*exact));
        group.positions_mm.push_back(dipole.position_mm);
        group.rdm.push_back(e.rdm);
        group.lnmag.push_back(e.lnmag);
      }
      group.rdm_median = median(group.rdm);
      group.rdm_max = *std::max_element(group.rdm.begin(), group.rdm.end());
      group.lnmag_median = median(group.lnmag);
      for (double l : group.lnmag) {
        if (std::abs(l) > std::abs(group.lnmag_max)) group.lnmag_max = l;
      }
      out.groups.push_back(std::move(group));
    }
  }
  return out;
}

}  // namespace voxmesh::fem
