// voxmesh mesh IMAGE -o OUT: the generic voxel path.
#include <cstdio>
#include <optional>
#include <sstream>

#include "cli_common.h"
#include "report_json.h"
#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/image/label_ops.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::cli {

namespace {

struct MeshArgs {
  std::string image;
  std::string output;
  std::string element = "hex";
  int e_min = 1;
  std::vector<int> keep, drop;
  std::vector<std::string> merge;
  double shift = 0;
  std::optional<double> shift_surface, shift_interfaces;  // unset: take --shift
  bool ras = false;
  bool ascii = false;
  std::string msh_version = "2.2";
  bool vista_hex_offset = false;
  bool check = false;
  std::string json;
};

Result<Label> parse_label(int v, const char* what) {
  if (v < 0 || v > kMaxLabel) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        std::string(what) + ": label " + std::to_string(v) + " is outside 0..65535");
  }
  return static_cast<Label>(v);
}

Result<image::LabelSelection> make_selection(const MeshArgs& a) {
  image::LabelSelection sel;
  for (int v : a.keep) {
    auto l = parse_label(v, "--labels");
    if (!l) return l.status();
    sel.keep.push_back(*l);
  }
  for (int v : a.drop) {
    auto l = parse_label(v, "--drop");
    if (!l) return l.status();
    sel.drop.push_back(*l);
  }
  for (const auto& m : a.merge) {
    int from = -1, to = -1;
    char colon = 0, extra = 0;
    std::istringstream is(m);
    if (!(is >> from >> colon >> to) || colon != ':' || (is >> extra)) {
      return Status::error(ErrorCode::kInvalidArgument, "--merge expects FROM:TO, got '" + m + "'");
    }
    auto f = parse_label(from, "--merge");
    if (!f) return f.status();
    auto t = parse_label(to, "--merge");
    if (!t) return t.status();
    sel.merge.emplace_back(*f, *t);
  }
  VOXMESH_RETURN_IF_ERROR(sel.validate());
  return sel;
}

