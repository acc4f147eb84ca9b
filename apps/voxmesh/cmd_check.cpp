// voxmesh check MESH: the project's own invariant checks on any mesh it can read. Every
// failed check says why, in the text as in the JSON: the count, and the ids and
// positions of the first offending nodes or cells.
#include <cmath>
#include <cstdio>
#include <map>

#include "cli_common.h"
#include "cli_label_selection.h"
#include "report_json.h"
#include "voxmesh/image/label_ops.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/validate/offenders.h"

namespace voxmesh::cli {

namespace {

struct CheckArgs {
  std::string mesh;
  std::string image;
  LabelSelectionArgs selection;
  bool ras = false;
  bool centroids = false;
  double volume_tol = 1e-6;
  std::vector<double> sphere_radii;
  std::string json;
  std::string frame;  // --frame for --image: "", "sform" or "qform"
};

// The cells of the highest dimension (what is checked), on all the file's nodes so that
// node ids stay the file's; `file_cell[c]` is the read mesh's id of checked cell c.
struct CheckedCells {
  mesh::Mesh mesh;
  std::vector<std::int64_t> file_cell;
  std::map<std::string, std::int64_t> others;  // cells not checked, by type name
};

CheckedCells top_dimension_cells(mesh::Mesh&& read, std::map<std::string, std::int64_t> skipped) {
  CheckedCells out;
  out.others = std::move(skipped);
  const int dim = read.dimension();
  bool all_top = true;
  for (std::int64_t c = 0; c < read.num_cells() && all_top; ++c) {
    all_top = mesh::cell_dimension(read.cell_type(c)) == dim;
  }
  if (all_top) {
    out.file_cell.resize(static_cast<std::size_t>(read.num_cells()));
    for (std::int64_t c = 0; c < read.num_cells(); ++c) out.file_cell[c] = c;
    out.mesh = std::move(read);
    return out;
  }
  out.mesh.points = std::move(read.points);
  out.mesh.point_data = std::move(read.point_data);
  for (std::int64_t c = 0; c < read.num_cells(); ++c) {
    const mesh::CellType t = read.cell_type(c);
    if (mesh::cell_dimension(t) != dim) {
      ++out.others[mesh::cell_type_name(t)];
      continue;
    }
    out.mesh.add_cell(t, read.cell_nodes(c), read.labels[c]);
    out.file_cell.push_back(c);
  }
  return out;  // cell attributes are not needed by any check
}

// Offenders with cell ids of the file (nodes keep theirs).
std::vector<validate::Offender> in_file_ids(std::vector<validate::Offender> first, bool cells,
                                            const CheckedCells& checked) {
  if (cells) {
    for (validate::Offender& o : first) o.id = checked.file_cell[static_cast<std::size_t>(o.id)];
  }
  return first;
}

void print_offenders(const validate::Finding& f) {
  for (const validate::Offender& o : f.first) {
    std::printf("    %s\n", validate::describe(o, f.cells).c_str());
  }
  const auto shown = static_cast<std::int64_t>(f.first.size());
  if (f.count > shown) {
    std::printf("    ... %lld in all\n", static_cast<long long>(f.count));
  }
}

validate::Finding cell_finding(const mesh::Mesh& m, const char* key, const std::string& what,
                               std::int64_t count, std::vector<std::int64_t> ids,
                               const CheckedCells& checked) {
  validate::Finding f{key, std::to_string(count) + " " + what, count, true, {}};
  f.first = in_file_ids(validate::first_offenders(m, std::move(ids), true), true, checked);
  return f;
}

int run_check(const CheckArgs& a) {
  // Options first: a typo must not cost a long read.
  auto selection = parse_label_selection(a.selection);
  if (!selection) return report_error(selection.status());
  const bool selects =
      !selection->keep.empty() || !selection->drop.empty() || !selection->merge.empty();
  if (selects && a.image.empty()) {
    return report_error(Status::error(ErrorCode::kInvalidArgument,
                                      "--labels, --drop and --merge select labels of --image; "
                                      "give --image"));
  }
  if (auto s = check_outputs({{"input", a.mesh}, {"--image", a.image}}, {{"--json", a.json}}); !s) {
    return report_error(s);
  }
  if (a.centroids && a.image.empty()) warn("--centroids does nothing without --image");
  io::ReadMeshOptions read_options;
  if (a.ras) read_options.frame = image::Convention::kRas;
  read_options.skip_foreign_cells = true;  // mixed-dimension files: reported, not refused
  auto read = io::read_mesh_with_frame(a.mesh, read_options);
  if (!read) return report_error(read.status());
  for (const std::string& w : read->warnings)
    std::fprintf(stderr, "voxmesh: warning: %s\n", w.c_str());
  const std::int64_t file_nodes = read->mesh.num_points();
  const std::int64_t file_cells = read->mesh.num_cells();
  const CheckedCells checked =
      top_dimension_cells(std::move(read->mesh), std::move(read->skipped_cells));
  const mesh::Mesh* mesh = &checked.mesh;  // LPS from here on
  validate::ConformityReport conformity = validate::check_conformity(*mesh);
  for (validate::Finding& f : conformity.findings) f.first = in_file_ids(f.first, f.cells, checked);
  // Geometry of non-finite points means nothing: quality is measured on finite meshes only.
  const bool finite = conformity.nonfinite_nodes == 0;
  const auto quality = finite ? quality::measure_quality(*mesh) : quality::QualityReport{};
  validate::Finding inverted{"inverted_cells", "", 0, true, {}};
  if (finite && !quality.all_valid()) {
    inverted = cell_finding(*mesh, "inverted_cells", "cells have a non-positive volume or Jacobian",
                            quality.total.inverted, quality::find_invalid_cells(*mesh), checked);
  }
  bool ok = conformity.ok() && quality.all_valid();
  std::printf("mesh %s: %lld nodes, %lld cells\n", a.mesh.c_str(),
              static_cast<long long>(file_nodes), static_cast<long long>(file_cells));
  nlohmann::json not_checked = nlohmann::json::object();
  if (!checked.others.empty()) {
    std::printf("checked: the %lld cells of dimension %d; not checked:",
                static_cast<long long>(mesh->num_cells()), mesh->dimension());
    for (const auto& [type, n] : checked.others) {
      std::printf(" %lld %s", static_cast<long long>(n), type.c_str());
      not_checked[type] = n;
    }
    std::printf("\n");
  }
  const char* frame_source = a.ras ? "from --ras" : read->recorded_frame ? "recorded" : "no record";
  std::printf("frame: %s (%s)\n", image::convention_name(read->frame), frame_source);
  if (a.ras && read->recorded_frame && *read->recorded_frame != read->frame) {
    std::fprintf(stderr, "voxmesh: warning: %s records frame %s; --ras overrides it\n",
                 a.mesh.c_str(), image::convention_name(*read->recorded_frame));
  }
  if (finite) {
    print_quality_table(quality);
    std::printf("valid elements: %s (%lld inverted)\n", quality.all_valid() ? "ok" : "FAILED",
                static_cast<long long>(quality.total.inverted));
    if (inverted.count) print_offenders(inverted);
  } else {
    std::printf("valid elements: not measured (non-finite coordinates)\n");
  }
  std::printf("conformity: %s (%lld faces, %lld on the boundary)\n",
              conformity.ok() ? "ok" : "FAILED", static_cast<long long>(conformity.faces),
              static_cast<long long>(conformity.boundary_faces));
  for (const validate::Finding& f : conformity.findings) {
    std::printf("  %s\n", f.description.c_str());
    print_offenders(f);
  }
  nlohmann::json j = {{"mesh", a.mesh},
                      {"nodes", file_nodes},
                      {"cells", file_cells},
                      {"checked_cells", mesh->num_cells()},
                      {"not_checked", not_checked},
                      {"frame", image::convention_name(read->frame)},
                      {"conformity", conformity_json(conformity)},
                      {"quality", quality_json(quality.total)},
                      {"inverted_cells", finding_json(inverted)}};

  if (!a.image.empty()) {
    io::ImageReadReport read_report;
    auto image = read_label_image_cli(a.image, a.frame, &read_report);
    if (!image) return report_error(image.status());
    std::printf("image %s placed by its %s\n", a.image.c_str(),
                io::frame_source_name(read_report.frame));
    j["image_placed_by"] = io::frame_source_name(read_report.frame);
    if (selects) {
      if (auto s = apply_label_selection_with_warnings(*selection, *image); !s) {
        return report_error(s);
      }
    }
    nlohmann::json vols = nlohmann::json::array();
    std::printf("%6s %16s %16s %12s\n", "label", "mesh mm^3", "image mm^3", "rel. error");
    for (const auto& [label, v] : validate::compare_label_volumes(*mesh, *image)) {
      const double rel = v.image > 0 ? (v.mesh - v.image) / v.image : (v.mesh > 0 ? 1.0 : 0.0);
      const bool good = std::abs(rel) <= a.volume_tol;
      ok &= good;
      std::printf("%6u %16.6f %16.6f %12.3e%s\n", label, v.mesh, v.image, rel,
                  good           ? ""
                  : v.image == 0 ? "  FAILED: label not in the image"
                  : v.mesh == 0  ? "  FAILED: label not in the mesh"
                                 : "  FAILED: beyond --volume-tol");
      vols.push_back({{"label", label},
                      {"mesh_mm3", v.mesh},
                      {"image_mm3", v.image},
                      {"relative_error", rel},
                      {"ok", good}});
    }
    j["volumes"] = vols;
    j["volume_tol"] = a.volume_tol;
    if (a.centroids) {
      const auto c = validate::check_centroid_labels(*mesh, *image);
      ok &= c.ok();
      std::printf(
          "centroids in a voxel of their own label: %s (%lld outside the image, %lld wrong "
          "label)\n",
          c.ok() ? "ok" : "FAILED", static_cast<long long>(c.outside_image),
          static_cast<long long>(c.wrong_label));
      const validate::Finding outside =
          cell_finding(*mesh, "outside_image", "centroids outside the image", c.outside_image,
                       c.first_outside, checked);
      const validate::Finding wrong =
          cell_finding(*mesh, "wrong_label", "centroids in a voxel of another label", c.wrong_label,
                       c.first_wrong_label, checked);
      for (const validate::Finding* f : {&outside, &wrong}) {
        if (f->count == 0) continue;
        std::printf("  %s\n", f->description.c_str());
        print_offenders(*f);
      }
      j["centroids"] = {{"ok", c.ok()},
                        {"outside_image", c.outside_image},
                        {"wrong_label", c.wrong_label},
                        {"first_outside", finding_json(outside)["first"]},
                        {"first_wrong_label", finding_json(wrong)["first"]}};
    }
  }
  if (!a.sphere_radii.empty() && finite) {
    const auto e =
        validate::sphere_interface_error(*mesh, Eigen::Vector3d::Zero(), a.sphere_radii, 1.0);
    std::printf(
        "sphere interface nodes %lld: distance to true radius mean %.4f mm, rms %.4f, max %.4f\n",
        static_cast<long long>(e.nodes), e.mean, e.rms, e.max);
    j["sphere_error_mm"] = {{"nodes", e.nodes}, {"mean", e.mean}, {"rms", e.rms}, {"max", e.max}};
  }
  j["ok"] = ok;
  if (!a.json.empty()) {
    if (auto s = write_json(j, a.json); !s) return report_error(s);
  }
  std::printf("%s\n", ok ? "check passed" : "check FAILED");
  return ok ? kExitOk : kExitQuality;
}

}  // namespace

Command add_check_command(CLI::App& root, const GlobalOptions&) {
  auto a = std::make_shared<CheckArgs>();
  CLI::App* app = root.add_subcommand(
      "check",
      "Check a mesh: positive volumes/Jacobians, conformity, unused/duplicate nodes, finite "
      "coordinates, volumes; failures list the first offending ids and positions (0-based ids "
      "of the nodes and cells as read)");
  app->add_option("mesh", a->mesh,
                  "Mesh file (.vtu .vtk .v .msh .inp .mesh); in a mixed-dimension file the "
                  "cells of the highest dimension are checked and the others counted")
      ->required();
  app->add_option("--image", a->image, "Label image: compare per-label volumes");
  add_frame_option(app, &a->frame);
  add_label_selection_options(app, a->selection, "compare (applied to --image)");
  app->add_flag(
      "--centroids", a->centroids,
      "With --image: every element centroid must lie in a voxel of its label (e_min 1, unshifted)");
  app->add_flag("--ras", a->ras,
                "The mesh has RAS coordinates: for files without a frame record (the frame a "
                "file records is used otherwise; --ras overrides it)");
  app->add_option("--volume-tol", a->volume_tol, "Relative per-label volume tolerance")
      ->capture_default_str();
  app->add_option(
         "--sphere", a->sphere_radii,
         "Radii (mm) of a nested-sphere phantom centred at 0: report interface node distances")
      ->delimiter(',');
  app->add_option("--json", a->json, "Also write the report as JSON to this file");
  set_help_footer(app, "voxmesh check head.vtu --image head.nii.gz --json check.json");
  return {app, [a] { return run_check(*a); }};
}

}  // namespace voxmesh::cli
