#include "report_json.h"

#include <cmath>
#include <cstdio>

namespace voxmesh::cli {

// Dihedral angles are a tetrahedron metric and the scaled Jacobian a hexahedron one here:
// the library fills the other with a neutral value (0, 1) that must not read as measured.
nlohmann::json quality_json(const quality::QualityStats& s) {
  const bool tets = s.tets > 0;
  const bool hexes = s.hexes > 0;
  auto measured = [](bool applies, double value) {
    return applies ? nlohmann::json(value) : nlohmann::json(nullptr);
  };
  return {{"label", s.label},
          {"tets", s.tets},
          {"hexes", s.hexes},
          {"other_cells", s.other_cells},
          {"volume_mm3", s.volume},
          {"min_cell_volume_mm3", s.min_volume},
          {"max_cell_volume_mm3", s.max_volume},
          {"min_dihedral_deg", measured(tets, s.min_dihedral_deg)},
          {"max_dihedral_deg", measured(tets, s.max_dihedral_deg)},
          {"min_scaled_jacobian_corner", measured(hexes, s.min_scaled_jacobian_corner)},
          {"min_scaled_jacobian_gauss", measured(hexes, s.min_scaled_jacobian_gauss)},
          {"inverted", s.inverted},
          {"min_dihedral_histogram_10deg",
           tets ? nlohmann::json(s.min_dihedral_histogram) : nlohmann::json(nullptr)}};
}

nlohmann::json conformity_json(const validate::ConformityReport& r) {
  nlohmann::json findings = nlohmann::json::array();
  for (const validate::Finding& f : r.findings) findings.push_back(finding_json(f));
  return {{"ok", r.ok()},
          {"faces", r.faces},
          {"boundary_faces", r.boundary_faces},
          {"invalid_node_ids", r.invalid_node_ids},
          {"degenerate_cells", r.degenerate_cells},
          {"overshared_faces", r.overshared_faces},
          {"misoriented_faces", r.misoriented_faces},
          {"boundary_faces_inside", r.boundary_faces_inside},
          {"unused_nodes", r.unused_nodes},
          {"duplicate_nodes", r.duplicate_nodes},
          {"nonfinite_nodes", r.nonfinite_nodes},
          {"problems", r.problems()},
          {"findings", findings}};
}

nlohmann::json finding_json(const validate::Finding& f) {
  nlohmann::json first = nlohmann::json::array();
  for (const validate::Offender& o : f.first) {
    // JSON has no NaN: non-finite coordinates are written as null.
    nlohmann::json position = nlohmann::json::array();
    for (double x : o.position) position.push_back(std::isfinite(x) ? nlohmann::json(x) : nullptr);
    first.push_back({{"id", o.id}, {"position", position}});
  }
  return {
      {"key", f.key}, {"count", f.count}, {"kind", f.cells ? "cell" : "node"}, {"first", first}};
}

nlohmann::json snapshot_json(const optimize::QualitySnapshot& s, double voxel_mm) {
  nlohmann::json j = {{"cells", s.cells},
                      {"hexes", s.hexes},
                      {"tets", s.tets},
                      {"inverted_cells", s.inverted_cells},
                      {"inverted_corners", s.inverted_corners},
                      {"inverted_gauss_points", s.inverted_gauss_points},
                      {"below_targets", s.below_targets},
                      {"held_nodes", s.held_nodes},
                      {"surface_distance_mean_mm", s.surface_distance_mean},
                      {"surface_distance_max_mm", s.surface_distance_max}};
  if (s.hexes > 0) {
    j["scaled_jacobian"] = {
        {"min", s.min_scaled_jacobian}, {"p1", s.p1_scaled_jacobian}, {"p5", s.p5_scaled_jacobian}};
  }
  if (s.tets > 0) j["min_dihedral_deg"] = s.min_dihedral_deg;
  if (voxel_mm > 0) {
    j["surface_distance_mean_voxels"] = s.surface_distance_mean / voxel_mm;
    j["surface_distance_max_voxels"] = s.surface_distance_max / voxel_mm;
  }
  return j;
}

nlohmann::json optimize_report_json(const optimize::OptimizeReport& r, double voxel_mm) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& st : r.stages) {
    stages.push_back({{"name", st.name},
                      {"iterations", st.iterations},
                      {"seconds", st.seconds},
                      {"initial_cost", st.initial_cost},
                      {"final_cost", st.final_cost},
                      {"termination", st.termination}});
  }
  return {{"outcome", optimize::optimize_outcome_name(r.outcome)},
          {"before", snapshot_json(r.before, voxel_mm)},
          {"after", snapshot_json(r.after, voxel_mm)},
          {"free_nodes", r.free_nodes},
          {"problem_cells", r.problem_cells},
          {"rounds", r.rounds},
          {"stages", stages},
          {"notes", r.notes},
          {"seconds", r.seconds}};
}

