// voxmesh validate sphere: mesh the multi-layer sphere phantom with every method and judge
// each mesh by FE solutions against analytic ones (pipeline/sphere_study.h).
// voxmesh validate mesh MESH --sphere R1,..,RN --sigma ...: the same measures on a user's own
// mesh of a sphere model (fem/sphere_validation.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "voxmesh/fem/sphere_validation.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/io/plot.h"
#include "voxmesh/pipeline/sphere_study.h"

namespace voxmesh::cli {

namespace {

// Options both subcommands share: dipoles, electrodes, solver.
struct ValidateCommon {
  std::vector<double> eccentricities = {0.5, 0.9, 0.99};
  int dipole_directions = 6;
  int electrodes = 200;
  std::string preconditioner = "amg";
  double tolerance = 1e-10;
  bool no_dipoles = false;
  bool no_uniform_field = false;
  std::string json;
};

struct ValidateSphereArgs {
  std::vector<double> voxels = {2};
  std::vector<std::string> methods;
  int shells = 4;
  double anisotropic_skull = 1;
  std::string plot;
  std::string write_solutions;
};

struct ValidateMeshArgs {
  std::string mesh;
  std::vector<double> radii;
  std::vector<double> sigma;
  std::vector<double> sigma_tangential;
  std::vector<double> centre = {0, 0, 0};
  int exterior_label = 0;
  double sigma_exterior = 0.33;
};

void add_validate_common(CLI::App* app, ValidateCommon& c) {
  app->add_option("--eccentricities", c.eccentricities,
                  "Dipole eccentricities (distance from the centre / innermost radius)")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--dipole-directions", c.dipole_directions,
                  "Source positions per eccentricity (a radial and a tangential dipole each)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  app->add_option("--electrodes", c.electrodes, "Electrodes on the outer surface")
      ->check(CLI::Range(3, 100000))
      ->capture_default_str();
  app->add_option("--preconditioner", c.preconditioner,
                  "CG preconditioner: amg (aggregation multigrid), ic (incomplete Cholesky) or "
                  "jacobi")
      ->check(CLI::IsMember({"amg", "ic", "jacobi"}))
      ->capture_default_str();
  app->add_option("--tolerance", c.tolerance, "CG relative residual")
      ->check(CLI::Range(1e-15, 1e-2))
      ->capture_default_str();
  app->add_flag("--no-dipoles", c.no_dipoles, "Only the l = 1 problem");
  app->add_flag("--no-uniform-field", c.no_uniform_field, "Only the dipoles");
  app->add_option("--json", c.json, "Write the report as JSON");
}

Status validate_apply_common(const ValidateCommon& c, fem::SphereValidationOptions& v) {
  v.eccentricities = c.eccentricities;
  v.dipole_directions = c.dipole_directions;
  v.electrodes = c.electrodes;
  v.solve.preconditioner = c.preconditioner == "jacobi" ? fem::Preconditioner::kJacobi
                           : c.preconditioner == "ic"   ? fem::Preconditioner::kIncompleteCholesky
                                                        : fem::Preconditioner::kAggregationAmg;
  v.solve.relative_tolerance = c.tolerance;
  if (c.no_dipoles && c.no_uniform_field) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "--no-dipoles and --no-uniform-field leave nothing to run");
  }
  return v.validate();
}

nlohmann::json validate_dipoles_json(const fem::DipoleStudy& d) {
  nlohmann::json list = nlohmann::json::array();
  nlohmann::json groups = nlohmann::json::array();
  for (const auto& g : d.groups) {
    for (std::size_t i = 0; i < g.rdm.size(); ++i) {
      list.push_back({{"eccentricity", g.eccentricity},
                      {"orientation", g.orientation},
                      {"position_mm", g.positions_mm[i]},
                      {"rdm", g.rdm[i]},
                      {"lnmag", g.lnmag[i]}});
    }
    groups.push_back({{"eccentricity", g.eccentricity},
                      {"orientation", g.orientation},
                      {"count", g.rdm.size()},
                      {"rdm_median", g.rdm_median},
                      {"rdm_max", g.rdm_max},
                      {"lnmag_median", g.lnmag_median},
                      {"lnmag_max", g.lnmag_max},
                      {"outside_source_shell", g.outside_source_shell}});
  }
  return {{"dipoles", list},
          {"dipole_groups", groups},
          {"dipole_nodes", d.nodes},
          {"dipole_elements", d.elements},
          {"electrodes", d.electrodes},
          {"max_electrode_offset_mm", d.max_electrode_offset_mm},
          {"dipole_max_iterations", d.max_iterations},
          {"dipole_setup_s", d.setup_s},
          {"dipole_solve_s", d.solve_s}};
}

