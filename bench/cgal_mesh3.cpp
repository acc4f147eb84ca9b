// voxmesh_cgal_mesh3: CGAL Mesh_3 on a label image, written as a voxmesh Mesh, so the
// comparison with `voxmesh mesh ... --element tet --boundary marching` runs on the same
// reader, the same writers and the same checkers (`voxmesh check`, `voxmesh quality`).
// Built only with -DVOXMESH_BUILD_CGAL_BENCH=ON (needs libcgal-dev, CGAL 5.5).
//
// What it does:
//  1. Reads the image with voxmesh::io::read_label_image (every format voxmesh reads).
//  2. Copies the labels into a CGAL::Image_3 (unsigned char when every label is <= 255,
//     else unsigned short), padded with one voxel of background on every side so a label
//     touching the image border still gets a closed surface half a voxel out, at the voxel
//     faces, as voxmesh's meshes have it (CGAL's labelled interpolation treats everything
//     beyond the outermost voxel centres as outside).
//  3. Frame. CGAL samples voxel (i, j, k) of an Image_3 at t + (i vx, j vy, k vz): voxel
//     CENTRES, the same convention as ImageGeometry (image/geometry.h). CGAL has no image
//     direction (it ignores rotation), and keeps the translation t as a float. So the image
//     is given voxel sizes vx, vy, vz = spacing and translation t = 0, CGAL meshes in
//     q = diag(spacing) * padded index, and every output point is mapped here, in double, to
//         p = origin + D * (q - spacing)       (LPS mm; "- spacing" undoes the padding)
//     which is index_to_physical of the unpadded continuous index, i.e. origin + index *
//     spacing for an axis-aligned image. When D is not the identity the program says so:
//     CGAL meshed the unrotated image and the direction was applied to the points here.
//  4. Labeled_mesh_domain_3::create_labeled_image_mesh_domain, then make_mesh_3 without its
//     optimisers, then (each timed on its own, in make_mesh_3's order) lloyd_optimize_mesh_3
//     (--lloyd only), perturb_mesh_3 and exude_mesh_3 (both by default; --no-optimise skips
//     them). Sequential (CGAL::Sequential_tag), one core. Random choices come from a
//     CGAL::Random seeded with --seed.
//  5. Converts the tets of the complex into a voxmesh::mesh::Mesh: points (only vertices
//     used by a tet of the complex, numbered in first-use order), tets with the subdomain
//     index (the image label) as label, each oriented to a positive volume in physical
//     space (nodes 1 and 2 swapped where needed: mirrored directions included).
//  6. Writes it with voxmesh::io::write_mesh (any format by extension: .vtu, .msh, ...).
//
// Usage: voxmesh_cgal_mesh3 IMAGE OUT [options]
//   --facet-angle DEG             lower bound on surface triangle angles (30)
//   --facet-size MM               upper bound on surface Delaunay ball radii (3 x h)
//   --facet-distance MM           upper bound on the distance between a surface triangle's
//                                 circumcentre and its Delaunay ball centre (0.5 x h)
//   --cell-radius-edge-ratio R    upper bound on circumradius / shortest edge (3)
//   --cell-size MM                upper bound on tet circumradii (3 x h)
//   --relative-error-bound E      accuracy of the domain's surface point search, relative
//                                 to the bounding box diagonal (1e-3, CGAL's default)
//   --weights-sigma MM            smooth the interfaces: CGAL::Mesh_3::generate_label_weights
//                                 (ITK Gaussian of each label's indicator, sigma in mm) passed
//                                 to the domain as `weights` (0: none, the plain labelled
//                                 image, whose interfaces are the voxel staircase smoothed
//                                 by trilinear interpolation only). CGAL 5.5.1 runs one
//                                 itk::RecursiveGaussianImageFilter in its default
//                                 direction, so it smooths along x only, as read in its header
//   --no-optimise                 skip perturb and exude
//   --lloyd                       run Lloyd smoothing before perturb and exude
//   --time-limit S                time limit of each optimiser in seconds (0: none)
//   --sliver-bound DEG            perturb and exude stop once the smallest dihedral angle
//                                 exceeds DEG (0: run while they improve; CGAL's default)
//   --seed N                      seed of the CGAL::Random the domain uses (0)
//   --json FILE                   also write the summary as a JSON object to FILE
// h is the smallest voxel edge of the image (mm); the --json report gives the criteria used, in
// mm.
//
// Prints one summary line: tets, points, seconds per phase (read, domain, meshing, lloyd,
// perturb, exude, conversion, write), tets/s (tets over domain + meshing + optimisers),
// min/max dihedral angle (voxmesh::quality::tet_dihedral_range), tets below 10 degrees,
// and per label the mesh volume against the voxel volume (count x voxel volume).
// Exit 0; 2 for usage errors (unknown option, bad number, bad output extension); 1 when
// reading, meshing (CGAL exception, empty mesh) or writing fails. Each error is one line.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_3/generate_label_weights.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Random.h>
#include <CGAL/exude_mesh_3.h>
#include <CGAL/lloyd_optimize_mesh_3.h>
#include <CGAL/make_mesh_3.h>
#include <CGAL/perturb_mesh_3.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "voxmesh/core/timer.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/quality/metrics.h"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<Kernel>;
using Triangulation = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;

