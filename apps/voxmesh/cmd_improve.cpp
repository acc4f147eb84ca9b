// voxmesh improve MESH -o OUT: the mesh optimiser (lib/optimize) on any mesh voxmesh reads.
// Untangles inverted elements and improves their shape; only node positions change, so
// labels, names, sets and attributes are written back as read.
//
// Node rules (README "voxmesh improve"):
//   * default and --fix-boundary: interior nodes free, every boundary and interface node
//     fixed (the mesh's surfaces are kept exactly);
//   * --surface IMAGE: surface and interface nodes slide on the smoothed label surfaces
//     of IMAGE (label_pair_fields of the mesh's labels, label 0 = the voxels of no mesh
//     label), curves where three materials meet slide along both surfaces, corners of
//     four or more materials are fixed; pairs without voxels keep their nodes fixed;
//   * --surface IMAGE:LABEL: every outer-boundary node slides on the boundary of LABEL
//     in IMAGE, interface and curve nodes are fixed.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "report_json.h"
#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/optimize/label_surfaces.h"
#include "voxmesh/optimize/node_constraints.h"
#include "voxmesh/optimize/optimize.h"

namespace voxmesh::cli {

namespace {

struct ImproveArgs {
  std::string mesh;
  std::string output;
  bool fix_boundary = false;
  std::string surface;  // IMAGE or IMAGE:LABEL
  double target_sj = 0.3;
  double target_dihedral = 15.0;
  std::string region = "bad";
  int rings = 2;
  int max_iterations = 200;
  bool no_laplacian_start = false;
  std::optional<double> smoothing;  // unset: LabelSurfaceOptions' default
  std::string json;
  bool ras = false, lps = false;
  bool ascii = false;
  std::string msh_version = "2.2";
  bool vista_hex_offset = false;
  WriteOptionsGiven given;
  std::string frame;  // --frame for the image: "", "sform" or "qform"
};

Status improve_usage(const std::string& message) {
  return Status::error(ErrorCode::kInvalidArgument, message);
}

// IMAGE[:LABEL]: a trailing ":<digits>" is the label, anything else is the path.
struct SurfaceArg {
  std::string image;
  std::optional<Label> label;
};
Result<SurfaceArg> parse_surface(const std::string& arg) {
  SurfaceArg out{arg, std::nullopt};
  const std::size_t colon = arg.rfind(':');
  if (colon == std::string::npos) return out;
  const std::string tail = arg.substr(colon + 1);
  if (tail.empty() || !std::all_of(tail.begin(), tail.end(),
                                   [](unsigned char c) { return std::isdigit(c) != 0; })) {
    return out;  // a ':' in the path itself
  }
  if (tail.size() > 5 || std::stol(tail) > kMaxLabel) {
    return improve_usage("--surface: label " + tail + " is outside 0..65535");
  }
  if (std::stol(tail) == 0) {
    return improve_usage("--surface IMAGE:LABEL: label 0 is the background, give a tissue label");
  }
  out.image = arg.substr(0, colon);
  out.label = static_cast<Label>(std::stol(tail));
  return out;
}

// The volume cells of a mixed-dimension mesh on all its points (node ids kept), or null
// when every cell is a volume cell (the mesh itself is optimised, no copy).
std::unique_ptr<mesh::Mesh> volume_part(const mesh::Mesh& m) {
  bool all = true;
  for (std::int64_t c = 0; c < m.num_cells() && all; ++c) {
    all = mesh::cell_dimension(m.cell_type(c)) == 3;
  }
  if (all) return nullptr;
  auto v = std::make_unique<mesh::Mesh>();
  v->points = m.points;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    if (mesh::cell_dimension(m.cell_type(c)) == 3) {
      v->add_cell(m.cell_type(c), m.cell_nodes(c), m.labels[c]);
    }
  }
  return v;
}

// The image must cover the mesh: outside its grid a field is clamped (no gradient), so
// nodes there cannot be held. Refused when a node lies more than half a voxel outside the
// image's extent (the voxel corners of a mesh made from the image lie on it).
Status check_image_covers(const mesh::Mesh& m, const image::ImageGeometry& g) {
  for (std::int64_t i = 0; i < m.num_points(); ++i) {
    const double* p = m.points.data() + 3 * i;
    const Eigen::Vector3d x = g.physical_to_index(Eigen::Vector3d(p[0], p[1], p[2]));
    for (int a = 0; a < 3; ++a) {
      if (!(x[a] >= -1.0 - 1e-6 && x[a] <= static_cast<double>(g.size()[a]) + 1e-6)) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "--surface: the image does not contain the mesh (node %lld at %.3f %.3f "
                      "%.3f mm is outside it); give the image the mesh was made from",
                      static_cast<long long>(i), p[0], p[1], p[2]);
        return Status::error(ErrorCode::kInvalidGeometry, buf);
      }
    }
  }
  return Status::ok();
}