void print_optimize_report(const optimize::OptimizeReport& r, double voxel_mm) {
  const auto& b = r.before;
  const auto& a = r.after;
  auto row = [](const char* name, long long x, long long y) {
    std::printf("  %-32s %12lld %12lld\n", name, x, y);
  };
  auto rowf = [](const char* name, double x, double y) {
    std::printf("  %-32s %12.4f %12.4f\n", name, x, y);
  };
  std::printf("  %-32s %12s %12s\n", "", "before", "after");
  row("inverted elements", b.inverted_cells, a.inverted_cells);
  row("inverted corners", b.inverted_corners, a.inverted_corners);
  if (b.hexes > 0) row("inverted Gauss points", b.inverted_gauss_points, a.inverted_gauss_points);
  if (b.hexes > 0) {
    rowf("hex scaled Jacobian min", b.min_scaled_jacobian, a.min_scaled_jacobian);
    rowf("hex scaled Jacobian 1 %", b.p1_scaled_jacobian, a.p1_scaled_jacobian);
    rowf("hex scaled Jacobian 5 %", b.p5_scaled_jacobian, a.p5_scaled_jacobian);
  }
  if (b.tets > 0) rowf("tet min dihedral (deg)", b.min_dihedral_deg, a.min_dihedral_deg);
  row("elements below targets", b.below_targets, a.below_targets);
  if (b.held_nodes > 0 || a.held_nodes > 0) {
    row("held nodes", b.held_nodes, a.held_nodes);
    rowf("surface distance mean (mm)", b.surface_distance_mean, a.surface_distance_mean);
    rowf("surface distance max (mm)", b.surface_distance_max, a.surface_distance_max);
    if (voxel_mm > 0) {
      rowf("surface distance mean (voxels)", b.surface_distance_mean / voxel_mm,
           a.surface_distance_mean / voxel_mm);
      rowf("surface distance max (voxels)", b.surface_distance_max / voxel_mm,
           a.surface_distance_max / voxel_mm);
    }
  }
  std::printf("free nodes %lld, elements with residuals %lld, rounds %d\n",
              static_cast<long long>(r.free_nodes), static_cast<long long>(r.problem_cells),
              r.rounds);
  for (const auto& st : r.stages) {
    std::printf("  stage %-9s %4d iterations %8.3fs  cost %.4g -> %.4g  %s\n", st.name.c_str(),
                st.iterations, st.seconds, st.initial_cost, st.final_cost, st.termination.c_str());
  }
  std::printf("optimiser: %s (%.3fs)\n", optimize::optimize_outcome_name(r.outcome), r.seconds);
  for (const auto& n : r.notes) std::printf("  %s\n", n.c_str());
}

