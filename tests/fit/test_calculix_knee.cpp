// A whole knee through CalculiX, twice: the default right knee's template pre-meshes, and
// a knee fitted by fit_knee onto the synthetic knee (seed 1, 1 mm voxels); both coarse
// hexahedra. The mesh is written by write_mesh as .inp, unedited, and an analysis deck is
// appended by *INCLUDE:
//   materials   bones E = 10 GPa (10000 MPa), nu 0.3; cartilage and menisci E = 10 MPa,
//               nu 0.45 (linear elastic: a solvability check, not a tissue model);
//   sections    *SOLID SECTION per ELSET (the writer's one ELSET per label);
//   interfaces  *TIE everywhere (ties: no contact iterations, robust for a test):
//                 each cartilage's BONE_INTERFACE to its bone's CARTILAGE_INTERFACE
//                 (separate bodies, nodes not shared), and each meniscus' FEMORAL
//                 surface to the femoral cartilage's ARTICULAR surface and its TIBIAL
//                 surface to its tibial cartilage's ARTICULAR surface. The templates
//                 leave gaps of 1 to 4 mm at the menisci (measured: node to surface),
//                 so the meniscus ties take POSITION TOLERANCE 4.5 mm and ADJUST=NO
//                 (slave nodes are not moved across the gap, which would distort the
//                 thin elements); a tied gap is a rigid link, fine for this check.
//               The femoral and tibial cartilages do not touch (>= 3.7 mm apart): the
//               femur's load reaches the tibia through the menisci.
//   supports    the tibia's distal nodes (within 1 mm of its lowest z, the shaft cut)
//               fixed in x, y, z;
//   load        axial compression: the femur's proximal nodes (within 1 mm of its
//               highest z) moved 0.5 mm along -z (distal: the femur is superior) and held
//               in x and y, a fixture that guides the shaft. A prescribed travel, not a
//               force: the synthetic knee's lateral meniscus lies >= 4.1 mm below the
//               femoral cartilage (measured in the label image), so under a force the
//               femur tilts onto its medial side and the test would judge the phantom's
//               pose, not the mesh;
//   output      *STATIC step, the reaction totals of both node sets, U of every node.
// Checks: ccx exits 0 without "*ERROR"; every displacement is finite and none exceeds
// twice the travel (no part hangs loose); the fixture's reaction is a compression of more
// than 10 N that the tibia's supports balance (the load crosses every interface from
// femur to tibia); and each cartilage has at least 3/4 of its BONE_INTERFACE nodes tied
// to its bone (a fitted bone keeps the template's tags while its cartilage is fitted
// separately, so this is what a fit could break).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "util/process.h"
#include "voxmesh/fit/fit_knee.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/templates/knee_phantom.h"
#include "voxmesh/templates/premesh.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::fit {
namespace {

using testutil::read_file;
using testutil::TempDir;
using testutil::write_file;

constexpr double kCalculixKneeSizeMm = 3.0;

// The knee the test solves. Labels and names as the knee files give them (femur 5 named
// distal_femur, tibia 6 proximal_tibia, ...), face sets NAME_SURFACE per surface_tags.h.
Result<mesh::Mesh> calculix_knee_mesh() {
  auto templates = templates::read_templates(std::string(VOXMESH_TEST_DATA) +
                                             "/../../templates/default_right_knee.json");
  if (!templates) return templates.status();
  templates::TemplateMeshOptions options;
  options.size_mm = kCalculixKneeSizeMm;
  options.analytic_grid_mm = 1.0;  // only the report's volume check: coarse is enough here
  auto knee = templates::mesh_templates(*templates, options);
  if (!knee) return knee.status();
  return std::move(knee->mesh);
}

// Nodes of label `label`'s cells whose z is within `band` mm of that label's lowest
// (`top` false) or highest (`top` true) z.
std::vector<Index> calculix_end_nodes(const mesh::Mesh& m, Label label, bool top, double band) {
  std::vector<char> in(static_cast<std::size_t>(m.num_points()), 0);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    if (m.labels[c] != label) continue;
    for (int j = 0; j < m.cell_size(c); ++j) {
      const Index p = m.cell_nodes(c)[j];
      in[p] = 1;
      lo = std::min(lo, m.point(p)[2]);
      hi = std::max(hi, m.point(p)[2]);
    }
  }
  std::vector<Index> out;
  for (Index p = 0; p < m.num_points(); ++p) {
    const double z = m.point(p)[2];
    if (in[p] && (top ? z >= hi - band : z <= lo + band)) out.push_back(p);
  }
  return out;
}

