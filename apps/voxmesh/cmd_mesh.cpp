// voxmesh mesh IMAGE -o OUT: the generic voxel path.
#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>

#include "cli_common.h"
#include "cli_label_selection.h"
#include "element_report_cli.h"
#include "report_json.h"
#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/image/label_ops.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/label_names.h"
#include "voxmesh/io/material_file.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/mesh/surface.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/element_report.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::cli {

namespace {

struct MeshArgs {
  std::string image;
  std::string output;
  std::string element = "hex";
  int e_min = 1;
  int e_max = 0;  // 0: e_min (isotropic)
  std::vector<int> keep_fine;
  std::string materials;  // JSON {"e_max": {"LABEL": voxels}}
  int boundary_layers = 0;
  LabelSelectionArgs selection;
  double shift = 0;
  std::optional<double> shift_surface, shift_interfaces;  // unset: take --shift
  bool ras = false;
  bool ascii = false;
  std::string msh_version = "2.2";
  bool vista_hex_offset = false;
  bool check = false;
  std::string renumber = "keep";
  double target_min_dihedral = 0;
  double target_min_sj = 0;
  bool improve = false;         // run the optimiser on the mesh
  bool smooth_surface = false;  // with improve: hold surface nodes on smooth label surfaces
  std::string json;
  WriteOptionsGiven given;  // filled from the parser, for the warnings
  // Solver sets: tissue names, separated parts, surface triangles in .msh.
  std::string names;
  std::vector<std::string> separate;
  bool separate_all = false;
  bool msh_surfaces = false;
  std::string frame;                   // --frame: "", "sform" or "qform"
  std::string boundary = "staircase";  // or "marching"
  // Unset: 0.5 voxels, or 0 with --smooth-iterations (the Taubin filter smooths, keeping
  // volumes, where the Gaussian thins one-voxel layers; measured in README).
  std::optional<double> boundary_sigma;
  double snap = 0.3;
  int smooth_iterations = 0;  // guarded boundary smoothing, lambda/mu pairs
  double smooth_lambda = 0.5;
  double smooth_pass_band = 0.1;
  double smooth_min_dihedral = 10.0;
  double smooth_max_dihedral = 170.0;
  // Sliver repair bound (degrees), 0: off; unset: 10 with --boundary marching, else off.
  std::optional<double> repair_below;
  int repair_passes = 5;
  double repair_leave = 0.1;
  bool repair_no_topology = false;
  bool quality_report = false;  // the per-element report of `voxmesh quality`
  int worst = 10;
};

// A library refusal of an option's value, reported under the flag that set it.
Status option_error(const char* flag, const Status& status) {
  return Status::error(status.code(), std::string(flag) + ": " + status.message());
}

Result<Label> parse_separate_label(int v, const char* what) {
  if (v < 0 || v > kMaxLabel) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        std::string(what) + ": label " + std::to_string(v) + " is outside 0..65535");
  }
  return static_cast<Label>(v);
}

// --names, --separate, --separate-all into the pipeline's options.
Status parse_solver_options(const MeshArgs& a, pipeline::VoxelMeshOptions& options) {
  if (!a.names.empty()) {
    auto names = io::label_names_from_argument(a.names);
    if (!names) {
      return Status::error(ErrorCode::kInvalidArgument, names.status().message());
    }
    options.label_names = std::move(*names);
  }
  options.separate.all = a.separate_all;
  for (const auto& pair : a.separate) {
    int first = -1, second = -1;
    char colon = 0, extra = 0;
    std::istringstream is(pair);
    if (!(is >> first >> colon >> second) || colon != ':' || (is >> extra)) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "--separate expects pairs A:B, got '" + pair + "'");
    }
    auto x = parse_separate_label(first, "--separate");
    if (!x) return x.status();
    auto y = parse_separate_label(second, "--separate");
    if (!y) return y.status();
    options.separate.pairs.emplace_back(*x, *y);
  }
  if (auto s = options.separate.validate(); !s) return option_error("--separate", s);
  options.solver_sets = io::file_extension(a.output) == ".inp";
  return Status::ok();
}