void validate_add_l1_json(const fem::UniformFieldResult& u, nlohmann::json& j) {
  j["l1_variant"] = u.variant;
  j["l1_rel_l2"] = u.rel_l2;
  j["l1_energy"] = u.energy;
  j["l1_nodes"] = u.nodes;
  j["l1_elements"] = u.elements;
  j["l1_iterations"] = u.solve.iterations;
  j["l1_residual"] = u.solve.relative_residual;
  j["l1_assemble_s"] = u.assemble_s;
  j["l1_setup_s"] = u.solve.setup_s;
  j["l1_cg_s"] = u.solve.solve_s;
}

void validate_print_dipoles(const std::string& method, const fem::DipoleStudy& d) {
  for (const auto& g : d.groups) {
    std::printf("  %-19s %5.2f %-10s %8.4f %8.4f %9.4f %9.4f%s\n", method.c_str(), g.eccentricity,
                g.orientation.c_str(), g.rdm_median, g.rdm_max, g.lnmag_median, g.lnmag_max,
                g.outside_source_shell > 0
                    ? ("  (" + std::to_string(g.outside_source_shell) + " outside shell 1)").c_str()
                    : "");
  }
}

void validate_print_dipole_header() {
  std::printf("  %-19s %5s %-10s %8s %8s %9s %9s\n", "method", "ecc", "dipole", "RDM med",
              "RDM max", "lnMAG med", "lnMAG max");
}