Label calculix_label(const mesh::Mesh& m, const std::string& name) {
  for (const auto& [label, n] : m.label_names) {
    if (n == name) return label;
  }
  return 0;
}

// The "displacements (vx,vy,vz) for set ALL_NODES" block of a ccx .dat file: node id ->
// (ux, uy, uz). Values that do not parse as finite numbers are kept as NaN.
std::map<long, std::array<double, 3>> calculix_displacements(const std::string& dat) {
  std::map<long, std::array<double, 3>> u;
  const auto at = dat.find("displacements (vx,vy,vz) for set ALL_NODES");
  if (at == std::string::npos) return u;
  std::istringstream in(dat.substr(dat.find('\n', at) + 1));
  std::string line;
  bool started = false;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      if (started) break;
      continue;
    }
    started = true;
    std::istringstream fields(line);
    long id = 0;
    std::string v[3];
    if (!(fields >> id >> v[0] >> v[1] >> v[2])) break;
    std::array<double, 3> x;
    for (int d = 0; d < 3; ++d) {
      char* end = nullptr;
      x[d] = std::strtod(v[d].c_str(), &end);
      if (*end != 0 || !std::isfinite(x[d])) x[d] = std::numeric_limits<double>::quiet_NaN();
    }
    u[id] = x;
  }
  return u;
}

// The "total force (fx,fy,fz) for set NAME" line of a ccx .dat file (NODE PRINT,
// TOTALS=ONLY); NaNs when it is missing.
std::array<double, 3> calculix_total_force(const std::string& dat, const std::string& set) {
  std::array<double, 3> f;
  f.fill(std::numeric_limits<double>::quiet_NaN());
  const auto at = dat.find("total force (fx,fy,fz) for set " + set + " ");
  if (at == std::string::npos) return f;
  std::istringstream in(dat.substr(dat.find('\n', at) + 1));
  in >> f[0] >> f[1] >> f[2];
  return f;
}

// The node ids (1-based, as in the file) of each *NSET block of an .inp the writer made.
std::map<std::string, std::vector<long>> inp_node_sets(const std::string& inp) {
  std::map<std::string, std::vector<long>> sets;
  std::istringstream in(inp);
  std::string line;
  std::vector<long>* current = nullptr;
  const std::string key = "*NSET, NSET=";
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '*') {
      current = line.compare(0, key.size(), key) == 0 ? &sets[line.substr(key.size())] : nullptr;
      continue;
    }
    if (current == nullptr) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ids(line);
    for (long id = 0; ids >> id;) current->push_back(id);
  }
  return sets;
}

// Slave nodes ccx could not tie ("*WARNING in gentiedmpc: no tied MPC generated for node N").
std::vector<long> calculix_untied_nodes(const std::string& out) {
  std::vector<long> nodes;
  const std::string key = "generated for node";
  for (auto at = out.find(key); at != std::string::npos; at = out.find(key, at + 1)) {
    nodes.push_back(std::strtol(out.c_str() + at + key.size(), nullptr, 10));
  }
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

// A knee fitted onto the synthetic knee (seed 1, 1 mm voxels) by fit_knee: the same deck
// must solve on the fitted mesh, its sets and names coming from the fit unedited.
Result<mesh::Mesh> calculix_fitted_knee_mesh() {
  const std::string dir = std::string(VOXMESH_TEST_DATA) + "/../../templates";
  auto knee = templates::read_templates(dir + "/default_right_knee.json");
  if (!knee) return knee.status();
  templates::KneePhantomOptions po;
  po.templates = dir;
  po.seed = 1;
  po.voxel_mm = 1.0;
  auto phantom = templates::make_knee_phantom(po);
  if (!phantom) return phantom.status();
  KneeFitOptions options;
  options.structure.mesh.size_mm = kCalculixKneeSizeMm;
  options.structure.mesh.analytic_grid_mm = 1.0;
  auto fitted = fit_knee(*knee, phantom->image, default_knee_map(), options);
  if (!fitted) return fitted.status();
  return std::move(fitted->mesh);
}

void run_calculix_knee(Result<mesh::Mesh> knee, double mesh_seconds);

TEST(CalculixKnee, TiedTemplateKneeCarriesAnAxialCompression) {
  if (!testutil::program_available("ccx")) GTEST_SKIP() << "ccx (calculix-ccx) not installed";
  const auto mesh_start = std::chrono::steady_clock::now();
  auto knee = calculix_knee_mesh();
  run_calculix_knee(
      std::move(knee),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - mesh_start).count());
}