// Separated parts share positions but not nodes across their interfaces, which the whole-
// mesh check calls duplicates and faces inside the mesh: check each label on its own.
validate::ConformityReport check_each_label(const mesh::Mesh& m) {
  validate::ConformityReport total;
  std::vector<Label> labels(m.labels);
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  for (Label l : labels) {
    auto part = mesh::extract_labels(m, {l});
    if (!part) continue;  // only a mask size mismatch fails, impossible here
    const validate::ConformityReport r = validate::check_conformity(part->mesh);
    total.faces += r.faces;
    total.boundary_faces += r.boundary_faces;
    total.invalid_node_ids += r.invalid_node_ids;
    total.degenerate_cells += r.degenerate_cells;
    total.overshared_faces += r.overshared_faces;
    total.misoriented_faces += r.misoriented_faces;
    total.boundary_faces_inside += r.boundary_faces_inside;
    total.unused_nodes += r.unused_nodes;
    total.duplicate_nodes += r.duplicate_nodes;
  }
  return total;
}

// e_max in voxels as an octree level over bricks of e_min: e_max = e_min * 2^level.
Result<int> octree_level(int e_min, int e_max, const std::string& what) {
  int level = 0;
  while (level <= voxel::OctreeOptions::kMaxLevel && (std::int64_t{e_min} << level) < e_max)
    ++level;
  if (e_max < e_min || (std::int64_t{e_min} << level) != e_max) {
    return Status::error(ErrorCode::kInvalidArgument,
                         what + ": e_max " + std::to_string(e_max) + " must be e_min (" +
                             std::to_string(e_min) + ") times a power of two up to 2^" +
                             std::to_string(voxel::OctreeOptions::kMaxLevel));
  }
  return level;
}

// Per-label e_max of the material file (io/material_file.h) as octree levels.
Status apply_material_file(const std::string& path, int e_min, voxel::OctreeOptions& octree) {
  auto materials = io::read_material_file(path);
  if (!materials) return materials.status();
  for (const auto& [label, e_max] : *materials) {
    auto level =
        octree_level(e_min, e_max, "--materials " + path + ": label " + std::to_string(label));
    if (!level) return Status::error(ErrorCode::kCorruptFile, level.status().message());
    octree.label_max_level[label] = *level;
  }
  return Status::ok();
}

// --emax, --keep-fine, --materials, --boundary-layers and the element type they allow.
Status parse_octree_options(const MeshArgs& a, pipeline::VoxelMeshOptions& options) {
  const int e_max = a.e_max > 0 ? a.e_max : a.e_min;
  auto level = octree_level(a.e_min, e_max, "--emax");
  if (!level) return level.status();
  options.octree.max_level = *level;
  for (int l : a.keep_fine) {
    if (l < 1 || l > kMaxLabel) {
      return Status::error(ErrorCode::kInvalidArgument, "--keep-fine: " + std::to_string(l) +
                                                            " is not a tissue label (1..65535)");
    }
    options.octree.keep_fine.push_back(static_cast<Label>(l));
  }
  options.octree.boundary_layers = a.boundary_layers;
  if (!a.materials.empty()) {
    VOXMESH_RETURN_IF_ERROR(apply_material_file(a.materials, a.e_min, options.octree));
  }
  if (auto s = options.octree.validate(); !s) return option_error("--emax", s);
  const bool graded = options.octree.graded();
  if (!graded && (!a.keep_fine.empty() || a.boundary_layers > 0)) {
    std::fprintf(stderr,
                 "voxmesh: warning: --keep-fine and --boundary-layers act on graded meshes "
                 "(--emax > --emin) only; ignored\n");
  }
  if (a.element == "hybrid" && graded && io::file_extension(a.output) == ".v") {
    return Status::error(ErrorCode::kInvalidArgument,
                         "--element hybrid: the Vista FE mesh layout holds only tetrahedra and "
                         "hexahedra, not the pyramids of transition cells; use .vtu, .msh, .inp "
                         "or .mesh, or --element tet5/tet6");
  }
  if (a.element == "hex" && graded) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "--element hex: hexahedra have no conforming transitions between cell "
                         "sizes; use --element hybrid (hexahedra plus tetrahedra and pyramids "
                         "in transition cells) or tet5/tet6 with --emax");
  }
  return Status::ok();
}