// Least-squares slope of log(error) against log(voxel), the convergence order.
double validate_slope(const std::vector<double>& h, const std::vector<double>& e) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (!(e[i] > 0)) continue;
    const double x = std::log(h[i]), y = std::log(e[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
    ++n;
  }
  if (n < 2) return NAN;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

int run_validate_sphere(const ValidateSphereArgs& a, const ValidateCommon& c,
                        const GlobalOptions& global) {
  pipeline::SphereStudyOptions options;
  options.methods = a.methods;
  options.shells = a.shells;
  options.anisotropic_skull = a.anisotropic_skull;
  options.uniform_field = !c.no_uniform_field;
  options.dipoles = !c.no_dipoles;
  options.keep_meshes = !a.write_solutions.empty();
  options.validation.model = options.model();
  if (Status s = validate_apply_common(c, options.validation); !s) return report_error(s);
  for (double v : a.voxels) {
    options.voxel_mm = v;
    if (Status s = options.validate(); !s) return report_error(s);
  }
  if (!a.write_solutions.empty() && options.uniform_field == false) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument, "--write-solutions needs the l = 1 problem"));
  }
  if (!a.plot.empty() && std::filesystem::path(a.plot).extension() != ".png") {
    return report_error(Status::error(ErrorCode::kInvalidArgument, "--plot writes a .png file"));
  }
  std::vector<std::pair<std::string, std::string>> outputs = {{"--json", c.json},
                                                              {"--plot", a.plot}};
  if (Status s = check_outputs({}, outputs); !s) return report_error(s);
  if (!a.write_solutions.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.write_solutions, ec);
    if (ec || !std::filesystem::is_directory(a.write_solutions)) {
      return report_error(Status::error(
          ErrorCode::kIoError, "--write-solutions: cannot create directory " + a.write_solutions));
    }
  }

  nlohmann::json report;
  report["methods"] = nlohmann::json::array();
  // Per method, over the voxel sizes: (voxel, elements, l1 energy, l1 L2).
  std::map<std::string, std::vector<std::array<double, 4>>> convergence;
  std::vector<std::string> method_order;
  for (double voxel : a.voxels) {
    options.voxel_mm = voxel;
    auto log = [&global](const std::string& line) {
      if (!global.quiet) std::fprintf(stderr, "%s\n", line.c_str());
    };
    auto study = pipeline::run_sphere_study(options, log);
    if (!study) return report_error(study.status());
    const fem::ShellModel& m = study->model;
    std::printf("%d-shell sphere (radii", m.num_shells());
    for (double r : m.radii_mm) std::printf(" %.4g", r);
    std::printf(" mm; sigma_r/sigma_t");
    for (int k = 0; k < m.num_shells(); ++k) {
      std::printf(" %.4g/%.4g", m.sigma_radial[k], m.sigma_tangential[k]);
    }
    std::printf(" S/m), %.4g mm voxels, box %.4g mm, exterior %.4g S/m\n", voxel, study->box_mm,
                options.validation.sigma_exterior);
    std::printf("  %-19s %9s %9s %11s %11s %8s %8s\n", "method", "nodes", "elements", "l1 rel L2",
                "l1 energy", "mesh s", "solve s");
    for (const auto& r : study->methods) {
      std::printf("  %-19s %9lld %9lld %11.3e %11.3e %8.2f %8.2f\n", r.method.c_str(),
                  static_cast<long long>(r.nodes), static_cast<long long>(r.elements),
                  r.uniform_field ? r.uniform_field->rel_l2 : NAN,
                  r.uniform_field ? r.uniform_field->energy : NAN, r.mesh_s, r.solve_s);
    }
    if (options.dipoles) {
      validate_print_dipole_header();
      for (const auto& r : study->methods) validate_print_dipoles(r.method, *r.dipoles);
      if (!study->methods.empty()) {
        const auto& d = *study->methods.front().dipoles;
        std::printf(
            "  electrodes: %d boundary nodes nearest in direction, analytic on r = %.4g mm "
            "in each node's direction (max radial offset %.3g mm)\n",
            d.electrodes, m.radii_mm.back(), d.max_electrode_offset_mm);
      }
    }
    for (auto& r : study->methods) {
      nlohmann::json j = {{"method", r.method},     {"voxel_mm", voxel},  {"nodes", r.nodes},
                          {"elements", r.elements}, {"mesh_s", r.mesh_s}, {"solve_s", r.solve_s}};
      if (r.uniform_field) validate_add_l1_json(*r.uniform_field, j);
      if (r.dipoles) j.update(validate_dipoles_json(*r.dipoles));
      report["methods"].push_back(j);
      if (convergence.find(r.method) == convergence.end()) method_order.push_back(r.method);
      if (r.uniform_field) {
        convergence[r.method].push_back({voxel, static_cast<double>(r.elements),
                                         r.uniform_field->energy, r.uniform_field->rel_l2});
      }
      if (!a.write_solutions.empty() && r.embedded_mesh) {
        mesh::Mesh& out = *r.embedded_mesh;
        std::vector<double> u(
            r.uniform_field->potential.data(),
            r.uniform_field->potential.data() + r.uniform_field->potential.size());
        out.point_data.set(mesh::Attribute::float64("potential", 1, std::move(u)));
        std::string name = r.method;
        if (a.voxels.size() > 1) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "_%gmm", voxel);
          name += buf;
        }
        const std::string path =
            (std::filesystem::path(a.write_solutions) / (name + ".vtu")).string();
        if (Status s = io::write_mesh(out, path); !s) return report_error(s);
        out = mesh::Mesh();
      }
    }
  }
  if (a.voxels.size() > 1 && options.uniform_field) {
    std::printf(
        "convergence of the l = 1 errors against the voxel edge (slope of log error / log h)\n");
    std::printf("  %-19s %12s %12s\n", "method", "energy", "rel L2");
    report["convergence"] = nlohmann::json::array();
    for (const auto& method : method_order) {
      std::vector<double> h, en, l2;
      for (const auto& p : convergence[method]) {
        h.push_back(p[0]);
        en.push_back(p[2]);
        l2.push_back(p[3]);
      }
      const double se = validate_slope(h, en), sl = validate_slope(h, l2);
      std::printf("  %-19s %12.3f %12.3f\n", method.c_str(), se, sl);
      report["convergence"].push_back(
          {{"method", method}, {"voxel_mm", h}, {"energy_slope", se}, {"l2_slope", sl}});
    }
  }
  if (!a.plot.empty()) {
    io::LinePlot plot;
    plot.title = "l = 1 energy-norm error, " + std::to_string(options.shells) + "-shell sphere";
    plot.x_label = "elements";
    plot.y_label = "relative energy-norm error";
    for (const auto& method : method_order) {
      io::PlotSeries s;
      s.name = method;
      for (const auto& p : convergence[method]) {
        s.x.push_back(p[1]);
        s.y.push_back(p[2]);
      }
      if (!s.x.empty()) plot.series.push_back(std::move(s));
    }
    if (Status s = io::write_line_plot_png(plot, a.plot); !s) return report_error(s);
  }
  report["shells"] = options.shells;
  report["anisotropic_skull"] = options.anisotropic_skull;
  if (!c.json.empty()) {
    if (Status s = write_json(report, c.json); !s) return report_error(s);
  }
  return kExitOk;
}