nlohmann::json mesh_report_json(const MeshRunInfo& run, const pipeline::VoxelMeshReport& rep) {
  const pipeline::FinishReport& fin = rep.finish;
  nlohmann::json labels = nlohmann::json::array();
  for (const auto& s : fin.quality.per_label) labels.push_back(quality_json(s));
  nlohmann::json phases = nlohmann::json::object();
  for (const auto& [name, s] : rep.phase_seconds) phases[name] = s;
  for (const auto& [name, s] : run.cli_phases) phases["total_" + name] = s;
  const auto& shift = run.options.shift;
  nlohmann::json j = {
      {"input", run.input},
      {"output", run.output},
      {"element", run.options.octree.graded()
                      ? voxel::graded_element_name(pipeline::graded_element(run.options.element))
                      : voxel::element_type_name(run.options.element)},
      {"e_min", run.e_min},
      {"convention", image::convention_name(run.frame)},
      {"bricks", rep.bricks},
      {"nodes", rep.nodes},
      {"elements", rep.cells},
      {"bandwidth", fin.bandwidth},
      {"renumbering",
       {{"method", pipeline::renumbering_name(run.options.renumbering)},
        {"bandwidth_before", fin.bandwidth_before}}},
      {"shift",
       {{"surface_factor", shift.surface_factor},
        {"interface_factor", shift.interface_factor},
        {"surface_nodes", rep.shift.surface_nodes_shifted},
        {"interface_nodes", rep.shift.interface_nodes_shifted},
        {"max_displacement_voxels", rep.shift.max_displacement},
        {"nodes_put_back", fin.nodes_repaired},
        {"nodes_put_back_hex_faces", rep.flatten.nodes_put_back},
        {"flatten_rounds", rep.flatten.rounds}}},
      {"outcome", pipeline::outcome_name(fin.outcome)},
      {"missed", fin.missed},
      {"targets",
       {{"min_dihedral_deg", run.options.targets.min_dihedral_deg},
        {"min_scaled_jacobian", run.options.targets.min_scaled_jacobian}}},
      {"quality",
       {{"all_valid", fin.quality.all_valid()},
        {"repair_rounds", fin.repair_rounds},
        {"total", quality_json(fin.quality.total)}}},
      {"labels", labels},
      {"seconds", phases},
      {"peak_memory_bytes", run.peak_memory_bytes}};
  if (rep.octree) {
    j["octree"] = {{"max_level", run.options.octree.max_level},
                   {"boundary_layers", run.options.octree.boundary_layers},
                   {"cells_by_level", rep.octree->cells_by_level},
                   {"bricks_fine_by_boundary_layers", rep.octree->fine_by_boundary_layers},
                   {"plain_cells", rep.graded.plain_cells},
                   {"transition_cells", rep.graded.transition_cells},
                   {"tets", rep.graded.tets},
                   {"pyramids", rep.graded.pyramids},
                   {"hexes", rep.graded.hexes}};
  }
  if (rep.marching && run.options.marching) {
    const boundary::MarchingReport& m = rep.marching->report;
    j["boundary"] = "marching";
    j["marching"] = {{"snap", run.options.marching->marching.snap},
                     {"sigma_voxels", run.options.marching->sigma_voxels},
                     {"background_tets", rep.marching->background_tets},
                     {"label_pairs", rep.marching->label_pairs},
                     {"centre_cells", rep.marching->centre_cells},
                     {"separation_conflicts", rep.marching->separation_conflicts},
                     {"tets_by_labels", std::vector<std::int64_t>(m.tets_by_labels.begin() + 1,
                                                                  m.tets_by_labels.end())},
                     {"cut_edges", m.cut_edges},
                     {"warped_nodes", m.warped_nodes},
                     {"snapped_cuts", m.snapped_cuts},
                     {"clamped_cuts", m.clamped_cuts},
                     {"face_points", m.face_points},
                     {"cell_points", m.cell_points},
                     {"cone_tets", m.cone_tets},
                     {"prism_fallbacks", m.prism_fallbacks},
                     {"degenerate_tets", m.degenerate_tets}};
  } else {
    j["boundary"] = run.options.shift.enabled() ? "shift" : "staircase";
  }
  if (rep.smoothing) {
    const boundary::BoundarySmoothingReport& sm = *rep.smoothing;
    nlohmann::json volumes = nlohmann::json::array();
    for (const auto& v : sm.volumes) {
      volumes.push_back(
          {{"label", v.label}, {"before_mm3", v.before_mm3}, {"after_mm3", v.after_mm3}});
    }
    j["smoothing"] = {{"iterations", sm.iterations},
                      {"lambda", sm.lambda},
                      {"mu", sm.mu},
                      {"min_dihedral_bound_deg", run.options.smoothing.min_dihedral_deg},
                      {"max_dihedral_bound_deg", run.options.smoothing.max_dihedral_deg},
                      {"surface_nodes", sm.surface_nodes},
                      {"curve_nodes", sm.curve_nodes},
                      {"border_nodes", sm.border_nodes},
                      {"fixed_nodes", sm.fixed_nodes},
                      {"moves", sm.moves},
                      {"shortened_moves", sm.shortened_moves},
                      {"refused_moves", sm.refused_moves},
                      {"mean_displacement_mm", sm.mean_displacement_mm},
                      {"max_displacement_mm", sm.max_displacement_mm},
                      {"min_dihedral_before_deg", sm.min_dihedral_before_deg},
                      {"min_dihedral_after_deg", sm.min_dihedral_after_deg},
                      {"max_volume_change", sm.max_volume_change},
                      {"volumes", volumes},
                      {"seconds", sm.seconds}};
  } else {
    j["smoothing"] = nullptr;
  }
  if (rep.sliver_repair) {
    const boundary::SliverRepairReport& sr = *rep.sliver_repair;
    j["sliver_repair"] = {{"below_deg", sr.below_deg},
                          {"bad_before", sr.bad_before},
                          {"bad_after", sr.bad_after},
                          {"bad_fixed", sr.bad_fixed},
                          {"min_dihedral_before_deg", sr.min_dihedral_before_deg},
                          {"min_dihedral_after_deg", sr.min_dihedral_after_deg},
                          {"interior_moves", sr.interior_moves},
                          {"surface_moves", sr.surface_moves},
                          {"curve_moves", sr.curve_moves},
                          {"flips_2_3", sr.flips_2_3},
                          {"edge_removals", sr.edge_removals},
                          {"collapses", sr.collapses},
                          {"off_surface_moves", sr.off_surface_moves},
                          {"passes", sr.passes},
                          {"seconds", sr.seconds}};
  } else {
    j["sliver_repair"] = nullptr;
  }
  if (rep.improve && run.options.improve) {
    nlohmann::json imp = optimize_report_json(rep.improve->report, run.voxel_mm);
    imp["smooth_surface"] = run.options.improve->smooth_surface;
    imp["region"] = optimize::region_name(run.options.improve->optimize.region);
    imp["rings"] = run.options.improve->optimize.rings;
    imp["target_scaled_jacobian"] = run.options.improve->optimize.target_scaled_jacobian;
    imp["target_dihedral_deg"] = run.options.improve->optimize.target_dihedral_deg;
    imp["nodes"] = {{"free", rep.improve->free_nodes},
                    {"held", rep.improve->held_nodes},
                    {"fixed", rep.improve->fixed_nodes}};
    imp["warnings"] = rep.improve->warnings;
    j["improve"] = std::move(imp);
  } else {
    j["improve"] = nullptr;
  }
  return j;
}