struct Constraints {
  optimize::NodeConstraints constraints;
  optimize::NodeClassification classes;
  std::vector<std::string> warnings;
};

Result<Constraints> build_constraints(const mesh::Mesh& m, const image::LabelImage* image,
                                      std::optional<Label> label,
                                      const optimize::LabelSurfaceOptions& surface_options) {
  Constraints out;
  auto classes = optimize::classify_nodes(m);
  if (!classes) return classes.status();
  out.classes = std::move(*classes);
  const auto& pairs = out.classes.pairs;
  if (image == nullptr) {
    out.constraints = optimize::fix_boundary_constraints(out.classes);
    return out;
  }
  std::vector<std::shared_ptr<const optimize::SurfaceField>> fields(pairs.size());
  if (label) {
    auto field = optimize::label_boundary_field(*image, *label, surface_options);
    if (!field) return field.status();
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      if (pairs[i][0] == 0) fields[i] = *field;  // interfaces: null, fixed
    }
  } else {
    std::vector<Label> labels(m.labels);
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
    auto all = optimize::label_pair_fields(*image, labels, pairs, surface_options);
    if (all) {
      fields = std::move(*all);
    } else if (all.status().code() != ErrorCode::kEmptyLabels) {
      return all.status();
    } else {
      // A pair with no voxels on one side (e.g. every voxel holds a mesh label, so there
      // is no outside): its nodes stay fixed, the other pairs still slide.
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        auto one = optimize::label_pair_fields(*image, labels, {pairs[i]}, surface_options);
        if (one) {
          fields[i] = one->front();
        } else if (one.status().code() == ErrorCode::kEmptyLabels) {
          out.warnings.push_back("--surface: pair " + std::to_string(pairs[i][0]) + "|" +
                                 std::to_string(pairs[i][1]) + ": " + one.status().message() +
                                 "; its nodes stay fixed");
        } else {
          return one.status();
        }
      }
    }
  }
  auto held = optimize::surface_constraints(out.classes, fields);
  if (!held) return held.status();
  out.constraints = std::move(*held);
  if (label) {
    // One structure's boundary: where materials meet inside it nothing is known.
    for (std::size_t i = 0; i < out.constraints.role.size(); ++i) {
      if (out.constraints.role[i] == optimize::NodeRole::kOnCurve) {
        out.constraints.role[i] = optimize::NodeRole::kFixed;
        out.constraints.surface[i] = {-1, -1};
      }
    }
  }
  return out;
}

bool image_has_label(const image::LabelImage& image, Label label) {
  const auto& v = image.labels();
  return std::find(v.begin(), v.end(), label) != v.end();
}