int run_validate_mesh(const ValidateMeshArgs& a, const ValidateCommon& c) {
  fem::SphereValidationOptions v;
  v.model.radii_mm = a.radii;
  v.model.sigma_radial = a.sigma;
  v.model.sigma_tangential = a.sigma_tangential.empty() ? a.sigma : a.sigma_tangential;
  if (a.centre.size() != 3) {
    return report_error(Status::error(ErrorCode::kInvalidArgument, "--centre takes x,y,z in mm"));
  }
  v.model.centre_mm = {a.centre[0], a.centre[1], a.centre[2]};
  if (a.exterior_label < 0 || a.exterior_label > kMaxLabel) {
    return report_error(
        Status::error(ErrorCode::kInvalidArgument, "--exterior-label out of range"));
  }
  v.exterior_label = static_cast<Label>(a.exterior_label);
  v.sigma_exterior = a.sigma_exterior;
  if (Status s = validate_apply_common(c, v); !s) return report_error(s);
  if (Status s = check_outputs({{"mesh", a.mesh}}, {{"--json", c.json}}); !s) {
    return report_error(s);
  }
  auto mesh = io::read_mesh(a.mesh);
  if (!mesh) return report_error(mesh.status());
  for (Label l : mesh->labels) {
    if (l < 1 || (l > v.model.num_shells() && l != v.resolved_exterior_label())) {
      return report_error(
          Status::error(ErrorCode::kInvalidArgument,
                        a.mesh + ": label " + std::to_string(l) + " is neither a shell (1.." +
                            std::to_string(v.model.num_shells()) + ") nor the exterior (" +
                            std::to_string(v.resolved_exterior_label()) + ")"));
    }
  }
  nlohmann::json j = {
      {"method", a.mesh}, {"nodes", mesh->num_points()}, {"elements", mesh->num_cells()}};
  std::printf("%s: %lld nodes, %lld elements\n", a.mesh.c_str(),
              static_cast<long long>(mesh->num_points()),
              static_cast<long long>(mesh->num_cells()));
  if (!c.no_uniform_field) {
    auto u = fem::solve_uniform_field_problem(*mesh, v);
    if (!u) return report_error(u.status());
    std::printf("l = 1 (%s variant): rel L2 %.4e, energy %.4e, %d CG iterations, %.2f s\n",
                u->variant.c_str(), u->rel_l2, u->energy, u->solve.iterations,
                u->assemble_s + u->solve.setup_s + u->solve.solve_s);
    validate_add_l1_json(*u, j);
  }
  if (!c.no_dipoles) {
    auto d = fem::solve_dipole_problems(*mesh, v);
    if (!d) return report_error(d.status());
    validate_print_dipole_header();
    validate_print_dipoles(std::filesystem::path(a.mesh).filename().string(), *d);
    j.update(validate_dipoles_json(*d));
  }
  if (!c.json.empty()) {
    nlohmann::json report = {{"methods", nlohmann::json::array({j})}};
    if (Status s = write_json(report, c.json); !s) return report_error(s);
  }
  return kExitOk;
}

}  // namespace