constexpr const char* kProgram = "voxmesh_cgal_mesh3";
constexpr double kSliverDeg = 10.0;  // the "tets below" threshold of the summary

// Criteria and switches; the size criteria are NaN until set, then filled from the voxel
// edge (resolve()).
struct Options {
  std::string image_path;
  std::string out_path;
  std::string json_path;
  double facet_angle_deg = 30;
  double facet_size_mm = std::nan("");      // default 3 x h
  double facet_distance_mm = std::nan("");  // default 0.5 x h
  double cell_radius_edge_ratio = 3;
  double cell_size_mm = std::nan("");  // default 3 x h
  double relative_error_bound = 1e-3;
  double weights_sigma_mm = 0;
  bool optimise = true;
  bool lloyd = false;
  double time_limit_s = 0;
  double sliver_bound_deg = 0;
  std::uint64_t seed = 0;

  void resolve(double h) {
    if (std::isnan(facet_size_mm)) facet_size_mm = 3 * h;
    if (std::isnan(facet_distance_mm)) facet_distance_mm = 0.5 * h;
    if (std::isnan(cell_size_mm)) cell_size_mm = 3 * h;
  }
};

// One line: the reason, then where the options are described.
int usage(const std::string& why) {
  std::fprintf(stderr, "%s: %s (usage: %s IMAGE OUT [options], see bench/cgal_mesh3.cpp)\n",
               kProgram, why.c_str(), kProgram);
  return 2;
}

int fail(const std::string& why) {
  std::fprintf(stderr, "%s: error: %s\n", kProgram, why.c_str());
  return 1;
}

bool parse_double(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(out);
}

// Returns an empty string when the options parsed, else the reason.
std::string parse(int argc, char** argv, Options& o) {
  // Options that take a number, and where it goes.
  const std::map<std::string, double*> numbers = {
      {"--facet-angle", &o.facet_angle_deg},
      {"--facet-size", &o.facet_size_mm},
      {"--facet-distance", &o.facet_distance_mm},
      {"--cell-radius-edge-ratio", &o.cell_radius_edge_ratio},
      {"--cell-size", &o.cell_size_mm},
      {"--relative-error-bound", &o.relative_error_bound},
      {"--weights-sigma", &o.weights_sigma_mm},
      {"--time-limit", &o.time_limit_s},
      {"--sliver-bound", &o.sliver_bound_deg}};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--no-optimise") {
      o.optimise = false;
    } else if (a == "--lloyd") {
      o.lloyd = true;
    } else if (a == "--json" || a == "--seed" || numbers.count(a)) {
      if (!has_value) return "missing value after " + a;
      const char* v = argv[++i];
      double x = 0;
      if (a == "--json") {
        o.json_path = v;
      } else if (!parse_double(v, x)) {
        return "not a number: " + a + " " + v;
      } else if (a == "--seed") {
        if (x < 0 || x > 4294967295.0 || x != std::floor(x))
          return "--seed needs an integer in [0, 2^32)";
        o.seed = static_cast<std::uint64_t>(x);
      } else {
        *numbers.at(a) = x;
      }
    } else if (!a.empty() && a[0] == '-') {
      return "unknown option " + a;
    } else if (o.image_path.empty()) {
      o.image_path = a;
    } else if (o.out_path.empty()) {
      o.out_path = a;
    } else {
      return "more than two file names";
    }
  }
  if (o.image_path.empty() || o.out_path.empty()) return "IMAGE and OUT are required";
  if (!(o.facet_angle_deg > 0 && o.facet_angle_deg <= 30))
    return "--facet-angle must be in (0, 30] degrees (CGAL terminates only up to 30)";
  for (const auto& [name, value] : {std::pair<const char*, double>{"--facet-size", o.facet_size_mm},
                                    {"--facet-distance", o.facet_distance_mm},
                                    {"--cell-size", o.cell_size_mm}}) {
    if (!std::isnan(value) && !(value > 0)) return std::string(name) + " must be > 0 mm";
  }
  if (!(o.cell_radius_edge_ratio >= 2))
    return "--cell-radius-edge-ratio must be >= 2 (CGAL terminates only from 2)";
  if (!(o.relative_error_bound > 0 && o.relative_error_bound < 1))
    return "--relative-error-bound must be in (0, 1)";
  if (o.weights_sigma_mm < 0) return "--weights-sigma must be >= 0 mm";
  if (o.time_limit_s < 0) return "--time-limit must be >= 0 s";
  if (!(o.sliver_bound_deg >= 0 && o.sliver_bound_deg < 90))
    return "--sliver-bound must be in [0, 90) degrees";
  return "";
}