int run_improve(const ImproveArgs& a, const GlobalOptions& global) {
  PhaseTimer timer;
  // Options first: a typo must not cost a long read.
  optimize::OptimizeOptions options;
  if (a.fix_boundary && !a.surface.empty()) {
    return report_error(improve_usage(
        "--fix-boundary and --surface exclude each other (--surface lets boundary nodes slide)"));
  }
  auto region = optimize::parse_region(a.region);
  if (!region) return report_error(improve_usage("--region: " + region.status().message()));
  options.region = *region;
  if (a.rings < 0)
    return report_error(improve_usage("--rings must be >= 0, got " + std::to_string(a.rings)));
  options.rings = a.rings;
  options.target_scaled_jacobian = a.target_sj;
  options.target_dihedral_deg = a.target_dihedral;
  options.max_iterations = a.max_iterations;
  options.laplacian_start = !a.no_laplacian_start;
  options.num_threads = global.threads;
  if (auto s = options.validate(); !s) return report_error(improve_usage(s.message()));
  optimize::LabelSurfaceOptions surface_options;
  if (a.smoothing) surface_options.smoothing_voxels = *a.smoothing;
  if (auto s = surface_options.validate(); !s) {
    return report_error(improve_usage("--surface-smoothing: " + s.message()));
  }
  std::optional<SurfaceArg> surface;
  if (!a.surface.empty()) {
    auto parsed = parse_surface(a.surface);
    if (!parsed) return report_error(parsed.status());
    surface = *parsed;
  } else if (a.smoothing) {
    warn("--surface-smoothing does nothing without --surface");
  }
  // A bad output name is a usage error (exit 2), caught before the mesh is read.
  if (auto s = io::check_mesh_output_path(a.output, /*dimension=*/3); !s) {
    return report_error(improve_usage(s.message()));
  }
  if (auto s = check_outputs({{"input", a.mesh}, {"--surface", surface ? surface->image : ""}},
                             {{"-o", a.output}, {"--json", a.json}});
      !s) {
    return report_error(s);
  }
  warn_unused_write_options(a.output, a.given);

  auto read = io::read_mesh_with_frame(a.mesh);
  if (!read) return report_error(read.status());
  for (const std::string& w : read->warnings) warn(w);
  mesh::Mesh& full = read->mesh;
  if (full.dimension() != 3) {
    return report_error(Status::error(
        ErrorCode::kInvalidGeometry,
        a.mesh + ": no volume cells (a surface mesh?): nothing for the optimiser to improve"));
  }
  std::unique_ptr<mesh::Mesh> part = volume_part(full);
  mesh::Mesh& m = part ? *part : full;
  const std::vector<double> input_points = full.points;

  std::optional<image::LabelImage> image;
  double voxel_mm = 0;
  if (surface) {
    auto img = read_label_image_cli(surface->image, a.frame);
    if (!img) return report_error(img.status());
    image = std::move(*img);
    voxel_mm = image->geometry().spacing().mean();
    if (surface->label && !image_has_label(*image, *surface->label)) {
      return report_error(Status::error(
          ErrorCode::kEmptyLabels,
          "--surface: label " + std::to_string(*surface->label) + " is not in " + surface->image));
    }
    if (auto s = check_image_covers(m, image->geometry()); !s) return report_error(s);
  }
  timer.lap("read");

  auto built = build_constraints(m, image ? &*image : nullptr,
                                 surface ? surface->label : std::nullopt, surface_options);
  if (!built) return report_error(built.status());
  for (const auto& w : built->warnings) warn(w);
  timer.lap("constraints");

  auto report = optimize::optimize_mesh(m, built->constraints, options);
  if (!report) return report_error(report.status());
  timer.lap("optimize");
  // Never worse than the input: optimize_mesh guarantees it, checked again here because
  // the file is what users keep.
  const bool worse = report->after.inverted_cells > report->before.inverted_cells ||
                     report->after.inverted_corners > report->before.inverted_corners ||
                     report->after.inverted_gauss_points > report->before.inverted_gauss_points;
  if (report->outcome == optimize::OptimizeOutcome::kUnchanged || worse) {
    full.points = input_points;
    if (worse) {
      report->outcome = optimize::OptimizeOutcome::kUnchanged;
      report->after = report->before;
      report->notes.push_back("the result had more inverted elements: input positions kept");
    }
  } else if (part) {
    full.points = m.points;
  }

  io::MeshWriteOptions write_options;
  write_options.binary = !a.ascii;
  write_options.gmsh_version = a.msh_version == "4.1" ? io::GmshVersion::k41 : io::GmshVersion::k22;
  write_options.vista_hex_label_offset = a.vista_hex_offset;
  // The input's frame unless --ras / --lps says otherwise: a round trip changes positions
  // only.
  write_options.frame = a.ras   ? image::Convention::kRas
                        : a.lps ? image::Convention::kLps
                                : read->frame;
  if (auto s = io::write_mesh(full, a.output, write_options); !s) return report_error(s);
  timer.lap("write");

  // Unchanged counts as done when there was nothing to improve (targets met as read).
  const bool met = report->outcome == optimize::OptimizeOutcome::kDone ||
                   (report->outcome == optimize::OptimizeOutcome::kUnchanged &&
                    report->after.inverted_cells == 0 && report->after.below_targets == 0);
  const int code = met ? kExitOk : kExitQuality;
  const auto& cls = built->classes;
  const auto& roles = built->constraints.role;
  const auto count = [&](optimize::NodeRole r) {
    return static_cast<long long>(std::count(roles.begin(), roles.end(), r));
  };
  std::printf("voxmesh improve %s -> %s\n", a.mesh.c_str(), a.output.c_str());
  std::printf("nodes %lld, elements %lld (hex %lld, tet %lld), %s coordinates\n",
              static_cast<long long>(full.num_points()), static_cast<long long>(m.num_cells()),
              static_cast<long long>(report->before.hexes),
              static_cast<long long>(report->before.tets),
              image::convention_name(write_options.frame));
  std::printf(
      "node classes: interior %lld, surface %lld, curve %lld, corner %lld; roles: free %lld, "
      "on a surface %lld, on a curve %lld, fixed %lld\n",
      static_cast<long long>(cls.interior), static_cast<long long>(cls.surface),
      static_cast<long long>(cls.curve), static_cast<long long>(cls.corner),
      count(optimize::NodeRole::kFree), count(optimize::NodeRole::kOnSurface),
      count(optimize::NodeRole::kOnCurve), count(optimize::NodeRole::kFixed));
  if (surface) {
    std::printf("surfaces from %s%s (smoothing %.3g voxels, voxel %.4g mm):\n",
                surface->image.c_str(),
                surface->label ? (":" + std::to_string(*surface->label)).c_str() : "",
                surface_options.smoothing_voxels, voxel_mm);
    for (const auto& f : built->constraints.surfaces) {
      if (f) std::printf("  %s\n", f->description().c_str());
    }
  } else {
    std::printf("boundary and interface nodes fixed\n");
  }
  std::printf("targets: hex scaled Jacobian >= %.3g, tet dihedral >= %.3g deg; region %s",
              options.target_scaled_jacobian, options.target_dihedral_deg,
              optimize::region_name(options.region));
  if (options.region == optimize::Region::kBad) std::printf(", %d rings", options.rings);
  std::printf("\n");
  print_optimize_report(*report, voxel_mm);
  std::printf("time:");
  for (const auto& [name, s] : timer.phases()) std::printf(" %s %.3fs", name.c_str(), s);
  const std::int64_t peak = peak_memory_bytes();
  std::printf("\npeak memory %s\n", format_bytes(static_cast<double>(peak)).c_str());

  if (!a.json.empty()) {
    nlohmann::json j = optimize_report_json(*report, voxel_mm);
    j["input"] = a.mesh;
    j["output"] = a.output;
    j["convention"] = image::convention_name(write_options.frame);
    j["nodes"] = full.num_points();
    j["elements"] = m.num_cells();
    j["node_classes"] = {{"interior", cls.interior},
                         {"surface", cls.surface},
                         {"curve", cls.curve},
                         {"corner", cls.corner}};
    j["roles"] = {{"free", count(optimize::NodeRole::kFree)},
                  {"on_surface", count(optimize::NodeRole::kOnSurface)},
                  {"on_curve", count(optimize::NodeRole::kOnCurve)},
                  {"fixed", count(optimize::NodeRole::kFixed)}};
    nlohmann::json surfaces = nlohmann::json::array();
    for (const auto& f : built->constraints.surfaces) {
      if (f) surfaces.push_back(f->description());
    }
    j["surface"] = surface
                       ? nlohmann::json{{"image", surface->image},
                                        {"label", surface->label ? nlohmann::json(*surface->label)
                                                                 : nlohmann::json(nullptr)},
                                        {"smoothing_voxels", surface_options.smoothing_voxels},
                                        {"voxel_mm", voxel_mm},
                                        {"fields", surfaces}}
                       : nlohmann::json(nullptr);
    j["targets"] = {{"min_scaled_jacobian", options.target_scaled_jacobian},
                    {"min_dihedral_deg", options.target_dihedral_deg}};
    j["region"] = optimize::region_name(options.region);
    j["rings"] = options.rings;
    j["max_iterations"] = options.max_iterations;
    j["laplacian_start"] = options.laplacian_start;
    nlohmann::json phases = nlohmann::json::object();
    for (const auto& [name, s] : timer.phases()) phases[name] = s;
    j["phase_seconds"] = phases;
    j["peak_memory_bytes"] = peak;
    j["exit_code"] = code;
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  return code;
}

}  // namespace