void print_quality_table(const quality::QualityReport& q) {
  std::printf("%6s %11s %11s %15s %12s %12s %9s %9s %8s %8s\n", "label", "tets", "hexes",
              "volume mm^3", "min vol", "max vol", "min dih", "max dih", "SJ corn", "SJ gauss");
  auto row = [](const quality::QualityStats& s, const char* name) {
    char label[16];
    if (name) {
      std::snprintf(label, sizeof label, "%s", name);
    } else {
      std::snprintf(label, sizeof label, "%u", s.label);
    }
    // "-" where the metric does not apply (no tets: dihedral; no hexes: scaled Jacobian).
    auto cell = [](bool applies, int width, const char* format, double value) {
      char text[32];
      if (applies) {
        std::snprintf(text, sizeof text, format, value);
      } else {
        std::snprintf(text, sizeof text, "-");
      }
      std::printf(" %*s", width, text);
    };
    std::printf("%6s %11lld %11lld %15.6g %12.4g %12.4g", label, static_cast<long long>(s.tets),
                static_cast<long long>(s.hexes), s.volume, s.min_volume, s.max_volume);
    cell(s.tets > 0, 9, "%.2f", s.min_dihedral_deg);
    cell(s.tets > 0, 9, "%.2f", s.max_dihedral_deg);
    cell(s.hexes > 0, 8, "%.3f", s.min_scaled_jacobian_corner);
    cell(s.hexes > 0, 8, "%.3f", s.min_scaled_jacobian_gauss);
    std::printf("\n");
  };
  for (const auto& s : q.per_label) row(s, nullptr);
  row(q.total, "all");
  if (q.total.tets > 0) {
    std::printf("tets by smallest dihedral angle:");
    for (int b = 0; b < quality::QualityStats::kDihedralBins; ++b) {
      const std::int64_t n = q.total.min_dihedral_histogram[static_cast<std::size_t>(b)];
      if (n > 0) std::printf(" [%d,%d) %lld", 10 * b, 10 * (b + 1), static_cast<long long>(n));
    }
    std::printf("\n");
  }
}

}  // namespace voxmesh::cli