// The labels padded with one background voxel on each side, as a CGAL image of word type
// T (x fastest, as both voxmesh and CGAL store voxels).
template <class T>
CGAL::Image_3 make_cgal_image(const voxmesh::image::LabelImage& image) {
  const auto& size = image.size();
  const std::size_t nx = size[0] + 2, ny = size[1] + 2, nz = size[2] + 2;
  const Eigen::Vector3d& s = image.geometry().spacing();
  _image* im = _createImage(nx, ny, nz, 1, s[0], s[1], s[2], sizeof(T), WK_FIXED, SGN_UNSIGNED);
  if (im == nullptr || im->data == nullptr) return CGAL::Image_3();
  T* data = static_cast<T*>(im->data);
  std::fill(data, data + nx * ny * nz, T(0));
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i)
        data[(i + 1) + nx * ((j + 1) + ny * (k + 1))] = static_cast<T>(image.at(i, j, k));
  return CGAL::Image_3(im);  // owns im and its data
}

struct Converted {
  voxmesh::mesh::Mesh mesh;
  std::int64_t flipped = 0;  // tets whose node order was reversed to a positive volume
};

// The complex's tets as a voxmesh Mesh in physical LPS mm (see 3. and 5. above).
voxmesh::Result<Converted> convert(const C3t3& c3t3, const voxmesh::image::ImageGeometry& g) {
  using voxmesh::ErrorCode;
  using voxmesh::Index;
  using voxmesh::Status;
  const Triangulation& tr = c3t3.triangulation();
  const auto bare_point = tr.geom_traits().construct_point_3_object();
  const Eigen::Matrix3d& direction = g.direction();
  const Eigen::Vector3d& origin = g.origin();
  const Eigen::Vector3d& spacing = g.spacing();

  Converted out;
  voxmesh::mesh::Mesh& mesh = out.mesh;
  mesh.set_uniform(voxmesh::mesh::CellType::kTetrahedron);
  const std::int64_t num_tets = static_cast<std::int64_t>(c3t3.number_of_cells_in_complex());
  auto checked_tets = voxmesh::checked_index(num_tets, "CGAL tets");
  if (!checked_tets) return checked_tets.status();
  mesh.connectivity.reserve(4 * num_tets);
  mesh.labels.reserve(num_tets);

  std::unordered_map<Triangulation::Vertex_handle, Index> ids;
  ids.reserve(tr.number_of_vertices());
  auto id_of = [&](Triangulation::Vertex_handle v) -> Index {
    auto [it, inserted] = ids.emplace(v, static_cast<Index>(ids.size()));
    if (inserted) {
      const auto p = bare_point(v->point());
      const Eigen::Vector3d q(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                              CGAL::to_double(p.z()));
      const Eigen::Vector3d x = origin + direction * (q - spacing);
      mesh.points.insert(mesh.points.end(), {x[0], x[1], x[2]});
    }
    return it->second;
  };

  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c) {
    const int subdomain = c3t3.subdomain_index(c);
    if (subdomain <= 0 || subdomain > voxmesh::kMaxLabel) {
      return Status::error(
          ErrorCode::kInternal,
          "CGAL subdomain index " + std::to_string(subdomain) + " is not a label in [1, 65535]");
    }
    Index nodes[4];
    for (int i = 0; i < 4; ++i) nodes[i] = id_of(c->vertex(i));
    const double* p[4];
    for (int i = 0; i < 4; ++i) p[i] = mesh.point(nodes[i]);
    auto pt = [](const double* x) { return voxmesh::quality::Point{x[0], x[1], x[2]}; };
    if (voxmesh::quality::tet_volume(pt(p[0]), pt(p[1]), pt(p[2]), pt(p[3])) < 0) {
      std::swap(nodes[1], nodes[2]);
      ++out.flipped;
    }
    mesh.add_cell(voxmesh::mesh::CellType::kTetrahedron, nodes,
                  static_cast<voxmesh::Label>(subdomain));
  }
  if (mesh.num_cells() == 0) {
    return Status::error(ErrorCode::kQualityFailure,
                         "CGAL produced no tetrahedra (criteria too coarse for the labels?)");
  }
  return out;
}