Command add_improve_command(CLI::App& root, const GlobalOptions& global) {
  auto a = std::make_shared<ImproveArgs>();
  CLI::App* app = root.add_subcommand(
      "improve", "Untangle inverted elements and improve element shape of a mesh (Ceres)");
  app->add_option("mesh", a->mesh, "Input mesh (.vtu .vtk .msh .inp .mesh .v)")->required();
  app->add_option("-o,--output", a->output, "Output mesh (.vtu .vtk .msh .inp .mesh .v)")
      ->required();
  app->add_flag("--fix-boundary", a->fix_boundary,
                "Keep every boundary and interface node fixed (the default without "
                "--surface)");
  app->add_option("--surface", a->surface,
                  "IMAGE: surface and interface nodes slide on the smoothed surfaces of the "
                  "image's labels; IMAGE:LABEL: boundary nodes slide on LABEL's boundary, "
                  "interfaces fixed");
  app->add_option(
      "--surface-smoothing", a->smoothing,
      "Gaussian smoothing (sigma, voxels) of the label distance maps (0: the "
      "staircase; default " +
          std::to_string(optimize::LabelSurfaceOptions{}.smoothing_voxels).substr(0, 4) + ")");
  app->add_option("--target-sj", a->target_sj,
                  "Target: smallest hex scaled Jacobian, corners and Gauss points (0: none)")
      ->capture_default_str();
  app->add_option("--target-dihedral", a->target_dihedral,
                  "Target: smallest tet dihedral angle, degrees (0: none)")
      ->capture_default_str();
  app->add_option("--region", a->region,
                  "bad: free only nodes near bad elements (grown by --rings); all: every node")
      ->capture_default_str();
  app->add_option("--rings", a->rings, "Rings of nodes freed around bad elements (>= 0)")
      ->capture_default_str();
  app->add_option("--max-iterations", a->max_iterations, "Iterations per Ceres solve (>= 1)")
      ->capture_default_str();
  app->add_flag("--no-laplacian-start", a->no_laplacian_start,
                "Untangle with Ceres alone (no Laplacian smoothing of free interior nodes first)");
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  auto* ras = app->add_flag("--ras", a->ras, "Write RAS coordinates (default: the input's frame)");
  app->add_flag("--lps", a->lps, "Write LPS coordinates (default: the input's frame)")
      ->excludes(ras);
  app->add_flag("--ascii", a->ascii, "ASCII instead of binary for .msh and .vtk");
  app->add_option("--msh-version", a->msh_version, "Gmsh format version: 2.2 or 4.1")
      ->check(CLI::IsMember({"2.2", "4.1"}))
      ->capture_default_str();
  app->add_flag("--vista-hex-offset", a->vista_hex_offset,
                "Vista: add 100 to hexahedron labels (vgrid convention)");
  add_frame_option(app, &a->frame);
  app->footer(
      "Node rules: interior nodes move freely. Without --surface (or with --fix-boundary) "
      "every\nboundary and interface node is fixed. With --surface IMAGE, surface and "
      "interface nodes slide\non their label surfaces, curves where three materials meet "
      "slide along both, corners of\nfour or more materials are fixed. --threads (global) "
      "sets the solver's threads.\nExit 4: finished but a target missed (the mesh is still "
      "written, never worse than the input).\n\nExample:\n  voxmesh improve warped.vtu -o "
      "fixed.vtu --target-sj 0.3 --json report.json\n\n" +
      exit_codes_help());
  return {app, [a, app, &global] {
            a->given = {app->count("--ascii") > 0, app->count("--msh-version") > 0,
                        app->count("--vista-hex-offset") > 0};
            return run_improve(*a, global);
          }};
}

}  // namespace voxmesh::cli