TEST(CalculixKnee, TiedFittedKneeCarriesAnAxialCompression) {
  if (!testutil::program_available("ccx")) GTEST_SKIP() << "ccx (calculix-ccx) not installed";
  const auto mesh_start = std::chrono::steady_clock::now();
  auto knee = calculix_fitted_knee_mesh();
  run_calculix_knee(
      std::move(knee),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - mesh_start).count());
}

void run_calculix_knee(Result<mesh::Mesh> knee, double mesh_seconds) {
  ASSERT_TRUE(knee.is_ok()) << knee.status().message();
  mesh::Mesh m = std::move(*knee);
  const Label femur = calculix_label(m, "distal_femur");
  const Label tibia = calculix_label(m, "proximal_tibia");
  ASSERT_TRUE(femur != 0 && tibia != 0);
  const std::vector<Index> loaded = calculix_end_nodes(m, femur, /*top=*/true, 1.0);
  const std::vector<Index> fixed = calculix_end_nodes(m, tibia, /*top=*/false, 1.0);
  ASSERT_GE(loaded.size(), 10u);
  ASSERT_GE(fixed.size(), 10u);
  std::vector<Index> all(static_cast<std::size_t>(m.num_points()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
  m.node_sets.push_back({"FEMUR_PROXIMAL", loaded});
  m.node_sets.push_back({"TIBIA_DISTAL", fixed});
  m.node_sets.push_back({"ALL_NODES", all});

  TempDir t;
  ASSERT_TRUE(io::write_mesh(m, t.file("knee.inp")).is_ok());
  const std::string inp = read_file(t.file("knee.inp"));
  // The names the deck uses, as the writer spells them.
  for (const char* name :
       {"ELSET=DISTAL_FEMUR", "ELSET=PROXIMAL_TIBIA", "ELSET=FEMORAL_CARTILAGE",
        "ELSET=MEDIAL_TIBIAL_CARTILAGE", "ELSET=LATERAL_TIBIAL_CARTILAGE", "ELSET=MEDIAL_MENISCUS",
        "ELSET=LATERAL_MENISCUS", "NAME=FEMORAL_CARTILAGE_BONE_INTERFACE",
        "NAME=DISTAL_FEMUR_CARTILAGE_INTERFACE", "NAME=PROXIMAL_TIBIA_CARTILAGE_INTERFACE",
        "NAME=MEDIAL_MENISCUS_FEMORAL", "NAME=LATERAL_MENISCUS_TIBIAL"}) {
    EXPECT_NE(inp.find(name), std::string::npos) << name;
  }

  std::string deck = "*INCLUDE, INPUT=knee.inp\n";
  deck += "*MATERIAL, NAME=BONE\n*ELASTIC\n10000., 0.3\n";
  deck += "*MATERIAL, NAME=SOFT\n*ELASTIC\n10., 0.45\n";
  for (const char* bone : {"DISTAL_FEMUR", "PROXIMAL_TIBIA"}) {
    deck += std::string("*SOLID SECTION, ELSET=") + bone + ", MATERIAL=BONE\n";
  }
  for (const char* soft : {"FEMORAL_CARTILAGE", "MEDIAL_TIBIAL_CARTILAGE",
                           "LATERAL_TIBIAL_CARTILAGE", "MEDIAL_MENISCUS", "LATERAL_MENISCUS"}) {
    deck += std::string("*SOLID SECTION, ELSET=") + soft + ", MATERIAL=SOFT\n";
  }
  struct Tie {
    const char* slave;
    const char* master;
    double tolerance;
  };
  const Tie ties[] = {
      {"FEMORAL_CARTILAGE_BONE_INTERFACE", "DISTAL_FEMUR_CARTILAGE_INTERFACE", 2.0},
      {"MEDIAL_TIBIAL_CARTILAGE_BONE_INTERFACE", "PROXIMAL_TIBIA_CARTILAGE_INTERFACE", 2.0},
      {"LATERAL_TIBIAL_CARTILAGE_BONE_INTERFACE", "PROXIMAL_TIBIA_CARTILAGE_INTERFACE", 2.0},
      {"MEDIAL_MENISCUS_FEMORAL", "FEMORAL_CARTILAGE_ARTICULAR", 4.5},
      {"LATERAL_MENISCUS_FEMORAL", "FEMORAL_CARTILAGE_ARTICULAR", 4.5},
      {"MEDIAL_MENISCUS_TIBIAL", "MEDIAL_TIBIAL_CARTILAGE_ARTICULAR", 4.5},
      {"LATERAL_MENISCUS_TIBIAL", "LATERAL_TIBIAL_CARTILAGE_ARTICULAR", 4.5}};
  int n = 0;
  for (const Tie& tie : ties) {
    char line[256];
    std::snprintf(line, sizeof line, "*TIE, NAME=T%d, POSITION TOLERANCE=%g, ADJUST=NO\n%s, %s\n",
                  ++n, tie.tolerance, tie.slave, tie.master);
    deck += line;
  }
  deck += "*BOUNDARY\nTIBIA_DISTAL, 1, 3\n";
  const double travel = 0.5;  // mm along -z
  char load[160];
  std::snprintf(load, sizeof load,
                "*BOUNDARY\nFEMUR_PROXIMAL, 1, 2, 0.\nFEMUR_PROXIMAL, 3, 3, %g\n", -travel);
  deck += std::string("*STEP\n*STATIC\n") + load +
          "*NODE PRINT, NSET=FEMUR_PROXIMAL, TOTALS=ONLY\nRF\n"
          "*NODE PRINT, NSET=TIBIA_DISTAL, TOTALS=ONLY\nRF\n"
          "*NODE PRINT, NSET=ALL_NODES\nU\n*NODE FILE\nU\n*END STEP\n";
  write_file(t.file("job.inp"), deck);

  const auto start = std::chrono::steady_clock::now();
  const auto r = testutil::run_process(
      {"sh", "-c", "cd '" + t.path() + "' && OMP_NUM_THREADS=1 ccx -i job"}, 600);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("*ERROR"), std::string::npos) << r.out;

  const std::string dat = read_file(t.file("job.dat"));
  const auto u = calculix_displacements(dat);
  ASSERT_EQ(static_cast<std::int64_t>(u.size()), m.num_points());
  double max_u = 0;
  for (const auto& [id, x] : u) {
    for (double v : x) ASSERT_TRUE(std::isfinite(v)) << "node " << id;
    max_u = std::max(max_u, std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]));
  }
  for (Index p : loaded) EXPECT_NEAR(u.at(p + 1)[2], -travel, 1e-9);
  double fixed_max = 0;
  for (Index p : fixed) {
    const auto& x = u.at(p + 1);
    fixed_max = std::max({fixed_max, std::abs(x[0]), std::abs(x[1]), std::abs(x[2])});
  }
  EXPECT_EQ(fixed_max, 0.0);
  EXPECT_LT(max_u, 2 * travel) << "a part is (nearly) unconstrained";

  // The fixture pushes the femur down (its reaction points along -z); the tibia's supports
  // take all of it (there is no other support).
  const auto femur_force = calculix_total_force(dat, "FEMUR_PROXIMAL");
  const auto tibia_force = calculix_total_force(dat, "TIBIA_DISTAL");
  ASSERT_TRUE(std::isfinite(femur_force[2]) && std::isfinite(tibia_force[2]))
      << dat.substr(0, 2000);
  EXPECT_LT(femur_force[2], -10.0) << "the compression did not reach the tibia";
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(femur_force[d] + tibia_force[d], 0.0, 1e-6 * std::abs(femur_force[2])) << d;
  }

  // Tied fraction of each tie's slave nodes.
  const auto sets = inp_node_sets(inp);
  const std::vector<long> untied = calculix_untied_nodes(r.out);
  std::string tied_report;
  for (const Tie& tie : ties) {
    const auto it = sets.find(tie.slave);
    ASSERT_NE(it, sets.end()) << tie.slave;
    std::size_t loose = 0;
    for (long id : it->second) loose += std::binary_search(untied.begin(), untied.end(), id);
    const double tied = 1.0 - static_cast<double>(loose) / static_cast<double>(it->second.size());
    char line[160];
    std::snprintf(line, sizeof line, " %s %.2f", tie.slave, tied);
    tied_report += line;
    if (std::string(tie.slave).find("_BONE_INTERFACE") != std::string::npos) {
      EXPECT_GE(tied, 0.75) << tie.slave << " is not on its bone's CARTILAGE_INTERFACE";
    }
  }
  std::printf(
      "calculix knee: %lld nodes, %lld elements, meshed in %.1f s, ccx %.1f s, travel %.2f mm, "
      "reaction %.4g N, max |u| %.4g mm; tied fraction:%s\n",
      static_cast<long long>(m.num_points()), static_cast<long long>(m.num_cells()), mesh_seconds,
      seconds, travel, -femur_force[2], max_u, tied_report.c_str());
}

}  // namespace
}  // namespace voxmesh::fit