struct Quality {
  double min_deg = 180;
  double max_deg = 0;
  std::int64_t below = 0;  // tets with a dihedral angle < kSliverDeg
  std::map<voxmesh::Label, double> volume_mm3;
};

Quality measure(const voxmesh::mesh::Mesh& mesh) {
  Quality q;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    const voxmesh::Index* n = mesh.cell_nodes(c);
    voxmesh::quality::Point p[4];
    for (int i = 0; i < 4; ++i) {
      const double* x = mesh.point(n[i]);
      p[i] = {x[0], x[1], x[2]};
    }
    const auto range = voxmesh::quality::tet_dihedral_range(p[0], p[1], p[2], p[3]);
    q.min_deg = std::min(q.min_deg, range.min_deg);
    q.max_deg = std::max(q.max_deg, range.max_deg);
    if (range.min_deg < kSliverDeg) ++q.below;
    q.volume_mm3[mesh.labels[c]] += voxmesh::quality::tet_volume(p[0], p[1], p[2], p[3]);
  }
  return q;
}

bool is_identity(const Eigen::Matrix3d& d) {
  return (d - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace voxmesh;
  namespace params = CGAL::parameters;
  Options o;
  if (std::string why = parse(argc, argv, o); !why.empty()) return usage(why);
  if (auto s = io::check_mesh_output_path(o.out_path, 3); !s) return usage(s.message());

  PhaseTimer timer;
  auto read = io::read_label_image(o.image_path);
  if (!read) return fail(read.status().message());
  const image::LabelImage& image = *read;
  const image::ImageGeometry& g = image.geometry();
  timer.lap("read");

  o.resolve(g.spacing().minCoeff());
  const bool rotated = !is_identity(g.direction());
  if (rotated) {
    std::fprintf(stderr,
                 "%s: note: the image direction is not the identity; CGAL ignores rotation, so "
                 "it meshed the unrotated image and the direction was applied to the output "
                 "points here\n",
                 kProgram);
  }
  const auto counts = image::label_counts(image);
  Label max_label = 0;
  for (const auto& [label, count] : counts)
    if (count > 0) max_label = std::max(max_label, label);
  if (max_label == kBackground) return fail("the image has no labelled voxel");

  try {
    CGAL::Image_3 cgal_image = max_label <= 255 ? make_cgal_image<unsigned char>(image)
                                                : make_cgal_image<unsigned short>(image);
    if (!cgal_image.is_valid()) return fail("could not allocate the CGAL image");
    CGAL::Random rng(static_cast<unsigned int>(o.seed));
    // The domain keeps references to both images: they live until the end of this block.
    CGAL::Image_3 weights;
    if (o.weights_sigma_mm > 0) {
      weights =
          CGAL::Mesh_3::generate_label_weights(cgal_image, static_cast<float>(o.weights_sigma_mm));
      if (!weights.is_valid()) return fail("CGAL could not make the label weights");
    }
    Domain domain =
        weights.is_valid()
            ? Domain::create_labeled_image_mesh_domain(
                  cgal_image, params::weights = weights,
                  params::relative_error_bound = o.relative_error_bound, params::p_rng = &rng)
            : Domain::create_labeled_image_mesh_domain(
                  cgal_image, params::relative_error_bound = o.relative_error_bound,
                  params::p_rng = &rng);
    timer.lap("domain");

    Criteria criteria(params::facet_angle = o.facet_angle_deg, params::facet_size = o.facet_size_mm,
                      params::facet_distance = o.facet_distance_mm,
                      params::cell_radius_edge_ratio = o.cell_radius_edge_ratio,
                      params::cell_size = o.cell_size_mm);
    C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude());
    timer.lap("meshing");
    if (o.lloyd) CGAL::lloyd_optimize_mesh_3(c3t3, domain, params::time_limit = o.time_limit_s);
    timer.lap("lloyd");
    if (o.optimise) {
      CGAL::perturb_mesh_3(c3t3, domain, params::time_limit = o.time_limit_s,
                           params::sliver_bound = o.sliver_bound_deg);
    }
    timer.lap("perturb");
    if (o.optimise) {
      CGAL::exude_mesh_3(c3t3, params::time_limit = o.time_limit_s,
                         params::sliver_bound = o.sliver_bound_deg);
    }
    timer.lap("exude");

    auto converted = convert(c3t3, g);
    if (!converted) return fail(converted.status().message());
    c3t3.clear();  // the memory goes back before the writer needs its own
    const mesh::Mesh& mesh = converted->mesh;
    timer.lap("conversion");

    if (auto s = io::write_mesh(mesh, o.out_path); !s) return fail(s.message());
    timer.lap("write");

    const Quality q = measure(mesh);
    std::map<std::string, double> seconds;
    for (const auto& [name, s] : timer.phases()) seconds[name] = s;
    const double cgal_s = seconds["domain"] + seconds["meshing"] + seconds["lloyd"] +
                          seconds["perturb"] + seconds["exude"];
    const double tets_per_s = cgal_s > 0 ? mesh.num_cells() / cgal_s : 0;

    std::string line = "tets " + std::to_string(mesh.num_cells()) + ", points " +
                       std::to_string(mesh.num_points());
    char buf[256];
    for (const auto& [name, s] : timer.phases()) {
      std::snprintf(buf, sizeof buf, ", %s %.2f s", name.c_str(), s);
      line += buf;
    }
    std::snprintf(buf, sizeof buf, ", %.0f tets/s, dihedral %.2f..%.2f deg, %lld below %.0f deg",
                  tets_per_s, q.min_deg, q.max_deg, static_cast<long long>(q.below), kSliverDeg);
    line += buf;
    nlohmann::json labels = nlohmann::json::array();
    for (const auto& [label, volume] : q.volume_mm3) {
      const auto it = counts.find(label);
      const double voxels = it == counts.end() ? 0.0 : it->second * g.voxel_volume();
      const double error_pct = voxels > 0 ? 100 * (volume / voxels - 1) : 0;
      std::snprintf(buf, sizeof buf, "; label %d %.1f mm3 (voxels %+.2f %%)", int(label), volume,
                    error_pct);
      line += buf;
      labels.push_back({{"label", label},
                        {"volume_mm3", volume},
                        {"voxel_volume_mm3", voxels},
                        {"volume_error_pct", error_pct}});
    }
    std::printf("%s\n", line.c_str());

    if (!o.json_path.empty()) {
      nlohmann::json j = {{"image", o.image_path},
                          {"output", o.out_path},
                          {"criteria",
                           {{"facet_angle_deg", o.facet_angle_deg},
                            {"facet_size_mm", o.facet_size_mm},
                            {"facet_distance_mm", o.facet_distance_mm},
                            {"cell_radius_edge_ratio", o.cell_radius_edge_ratio},
                            {"cell_size_mm", o.cell_size_mm},
                            {"relative_error_bound", o.relative_error_bound},
                            {"weights_sigma_mm", o.weights_sigma_mm}}},
                          {"optimisers",
                           {{"lloyd", o.lloyd},
                            {"perturb", o.optimise},
                            {"exude", o.optimise},
                            {"time_limit_s", o.time_limit_s},
                            {"sliver_bound_deg", o.sliver_bound_deg}}},
                          {"seed", o.seed},
                          {"direction_applied_after_cgal", rotated},
                          {"tets", mesh.num_cells()},
                          {"points", mesh.num_points()},
                          {"tets_flipped_to_positive", converted->flipped},
                          {"seconds", seconds},
                          {"cgal_seconds", cgal_s},
                          {"tets_per_s", tets_per_s},
                          {"min_dihedral_deg", q.min_deg},
                          {"max_dihedral_deg", q.max_deg},
                          {"tets_below_10_deg", q.below},
                          {"labels", labels}};
      std::ofstream f(o.json_path);
      f << j.dump(2) << '\n';
      if (!f) return fail("cannot write " + o.json_path);
    }
  } catch (const std::exception& e) {
    return fail(std::string("CGAL: ") + e.what());
  }
  return 0;
}