Command add_validate_command(CLI::App& root, const GlobalOptions& global) {
  CLI::App* group = root.add_subcommand(
      "validate", "Judge meshes by FE solutions against analytic multi-layer sphere solutions");
  group->require_subcommand(1);

  auto common = std::make_shared<ValidateCommon>();
  auto sphere = std::make_shared<ValidateSphereArgs>();
  CLI::App* s = group->add_subcommand(
      "sphere",
      "Mesh the sphere phantom with each method; l = 1 and dipole errors, times, per method");
  s->add_option("--voxel", sphere->voxels, "Voxel edge(s) in mm; several: a convergence study")
      ->delimiter(',')
      ->capture_default_str();
  std::string methods_help =
      "Meshing methods (default: the isotropic ones but hex-smooth, which is slow):";
  for (const auto& m : pipeline::sphere_study_methods()) methods_help += " " + m;
  s->add_option("--methods", sphere->methods, methods_help)->delimiter(',');
  s->add_option("--shells", sphere->shells, "4 (brain/CSF/skull/scalp) or 3 (no CSF)")
      ->check(CLI::IsMember({3, 4}))
      ->capture_default_str();
  s->add_option("--anisotropic-skull", sphere->anisotropic_skull,
                "Skull tangential:radial conductivity ratio (volume constraint)")
      ->capture_default_str();
  s->add_option("--plot", sphere->plot, "PNG: l = 1 energy error against element count");
  s->add_option("--write-solutions", sphere->write_solutions,
                "Directory: <method>.vtu with the l = 1 FE solution as point data 'potential'");
  add_validate_common(s, *common);
  set_help_footer(s,
                  "voxmesh validate sphere --voxel 2 --methods hex,hex-shift --json r.json\n"
                  "  voxmesh validate sphere --voxel 4,2,1 --shells 3 --no-dipoles --plot c.png");

  auto mesh_args = std::make_shared<ValidateMeshArgs>();
  CLI::App* m = group->add_subcommand(
      "mesh", "The same measures on your own mesh of a sphere model (labels 1..N inside out)");
  m->add_option("mesh", mesh_args->mesh, "Volume mesh (.vtu .vtk .msh .inp .mesh .v)")->required();
  m->add_option("--sphere", mesh_args->radii, "Shell radii in mm, increasing")
      ->delimiter(',')
      ->required();
  m->add_option("--sigma", mesh_args->sigma, "Conductivity per shell, S/m (radial if anisotropic)")
      ->delimiter(',')
      ->required();
  m->add_option("--sigma-tangential", mesh_args->sigma_tangential,
                "Tangential conductivity per shell, S/m (default: --sigma)")
      ->delimiter(',');
  m->add_option("--centre", mesh_args->centre, "Sphere centre x,y,z in mm")
      ->delimiter(',')
      ->capture_default_str();
  m->add_option("--exterior-label", mesh_args->exterior_label,
                "Label of the exterior medium (default N + 1); with it: embedded l = 1 problem");
  m->add_option("--sigma-exterior", mesh_args->sigma_exterior, "Exterior conductivity, S/m")
      ->capture_default_str();
  add_validate_common(m, *common);
  set_help_footer(m,
                  "voxmesh validate mesh head.vtu --sphere 78,80,86,92 --sigma "
                  "0.33,1.79,0.01,0.43 --json r.json");

  return {group, [=, &global] {
            if (s->parsed()) return run_validate_sphere(*sphere, *common, global);
            if (m->parsed()) return run_validate_mesh(*mesh_args, *common);
            return static_cast<int>(kExitUsage);
          }};
}

}  // namespace voxmesh::cli