int run_mesh(const MeshArgs& a, const GlobalOptions& global) {
  PhaseTimer timer;
  // Options first: a typo must not cost a long image read.
  pipeline::VoxelMeshOptions options;
  auto element = voxel::parse_element_type(a.element);
  if (!element) return report_error(element.status());
  options.element = *element;
  options.bricks.e_min = a.e_min;
  options.shift.surface_factor = a.shift_surface.value_or(a.shift);
  options.shift.interface_factor = a.shift_interfaces.value_or(a.shift);
  // The mesh stays in LPS; the writer converts the points and records the frame.
  const image::Convention frame = a.ras ? image::Convention::kRas : image::Convention::kLps;
  if (auto s = options.validate(); !s) return report_error(s);
  auto selection = make_selection(a);
  if (!selection) return report_error(selection.status());
  io::MeshWriteOptions write_options;
  write_options.binary = !a.ascii;
  write_options.gmsh_version = a.msh_version == "4.1" ? io::GmshVersion::k41 : io::GmshVersion::k22;
  write_options.vista_hex_label_offset = a.vista_hex_offset;
  write_options.frame = frame;
  // A bad output name is a usage error here (exit 2), caught before the image is read.
  if (auto s = io::check_mesh_output_path(a.output, /*dimension=*/3); !s) {
    return report_error(Status::error(ErrorCode::kInvalidArgument, s.message()));
  }

  auto image = io::read_label_image(a.image);
  if (!image) return report_error(image.status());
  if (auto s = image::apply_label_selection(*selection, *image); !s) return report_error(s);
  for (int d = 0; d < 3; ++d)
    write_options.vista_voxel[d] = image->geometry().spacing()[d] * a.e_min;
  timer.lap("read");

  auto result = pipeline::mesh_label_image(*image, options, make_progress(global));
  if (!result) return report_error(result.status());
  timer.lap("mesh");
  const auto& mesh = result->mesh;
  const auto& rep = result->report;

  validate::ConformityReport conformity;
  if (a.check) {
    conformity = validate::check_conformity(mesh);
    timer.lap("check");
  }
  if (auto s = io::write_mesh(mesh, a.output, write_options); !s) return report_error(s);
  timer.lap("write");

  // Summary.
  std::printf("voxmesh mesh %s -> %s\n", a.image.c_str(), a.output.c_str());
  std::printf("element %s, e_min %d, %s coordinates (mm)\n",
              voxel::element_type_name(options.element), a.e_min, image::convention_name(frame));
  std::printf("bricks %lld, nodes %lld, elements %lld, bandwidth %lld\n",
              static_cast<long long>(rep.bricks), static_cast<long long>(rep.nodes),
              static_cast<long long>(rep.cells), static_cast<long long>(rep.bandwidth));
  if (options.shift.enabled()) {
    std::printf(
        "node shift: surface S=%.3g (%lld nodes), interfaces S=%.3g (%lld nodes), max move %.3f "
        "voxels",
        options.shift.surface_factor, static_cast<long long>(rep.shift.surface_nodes_shifted),
        options.shift.interface_factor, static_cast<long long>(rep.shift.interface_nodes_shifted),
        rep.shift.max_displacement);
    std::printf(", %lld put back for validity, %lld to flatten hex faces\n",
                static_cast<long long>(rep.nodes_unshifted_for_validity),
                static_cast<long long>(rep.nodes_unshifted_for_split));
  }
  print_quality_table(rep.quality);
  std::printf(
      "all elements valid: %s (positive volume%s)\n", rep.quality.all_valid() ? "yes" : "NO",
      options.element == voxel::ElementType::kHex ? ", Jacobian > 0 at corners and Gauss points"
                                                  : "");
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
  std::printf("\npeak memory %s (%.1f bytes per element)\n",
              format_bytes(static_cast<double>(peak)).c_str(),
              rep.cells ? static_cast<double>(peak) / rep.cells : 0.0);

  if (!a.json.empty()) {
    nlohmann::json labels = nlohmann::json::array();
    for (const auto& s : rep.quality.per_label) labels.push_back(quality_json(s));
    nlohmann::json phases = nlohmann::json::object();
    for (const auto& [name, s] : rep.phase_seconds) phases[name] = s;
    for (const auto& [name, s] : timer.phases()) phases["total_" + name] = s;
    nlohmann::json j = {
        {"input", a.image},
        {"output", a.output},
        {"element", voxel::element_type_name(options.element)},
        {"e_min", a.e_min},
        {"convention", image::convention_name(frame)},
        {"bricks", rep.bricks},
        {"nodes", rep.nodes},
        {"elements", rep.cells},
        {"bandwidth", rep.bandwidth},
        {"shift",
         {{"surface_factor", options.shift.surface_factor},
          {"interface_factor", options.shift.interface_factor},
          {"surface_nodes", rep.shift.surface_nodes_shifted},
          {"interface_nodes", rep.shift.interface_nodes_shifted},
          {"max_displacement_voxels", rep.shift.max_displacement},
          {"nodes_put_back", rep.nodes_unshifted_for_validity},
          {"nodes_put_back_hex_faces", rep.nodes_unshifted_for_split}}},
        {"quality",
         {{"all_valid", rep.quality.all_valid()}, {"total", quality_json(rep.quality.total)}}},
        {"labels", labels},
        {"seconds", phases},
        {"peak_memory_bytes", peak}};
    if (a.check) j["conformity"] = conformity_json(conformity);
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  if (a.check && !conformity.ok()) return kExitQuality;
  return kExitOk;
}

}  // namespace

Command add_mesh_command(CLI::App& root, const GlobalOptions& global) {
  auto a = std::make_shared<MeshArgs>();
  CLI::App* app = root.add_subcommand("mesh", "Mesh a label image into hexahedra or tetrahedra");
  app->add_option("image", a->image, "Label image (.nii .nii.gz .nrrd .nhdr .mha .mhd .hdr .v)")
      ->required();
  app->add_option("-o,--output", a->output, "Output mesh (.vtu .vtk .msh .inp .mesh .v)")
      ->required();
  app->add_option("--element", a->element, "hex, tet5 or tet6")
      ->check(CLI::IsMember({"hex", "tet5", "tet6"}))
      ->capture_default_str();
  app->add_option("--emin", a->e_min, "Brick edge in voxels (>= 1)")->capture_default_str();
  app->add_option("--labels", a->keep, "Mesh only these labels (comma separated)")->delimiter(',');
  app->add_option("--drop", a->drop, "Do not mesh these labels (comma separated)")->delimiter(',');
  app->add_option("--merge", a->merge,
                  "Merge label FROM into TO before meshing (FROM:TO, repeatable)")
      ->delimiter(',');
  app->add_option("--shift", a->shift, "Node shift factor S in [0, 0.3] at surface and interfaces")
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
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  return {app, [a, &global] { return run_mesh(*a, global); }};
}

}  // namespace voxmesh::cli