int run_mesh(const MeshArgs& a, const GlobalOptions& global) {
  PhaseTimer timer;
  // Options first: a typo must not cost a long image read.
  pipeline::VoxelMeshOptions options;
  // hybrid: hexahedra with tetrahedral/pyramidal transition cells, the graded path's
  // reading of kHex (without --emax every cell is plain: a hex mesh).
  // "tet" is tet6, the marching background's default split.
  auto element = voxel::parse_element_type(
      a.element == "hybrid" ? "hex" : (a.element == "tet" ? "tet6" : a.element));
  if (!element) return report_error(element.status());
  options.element = *element;
  options.bricks.e_min = a.e_min;
  if (auto s = options.bricks.validate(); !s) return report_error(option_error("--emin", s));
  if (auto s = parse_octree_options(a, options); !s) return report_error(s);
  options.shift.surface_factor = a.shift_surface.value_or(a.shift);
  options.shift.interface_factor = a.shift_interfaces.value_or(a.shift);
  if (a.improve) options.shift.max_factor = boundary::NodeShiftOptions::kMaxImprovedFactor;
  if (auto s = options.shift.validate(); !s) {
    return report_error(Status::error(
        s.code(), "--shift: " + s.message() + (a.improve ? "" : "; up to 0.49 with --improve")));
  }
  auto renumbering = pipeline::parse_renumbering(a.renumber);
  if (!renumbering) return report_error(renumbering.status());
  options.renumbering = *renumbering;
  options.targets.min_dihedral_deg = a.target_min_dihedral;
  options.targets.min_scaled_jacobian = a.target_min_sj;
  if (a.improve) {
    pipeline::ImproveSettings improve;
    improve.smooth_surface = a.smooth_surface;
    // The mesh's own targets, when given, are the optimiser's too.
    if (a.target_min_sj > 0) improve.optimize.target_scaled_jacobian = a.target_min_sj;
    if (a.target_min_dihedral > 0) improve.optimize.target_dihedral_deg = a.target_min_dihedral;
    improve.optimize.num_threads = global.threads;
    options.improve = improve;
  }
  if (a.boundary == "marching") {
    if (a.element == "hex" || a.element == "hybrid") {
      return report_error(Status::error(
          ErrorCode::kInvalidArgument,
          "--boundary marching cuts tetrahedra: use --element tet (tet6), tet5 or tet6"));
    }
    pipeline::MarchingSettings marching;
    marching.marching.snap = a.snap;
    marching.sigma_voxels = a.boundary_sigma.value_or(a.smooth_iterations > 0 ? 0.0 : 0.5);
    if (auto s = marching.marching.validate(); !s) return report_error(option_error("--snap", s));
    options.marching = marching;
  }
  options.smoothing.iterations = a.smooth_iterations;
  options.smoothing.lambda = a.smooth_lambda;
  options.smoothing.pass_band = a.smooth_pass_band;
  options.smoothing.min_dihedral_deg = a.smooth_min_dihedral;
  options.smoothing.max_dihedral_deg = a.smooth_max_dihedral;
  if (auto s = options.smoothing.validate(); !s) {
    return report_error(option_error("--smooth-iterations", s));
  }
  if (a.smooth_iterations > 0 && (a.element == "hex" || a.element == "hybrid")) {
    return report_error(Status::error(ErrorCode::kInvalidArgument,
                                      "--smooth-iterations: boundary smoothing works on "
                                      "tetrahedral meshes: use --element tet, tet5 or tet6"));
  }
  const double repair_below = a.repair_below.value_or(a.boundary == "marching" ? 10.0 : 0.0);
  if (repair_below != 0) {
    boundary::SliverRepairOptions repair;
    repair.below_deg = repair_below;
    repair.max_passes = a.repair_passes;
    repair.leave_surface = a.repair_leave;
    repair.flips = repair.collapses = !a.repair_no_topology;
    if (auto s = repair.validate(); !s) return report_error(option_error("--repair-below", s));
    if (a.element == "hex" || a.element == "hybrid") {
      return report_error(Status::error(ErrorCode::kInvalidArgument,
                                        "--repair-below: sliver repair works on tetrahedral "
                                        "meshes: use --element tet, tet5 or tet6"));
    }
    options.sliver_repair = repair;
  }
  if (auto s = parse_solver_options(a, options); !s) return report_error(s);
  if (!a.names.empty() &&
      (io::file_extension(a.output) == ".mesh" || io::file_extension(a.output) == ".v")) {
    std::fprintf(stderr, "voxmesh: warning: --names: %s files cannot hold tissue names; ignored\n",
                 io::file_extension(a.output).c_str());
  }
  if (a.msh_surfaces && io::file_extension(a.output) != ".msh") {
    std::fprintf(stderr, "voxmesh: warning: --msh-surfaces applies to .msh output only; ignored\n");
  }
  if (auto s = options.validate(); !s) return report_error(s);
  auto selection = parse_label_selection(a.selection);
  if (!selection) return report_error(selection.status());
  io::MeshWriteOptions write_options;
  write_options.binary = !a.ascii;
  write_options.gmsh_version = a.msh_version == "4.1" ? io::GmshVersion::k41 : io::GmshVersion::k22;
  write_options.vista_hex_label_offset = a.vista_hex_offset;
  write_options.frame = a.ras ? image::Convention::kRas : image::Convention::kLps;
  // A bad output name is a usage error here (exit 2), caught before the image is read.
  if (auto s = io::check_mesh_output_path(a.output, /*dimension=*/3); !s) {
    return report_error(Status::error(ErrorCode::kInvalidArgument, s.message()));
  }
  if (auto s = check_outputs({{"input", a.image}, {"--names", a.names}},
                             {{"-o", a.output}, {"--json", a.json}});
      !s) {
    return report_error(s);
  }
  warn_unused_write_options(a.output, a.given);

  io::ImageReadReport read_report;
  auto image = read_label_image_cli(a.image, a.frame, &read_report);
  if (!image) return report_error(image.status());
  if (auto s = apply_label_selection_with_warnings(*selection, *image); !s) {
    return report_error(s);
  }
  for (int d = 0; d < 3; ++d)
    write_options.vista_voxel[d] = image->geometry().spacing()[d] * a.e_min;
  timer.lap("read");

  auto result = pipeline::mesh_label_image(*image, options, make_progress(global));
  if (!result) return report_error(result.status());
  timer.lap("mesh");
  auto& mesh = result->mesh;
  const auto& rep = result->report;
  const auto& fin = rep.finish;

  validate::ConformityReport conformity;
  if (a.check) {
    conformity =
        options.separate.enabled() ? check_each_label(mesh) : validate::check_conformity(mesh);
    timer.lap("check");
  }
  std::optional<quality::ElementReport> element_report;
  if (a.quality_report) {
    element_report = quality::analyse_elements(mesh, a.worst);
    timer.lap("report");
  }
  std::int64_t surface_faces = 0;
  if (a.msh_surfaces && io::file_extension(a.output) == ".msh") {
    auto added = mesh::append_surface_cells(mesh, 1000);
    if (!added) return report_error(added.status());
    surface_faces = *added;
  }
  if (auto s = io::write_mesh(mesh, a.output, write_options); !s) return report_error(s);
  timer.lap("write");

  // Summary.
  std::printf("voxmesh mesh %s -> %s\n", a.image.c_str(), a.output.c_str());
  std::printf("image placed by its %s\n", io::frame_source_name(read_report.frame));
  if (rep.octree) {
    std::printf("element %s (graded), e_min %d, e_max %lld, %s coordinates (mm)\n",
                voxel::graded_element_name(pipeline::graded_element(options.element)), a.e_min,
                static_cast<long long>(a.e_min) << options.octree.max_level,
                image::convention_name(write_options.frame));
    std::printf("octree cells by edge:");
    for (std::size_t l = 0; l < rep.octree->cells_by_level.size(); ++l) {
      std::printf(" %lld x %d", static_cast<long long>(rep.octree->cells_by_level[l]),
                  a.e_min << l);
    }
    std::printf("; %lld plain, %lld transition cells; %lld tets, %lld pyramids, %lld hexes\n",
                static_cast<long long>(rep.graded.plain_cells),
                static_cast<long long>(rep.graded.transition_cells),
                static_cast<long long>(rep.graded.tets),
                static_cast<long long>(rep.graded.pyramids),
                static_cast<long long>(rep.graded.hexes));
  } else if (rep.marching) {
    std::printf("element %s cut by marching tetrahedra, %s coordinates (mm)\n",
                voxel::element_type_name(options.element),
                image::convention_name(write_options.frame));
  } else {
    std::printf("element %s, e_min %d, %s coordinates (mm)\n",
                voxel::element_type_name(options.element), a.e_min,
                image::convention_name(write_options.frame));
  }
  std::printf("bricks %lld, nodes %lld, elements %lld, bandwidth %lld",
              static_cast<long long>(rep.bricks), static_cast<long long>(rep.nodes),
              static_cast<long long>(rep.cells), static_cast<long long>(fin.bandwidth));
  if (options.renumbering != pipeline::Renumbering::kKeep) {
    std::printf(" (%s; %lld before)", pipeline::renumbering_name(options.renumbering),
                static_cast<long long>(fin.bandwidth_before));
  }
  std::printf("\n");
  if (rep.marching) {
    const auto& m = rep.marching->report;
    std::printf(
        "marching: %lld background tets (%lld with 2 labels, %lld with 3, %lld with 4), "
        "%lld label pairs, sigma %.3g voxels\n",
        static_cast<long long>(rep.marching->background_tets),
        static_cast<long long>(m.tets_by_labels[2]), static_cast<long long>(m.tets_by_labels[3]),
        static_cast<long long>(m.tets_by_labels[4]),
        static_cast<long long>(rep.marching->label_pairs), options.marching->sigma_voxels);
    if (rep.marching->centre_cells > 0 || rep.marching->separation_conflicts > 0) {
      std::printf(
          "  separating background: %lld cells split from a centre node, %lld edges left between "
          "labels that share no voxel face\n",
          static_cast<long long>(rep.marching->centre_cells),
          static_cast<long long>(rep.marching->separation_conflicts));
    }
    std::printf(
        "  cut edges %lld: %lld nodes warped onto cuts (snap %.3g), %lld cuts on nodes, %lld "
        "clamped; %lld cone tets (%lld prism fallbacks)\n",
        static_cast<long long>(m.cut_edges), static_cast<long long>(m.warped_nodes),
        options.marching->marching.snap, static_cast<long long>(m.snapped_cuts),
        static_cast<long long>(m.clamped_cuts), static_cast<long long>(m.cone_tets),
        static_cast<long long>(m.prism_fallbacks));
  }
  if (rep.smoothing) {
    const auto& sm = *rep.smoothing;
    std::printf(
        "boundary smoothing: %d lambda/mu iterations (%.3g / %.3g), %lld surface and %lld curve "
        "nodes moving (%lld in border planes), %lld fixed; moves %lld whole, %lld shortened, %lld "
        "refused by the guard (%.3g / %.3g deg)\n",
        sm.iterations, sm.lambda, sm.mu, static_cast<long long>(sm.surface_nodes),
        static_cast<long long>(sm.curve_nodes), static_cast<long long>(sm.border_nodes),
        static_cast<long long>(sm.fixed_nodes), static_cast<long long>(sm.moves),
        static_cast<long long>(sm.shortened_moves), static_cast<long long>(sm.refused_moves),
        options.smoothing.min_dihedral_deg, options.smoothing.max_dihedral_deg);
    std::printf(
        "  moved mean %.4g mm, max %.4g mm; min dihedral around moving nodes %.3g -> %.3g deg; "
        "largest label volume change %.3g %%\n",
        sm.mean_displacement_mm, sm.max_displacement_mm, sm.min_dihedral_before_deg,
        sm.min_dihedral_after_deg, 100.0 * sm.max_volume_change);
  }
  if (rep.sliver_repair) {
    const auto& sr = *rep.sliver_repair;
    std::printf(
        "sliver repair: tets below %.3g deg %lld -> %lld, min dihedral %.3g -> %.3g deg; %lld "
        "interior, %lld surface and %lld curve nodes relocated (%lld leaving it), %lld 2-3 flips, "
        "%lld edge "
        "removals and %lld edge collapses in %d "
        "passes; %lld left with no node free to move\n",
        sr.below_deg, static_cast<long long>(sr.bad_before), static_cast<long long>(sr.bad_after),
        sr.min_dihedral_before_deg, sr.min_dihedral_after_deg,
        static_cast<long long>(sr.interior_moves), static_cast<long long>(sr.surface_moves),
        static_cast<long long>(sr.curve_moves), static_cast<long long>(sr.off_surface_moves),
        static_cast<long long>(sr.flips_2_3), static_cast<long long>(sr.edge_removals),
        static_cast<long long>(sr.collapses), sr.passes, static_cast<long long>(sr.bad_fixed));
  }
  if (options.shift.enabled()) {
    std::printf(
        "node shift: surface S=%.3g (%lld nodes), interfaces S=%.3g (%lld nodes), max move %.3f "
        "voxels",
        options.shift.surface_factor, static_cast<long long>(rep.shift.surface_nodes_shifted),
        options.shift.interface_factor, static_cast<long long>(rep.shift.interface_nodes_shifted),
        rep.shift.max_displacement);
    std::printf(", %lld put back for validity, %lld to flatten hex faces\n",
                static_cast<long long>(fin.nodes_repaired),
                static_cast<long long>(rep.flatten.nodes_put_back));
  }
  if (options.separate.enabled()) {
    std::printf(
        "separated parts: %lld interface faces, %lld nodes copied, %lld nodes kept joined "
        "(a third label glues both sides)\n",
        static_cast<long long>(rep.separate.interface_faces),
        static_cast<long long>(rep.separate.nodes_added),
        static_cast<long long>(rep.separate.nodes_kept_joined));
  }
  if (surface_faces > 0) {
    std::printf("surface faces in .msh: %lld (tag 1000 + label)\n",
                static_cast<long long>(surface_faces));
  }
  if (rep.improve) {
    std::printf("improve (%s): nodes free %lld, held on surfaces %lld, fixed %lld\n",
                a.smooth_surface ? "smooth surface" : "boundary fixed",
                static_cast<long long>(rep.improve->free_nodes),
                static_cast<long long>(rep.improve->held_nodes),
                static_cast<long long>(rep.improve->fixed_nodes));
    for (const auto& w : rep.improve->warnings) std::printf("  %s\n", w.c_str());
    print_optimize_report(rep.improve->report, image->geometry().spacing().mean());
  }
  print_quality_table(fin.quality);
  if (element_report) print_element_report(*element_report);
  std::printf(
      "all elements valid: %s (positive volume%s)\n", fin.quality.all_valid() ? "yes" : "NO",
      options.element == voxel::ElementType::kHex ? ", Jacobian > 0 at corners and Gauss points"
                                                  : "");
  std::printf("outcome: %s\n", pipeline::outcome_name(fin.outcome));
  for (const auto& m : fin.missed) std::printf("  %s\n", m.c_str());
  if (a.check) {
    std::printf("conformity: %s\n", conformity.ok() ? "ok" : "FAILED");
    for (const auto& p : conformity.problems()) std::printf("  %s\n", p.c_str());
  }
  std::printf("time:");
  for (const auto& [name, s] : rep.phase_seconds) std::printf(" %s %.3fs", name.c_str(), s);
  for (const auto& [name, s] : timer.phases()) {
    if (name != "mesh") std::printf(" %s %.3fs", name.c_str(), s);
  }
  const std::int64_t peak = peak_memory_bytes();
  std::printf("\npeak memory %s", format_bytes(static_cast<double>(peak)).c_str());
  // Below ~10 000 elements the peak is the program's fixed footprint (libraries, ITK/VTK
  // factories, buffers), so dividing it by the element count says nothing about meshing.
  constexpr std::int64_t kMinCellsForBytesPerElement = 10000;
  if (rep.cells >= kMinCellsForBytesPerElement) {
    std::printf(" (%.1f bytes per element)", static_cast<double>(peak) / rep.cells);
  }
  std::printf("\n");

  if (!a.json.empty()) {
    MeshRunInfo info{a.image, a.output,       a.e_min, write_options.frame,
                     options, timer.phases(), peak,    image->geometry().spacing().mean()};
    nlohmann::json j = mesh_report_json(info, rep);
    j["image_placed_by"] = io::frame_source_name(read_report.frame);
    if (a.check) j["conformity"] = conformity_json(conformity);
    if (options.separate.enabled()) {
      j["separate"] = {{"interface_faces", rep.separate.interface_faces},
                       {"nodes_copied", rep.separate.nodes_added},
                       {"nodes_kept_joined", rep.separate.nodes_kept_joined}};
    }
    if (surface_faces > 0) j["msh_surface_faces"] = surface_faces;
    j["element_report"] = element_report ? element_report_json(*element_report) : nullptr;
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  if (a.check && !conformity.ok()) return kExitQuality;
  return fin.outcome == pipeline::Outcome::kDone ? kExitOk : kExitQuality;
}

}  // namespace

Command add_mesh_command(CLI::App& root, const GlobalOptions& global) {
  auto a = std::make_shared<MeshArgs>();
  CLI::App* app = root.add_subcommand("mesh", "Mesh a label image into hexahedra or tetrahedra");
  app->add_option("image", a->image, "Label image (.nii .nii.gz .nrrd .nhdr .mha .mhd .hdr .v)")
      ->required();
  app->add_option("-o,--output", a->output, "Output mesh (.vtu .vtk .msh .inp .mesh .v)")
      ->required();
  app->add_option("--element", a->element,
                  "hex, tet5, tet6 (tet: the same), or hybrid (with --emax: hexahedra plus "
                  "tetrahedral and pyramidal transition cells)")
      ->check(CLI::IsMember({"hex", "tet5", "tet6", "tet", "hybrid"}))
      ->capture_default_str();
  app->add_option("--emin", a->e_min, "Brick edge in voxels (>= 1)")->capture_default_str();
  app->add_option("--emax", a->e_max,
                  "Graded mesh: largest cell edge in voxels, e_min times a power of two "
                  "(same-label bricks merged in a 2:1 balanced octree); default e_min");
  app->add_option("--keep-fine", a->keep_fine,
                  "Graded mesh: labels kept at e_min (comma separated)")
      ->delimiter(',');
  app->add_option("--materials", a->materials,
                  "Graded mesh: per-label e_max in voxels, JSON {\"e_max\": {\"3\": 1, \"1\": 8}} "
                  "(overrides --emax for those labels)")
      ->check(CLI::ExistingFile);
  app->add_option("--boundary-layers", a->boundary_layers,
                  "Graded mesh: keep this many layers of e_min cells along every interface "
                  "and surface")
      ->capture_default_str();
  add_label_selection_options(app, a->selection, "mesh");
  app->add_option("--boundary", a->boundary,
                  "staircase (brick faces, optionally --shift) or marching (tetrahedra cut "
                  "at sub-voxel material interfaces, on the voxel-centre lattice)")
      ->check(CLI::IsMember({"staircase", "marching"}))
      ->capture_default_str();
  app->add_option("--boundary-sigma", a->boundary_sigma,
                  "Marching: Gaussian smoothing (voxels) of the label distance fields the cuts "
                  "are placed on; 0 puts them on voxel faces. Default: 0.5, or 0 with "
                  "--smooth-iterations")
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--snap", a->snap,
                  "Marching: nodes closer than this fraction of an edge to a cut move onto it "
                  "(sliver control), in [0, 0.45]")
      ->capture_default_str();
  app->add_option("--smooth-iterations", a->smooth_iterations,
                  "Guarded boundary smoothing: Taubin lambda/mu iterations on surface and "
                  "interface nodes (curves where three materials meet along themselves); tet "
                  "meshes; 0: off")
      ->capture_default_str();
  app->add_option("--smooth-lambda", a->smooth_lambda,
                  "Smoothing: the shrinking step lambda in (0, 1]")
      ->capture_default_str();
  app->add_option("--smooth-pass-band", a->smooth_pass_band,
                  "Smoothing: Taubin's pass band k_PB in (0, 1); mu = 1 / (k_PB - 1 / lambda)")
      ->capture_default_str();
  app->add_option("--smooth-min-dihedral", a->smooth_min_dihedral,
                  "Smoothing guard: no move leaves a tet below min(this, its angle before), "
                  "degrees in [0, 60)")
      ->capture_default_str();
  app->add_option("--repair-below", a->repair_below,
                  "Sliver repair of tets whose smallest dihedral angle is below this "
                  "(degrees, in (0, 60)): node relocation (interior nodes freely, boundary "
                  "nodes within their surface), flips inside a label, edge collapses that "
                  "keep the interfaces' topology; tet meshes; 0: off. Default: 10 with "
                  "--boundary marching, else off");
  app->add_option("--repair-passes", a->repair_passes, "Sliver repair: passes, in [1, 100]")
      ->capture_default_str();
  app->add_option("--repair-leave", a->repair_leave,
                  "Sliver repair: a boundary node whose moves within its surface or curve all "
                  "fail may leave it by this fraction of its mean boundary edge in total, in "
                  "[0, 0.5]; 0: never")
      ->capture_default_str();
  app->add_flag("--repair-no-topology", a->repair_no_topology,
                "Sliver repair: relocate nodes only (no flips, no edge collapses)");
  app->add_flag("--quality-report", a->quality_report,
                "Also print (and with --json write) the per-element report of `voxmesh quality`: "
                "radius and aspect ratios per label, histograms, the worst elements");
  app->add_option("--worst", a->worst, "--quality-report: how many of the worst elements to list")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app->add_option("--smooth-max-dihedral", a->smooth_max_dihedral,
                  "Smoothing guard: no move leaves a tet above max(this, its largest dihedral "
                  "angle before), degrees in (90, 180]")
      ->capture_default_str();
  app->add_option("--shift", a->shift,
                  "Node shift factor S in [0, 0.3] at surface and interfaces (up to 0.49 with "
                  "--improve, which untangles what S > 1/3 inverts)")
      ->capture_default_str();
  app->add_option("--shift-surface", a->shift_surface,
                  "Shift factor at nodes touching background (default: --shift)");
  app->add_option("--shift-interfaces", a->shift_interfaces,
                  "Shift factor at nodes between tissues only (default: --shift)");
  auto* ras = app->add_flag("--ras", a->ras, "Write RAS coordinates (x, y negated) instead of LPS");
  app->add_flag("--lps", "Write LPS coordinates (the default, ITK's physical space)")
      ->excludes(ras);
  app->add_flag("--ascii", a->ascii, "ASCII instead of binary for .msh and .vtk");
  app->add_option("--msh-version", a->msh_version, "Gmsh format version: 2.2 or 4.1")
      ->check(CLI::IsMember({"2.2", "4.1"}))
      ->capture_default_str();
  app->add_flag("--vista-hex-offset", a->vista_hex_offset,
                "Vista: add 100 to hexahedron labels (vgrid convention)");
  app->add_flag("--check", a->check, "Run the conformity check on the mesh (exit 4 if it fails)");
  app->add_option("--renumber", a->renumber,
                  "Node numbering: keep (slice order) or rcm (reverse Cuthill-McKee)")
      ->check(CLI::IsMember({"keep", "rcm"}))
      ->capture_default_str();
  app->add_option("--target-min-dihedral", a->target_min_dihedral,
                  "Quality target: smallest tet dihedral angle in degrees (exit 4 if missed)");
  app->add_option("--target-min-sj", a->target_min_sj,
                  "Quality target: smallest hex scaled Jacobian (exit 4 if missed)");
  auto* improve = app->add_flag(
      "--improve", a->improve,
      "Run the mesh optimiser (as 'voxmesh improve') on the mesh: untangle, improve shape; "
      "boundary and interface nodes fixed unless --smooth-surface");
  app->add_flag("--smooth-surface", a->smooth_surface,
                "With --improve: surface and interface nodes slide onto smooth surfaces of the "
                "labels (smoothed signed distances of the image)")
      ->needs(improve);
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  add_frame_option(app, &a->frame);
  app->add_option("--names", a->names,
                  "Tissue names: LABEL=NAME,... or a label table (ITK-SNAP .txt or JSON "
                  "{\"1\": \"scalp\"}); element sets / physical groups take them");
  auto* separate_all =
      app->add_flag("--separate-all", a->separate_all,
                    "Duplicate the nodes on every interface: each label its own part (contact)");
  app->add_option("--separate", a->separate,
                  "Duplicate the nodes between these label pairs (A:B, comma separated)")
      ->delimiter(',')
      ->excludes(separate_all);
  app->add_flag("--msh-surfaces", a->msh_surfaces,
                ".msh: also write boundary and interface faces, tag 1000 + label (SimNIBS)");
  set_help_footer(app, "voxmesh mesh head.nii.gz -o head.msh --element tet5 --json report.json");
  return {app, [a, app, &global] {
            a->given = {app->count("--ascii") > 0, app->count("--msh-version") > 0,
                        app->count("--vista-hex-offset") > 0};
            return run_mesh(*a, global);
          }};
}

}  // namespace voxmesh::cli
