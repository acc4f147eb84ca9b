#include "voxmesh/fit/fit_knee.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include "label_components.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/fit/structure_field.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/templates/cartilage.h"
#include "voxmesh/templates/meniscus.h"

namespace voxmesh::fit {

const std::vector<std::string>& knee_roles() {
  static const std::vector<std::string> roles = {"femur",
                                                 "tibia",
                                                 "femoral_cartilage",
                                                 "medial_tibial_cartilage",
                                                 "lateral_tibial_cartilage",
                                                 "medial_meniscus",
                                                 "lateral_meniscus"};
  return roles;
}

std::vector<KneeStructure> default_knee_map() {
  return {{"femur", 5},
          {"tibia", 6},
          {"femoral_cartilage", 1},
          {"medial_tibial_cartilage", 2},
          {"lateral_tibial_cartilage", 3},
          {"medial_meniscus", 10},
          {"lateral_meniscus", 9}};
}

namespace {

Status bad_map(const std::string& m) {
  return Status::error(ErrorCode::kInvalidArgument, "knee map: " + m);
}

int role_rank(const std::string& role) {
  const auto& roles = knee_roles();
  return static_cast<int>(std::find(roles.begin(), roles.end(), role) - roles.begin());
}

std::string known_roles() {
  std::string s;
  for (const auto& r : knee_roles()) s += (s.empty() ? "" : ", ") + r;
  return s;
}

}  // namespace

Result<std::vector<KneeStructure>> parse_knee_map(const std::string& text) {
  std::vector<KneeStructure> out;
  std::stringstream in(text);
  std::string entry;
  std::set<std::string> seen;
  while (std::getline(in, entry, ',')) {
    const auto eq = entry.find('=');
    if (entry.empty() || eq == std::string::npos)
      return bad_map("expected ROLE=LABEL, got '" + entry + "'");
    const std::string role = entry.substr(0, eq), value = entry.substr(eq + 1);
    if (role_rank(role) == static_cast<int>(knee_roles().size()))
      return bad_map("unknown structure '" + role + "' (known: " + known_roles() + ")");
    if (!seen.insert(role).second) return bad_map("structure '" + role + "' given twice");
    std::size_t used = 0;
    long label = 0;
    try {
      label = std::stol(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || label < 1 || label > 65535)
      return bad_map("label of '" + role + "' must be an integer in 1..65535, got '" + value + "'");
    out.push_back({role, static_cast<Label>(label)});
  }
  if (out.empty()) return bad_map("no structure given");
  return out;
}

Result<const templates::Template*> template_for_role(const std::vector<templates::Template>& knee,
                                                     const std::string& role) {
  for (const auto& t : knee) {
    const std::string type = templates::template_type_name(t.params);
    bool match = false;
    if (role == "femur" || role == "tibia" || role == "femoral_cartilage") {
      match = type == role;
    } else if (role == "medial_meniscus" || role == "lateral_meniscus") {
      if (const auto* m = std::get_if<templates::MeniscusParams>(&t.params)) {
        const bool medial = m->side == templates::MeniscusParams::Side::kMedial;
        match = medial == (role == "medial_meniscus");
      }
    } else if (type == "tibial_cartilage") {
      // Tibial cartilage templates have no side key: their names say it.
      const std::string side = role.substr(0, role.find('_'));
      match = t.name.find(side) != std::string::npos;
    }
    if (match) return &t;
  }
  return Status::error(ErrorCode::kInvalidArgument,
                       "fit knee: the knee file has no template for " + role);
}

nlohmann::json KneeFitReport::to_json() const {
  nlohmann::json s = nlohmann::json::array(), k = nlohmann::json::array(),
                 p = nlohmann::json::array(), f = nlohmann::json::array();
  for (const auto& r : structures) s.push_back(r.to_json());
  for (const auto& [role, why] : skipped) k.push_back({{"structure", role}, {"reason", why}});
  for (const auto& i : interpenetration) p.push_back(i.to_json());
  for (const auto& i : interpenetration_fitted) f.push_back(i.to_json());
  return {{"structures", s},
          {"skipped", k},
          {"interpenetration", p},
          {"max_penetration_mm", max_penetration_mm},
          {"interpenetration_fitted", f},
          {"max_penetration_fitted_mm", max_penetration_fitted_mm},
          {"separation", separation},
          {"second_repairs", second_repairs},
          {"seconds", seconds}};
}

namespace {

// The bone a structure lies on: its map places the structure's start and tells apart the
// structures sharing a label (fit_knee.h).
std::string parent_role(const std::string& role) {
  return role.find("femoral") != std::string::npos ? "femur" : "tibia";
}

Eigen::Vector3d node_mean(const mesh::Mesh& mesh) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::int64_t p = 0; p < mesh.num_points(); ++p)
    sum += Eigen::Vector3d(mesh.point(p)[0], mesh.point(p)[1], mesh.point(p)[2]);
  return sum / double(std::max<std::int64_t>(1, mesh.num_points()));
}

// Labels the image does not use, highest first: the working labels of shared-label parts.
std::vector<Label> unused_labels(const std::map<Label, std::int64_t>& voxels, std::size_t count) {
  std::vector<Label> out;
  for (long l = 65535; l > 0 && out.size() < count; --l) {
    const auto it = voxels.find(static_cast<Label>(l));
    if (it == voxels.end() || it->second == 0) out.push_back(static_cast<Label>(l));
  }
  return out;
}

// The name one label carries for the structures sharing it: their common "_"-separated
// suffix ("medial_tibial_cartilage", "lateral_tibial_cartilage" -> "tibial_cartilage"), or
// the names joined by "_and_" when they have none.
std::string shared_name(const std::vector<std::string>& names) {
  std::string suffix = names[0];
  for (const auto& n : names) {
    while (!suffix.empty() &&
           !(n.size() >= suffix.size() &&
             n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0 &&
             (n.size() == suffix.size() || n[n.size() - suffix.size() - 1] == '_'))) {
      const auto cut = suffix.find('_');
      suffix = cut == std::string::npos ? "" : suffix.substr(cut + 1);
    }
  }
  if (!suffix.empty()) return suffix;
  std::string joined;
  for (const auto& n : names) joined += (joined.empty() ? "" : "_and_") + n;
  return joined;
}

// The numbers a later stage (second repair, separation) is judged by, before and after.
nlohmann::json score_summary(const LabelAgreement& score, const QualitySummary& quality) {
  return {{"dice", score.dice},
          {"surface_distance_mean_mm", score.distance.mean},
          {"hex_min_sj", quality.hex_min_sj},
          {"hex_fraction_sj_05", quality.hex_fraction_sj_05},
          {"tet_min_sj", quality.tet_min_sj}};
}

// Scores the structure of `label` in `mesh` again after a later stage moved its nodes, so
// that the report's "fitted" numbers are the final mesh's; the time goes to its score.
// Returns {"before", "after"} (score_summary).
Result<nlohmann::json> rescore(const mesh::Mesh& mesh, Label label, const image::LabelImage& work,
                               const ScoreOptions& options, StructureFitReport* r) {
  const auto stage = std::chrono::steady_clock::now();
  const QualitySummary quality = summarize_quality(mesh, {label});
  auto score = score_against_label(mesh, label, work, label, options);
  if (!score) return score.status();
  nlohmann::json out = {{"before", score_summary(r->fitted_score, r->fitted_quality)},
                        {"after", score_summary(*score, quality)}};
  r->fitted_quality = quality;
  r->fitted_score = *score;
  const double seconds = seconds_since(stage);
  r->seconds.score += seconds;
  r->seconds.total += seconds;
  return out;
}

struct Planned {
  KneeStructure structure;  // label: the patient's (the value from the map)
  const templates::Template* t = nullptr;
  mesh::Mesh premesh;
  Label work_label = 0;  // its label in the working image (a part's own when shared)
};

}  // namespace

Result<KneeFit> fit_knee(const std::vector<templates::Template>& knee,
                         const image::LabelImage& patient, const std::vector<KneeStructure>& map,
                         const KneeFitOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (auto s = options.validate(); !s) return s;
  KneeFit out;
  KneeFitReport& report = out.report;

  std::map<Label, std::int64_t> voxels;
  for (Label l : patient.labels()) ++voxels[l];

  // Cartilage templates tag the bones' interface faces (premesh.h).
  std::vector<templates::Template> cartilages;
  for (const auto& t : knee)
    if (std::string(templates::template_type_name(t.params)).find("cartilage") != std::string::npos)
      cartilages.push_back(t);

  // The structures to fit, in fitting order, each with its template and pre-mesh.
  std::vector<Planned> plan;
  for (const auto& s : map) {
    auto t = template_for_role(knee, s.role);
    if (!t) return t.status();
    if (voxels[s.label] == 0) {
      const std::string why =
          "label " + std::to_string(s.label) + " has no voxel in the segmentation";
      if (!options.skip_empty)
        return Status::error(ErrorCode::kEmptyLabels, "fit knee: " + s.role + ": " + why);
      report.skipped.emplace_back(s.role, why);
      continue;
    }
    plan.push_back({s, *t, {}, s.label});
  }
  if (plan.empty()) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "fit knee: none of the structures has a voxel in the segmentation");
  }
  std::stable_sort(plan.begin(), plan.end(), [](const Planned& a, const Planned& b) {
    return role_rank(a.structure.role) < role_rank(b.structure.role);
  });
  for (auto& p : plan) {
    auto premesh = templates::mesh_template(*p.t, options.structure.mesh, cartilages);
    if (!premesh)
      return Status::error(premesh.status().code(),
                           p.structure.role + ": " + premesh.status().message());
    p.premesh = std::move(premesh->mesh);
  }

  // Labels given to several structures: each gets one connected part of the label, in a
  // working copy of the image under a label of its own; which part is decided once the
  // bone they lie on is fitted (its map carries their template centroids over).
  std::map<Label, std::vector<std::size_t>> sharing;
  for (std::size_t i = 0; i < plan.size(); ++i) sharing[plan[i].structure.label].push_back(i);
  image::LabelImage work = patient;
  std::map<Label, std::vector<LabelComponent>> parts;
  std::size_t extra = 0;
  for (const auto& [label, users] : sharing) {
    if (users.size() < 2) continue;
    auto components = label_components(patient, label);
    if (components.size() < users.size()) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "fit knee: label " + std::to_string(label) + " is given to " +
                               std::to_string(users.size()) + " structures but has only " +
                               std::to_string(components.size()) + " connected part(s)");
    }
    components.resize(users.size());
    extra += users.size();
    parts[label] = std::move(components);
  }
  std::vector<Label> free_labels = unused_labels(voxels, extra);
  // role -> its fit's map, and its registration's linear part
  std::map<std::string, std::pair<PointMapFunction, std::shared_ptr<const RegistrationTransform>>>
      maps;
  std::map<std::string, templates::Template> parent_templates;  // role -> its fitted template
  std::set<Label> assigned;

  std::vector<mesh::Mesh> fitted;
  std::vector<FittedNeighbour> fitted_fields;  // of the structures fitted so far
  for (std::size_t i = 0; i < plan.size(); ++i) {
    Planned& p = plan[i];
    const Label label = p.structure.label;
    if (parts.count(label) && !assigned.count(label)) {
      // Assign the parts to the structures sharing the label: the assignment with the
      // smallest sum of distances between each part's centroid and its structure's template
      // centroid carried over by the parent bone's map (all permutations: at most 7!).
      const auto& users = sharing[label];
      std::vector<Eigen::Vector3d> centre;
      for (std::size_t u : users) {
        const std::string parent = parent_role(plan[u].structure.role);
        if (!maps.count(parent)) {
          return Status::error(ErrorCode::kInvalidArgument,
                               "fit knee: label " + std::to_string(label) +
                                   " is shared; telling its parts apart needs the " + parent +
                                   " fitted (give it in the map)");
        }
        centre.push_back(maps[parent].first(node_mean(plan[u].premesh)));
      }
      std::vector<std::size_t> perm(users.size()), best;
      for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
      double best_cost = std::numeric_limits<double>::infinity();
      do {
        double cost = 0;
        for (std::size_t k = 0; k < perm.size(); ++k)
          cost += (parts[label][perm[k]].centroid - centre[k]).norm();
        if (cost < best_cost) best_cost = cost, best = perm;
      } while (std::next_permutation(perm.begin(), perm.end()));
      for (std::size_t k = 0; k < users.size(); ++k) {
        const Label own = free_labels.back();
        free_labels.pop_back();
        plan[users[k]].work_label = own;
        for (std::int64_t v : parts[label][best[k]].voxels) work.labels()[v] = own;
      }
      assigned.insert(label);
    }
    // Every other structure's region is excluded (its part's label once assigned, the whole
    // shared label before).
    std::vector<Label> neighbours;
    for (const auto& other : plan)
      if (other.work_label != p.work_label &&
          std::find(neighbours.begin(), neighbours.end(), other.work_label) == neighbours.end())
        neighbours.push_back(other.work_label);
    // A structure on a bone starts from the bone's map (a thin shell's own principal axes
    // say little about its pose): a cartilage from the whole map (it lies on the bone's
    // surface, which the map carries onto the patient's), a meniscus from its linear part
    // among its own starts. A bone re-made for its open ends keeps the cartilages' tags.
    FitContext context;
    context.mesher = [&](const templates::Template& t) -> Result<mesh::Mesh> {
      auto premesh = templates::mesh_template(t, options.structure.mesh, cartilages);
      if (!premesh) return premesh.status();
      return std::move(premesh->mesh);
    };
    const std::string& role = p.structure.role;
    if (role != "femur" && role != "tibia" && maps.count(parent_role(role))) {
      const auto& [parent_map, parent] = maps[parent_role(role)];
      if (role.find("cartilage") != std::string::npos && options.cartilage_with_bone) {
        const auto parent_plan = std::find_if(plan.begin(), plan.end(), [&](const Planned& q) {
          return q.structure.role == parent_role(role);
        });
        context.parent = &parent_templates.at(parent_role(role));  // with the patient's length
        context.parent_label = parent_plan->work_label;
        context.candidates.push_back({parent_role(role) + "'s linear map", parent->linear_matrix(),
                                      parent->linear_offset()});
      } else {
        context.candidates.push_back({parent_role(role) + "'s linear map", parent->linear_matrix(),
                                      parent->linear_offset()});
      }
    }
    if (options.exclude_fitted_meshes) context.fitted_neighbours = fitted_fields;
    auto fit =
        fit_structure(*p.t, &p.premesh, work, p.work_label, neighbours, options.structure, context);
    if (!fit) {
      return Status::error(fit.status().code(), p.structure.role + ": " + fit.status().message());
    }
    maps[p.structure.role] = {fit->point_map, fit->transform};
    parent_templates.emplace(p.structure.role, fit->fitted_template);
    fit->report.patient_label = label;
    if (options.exclude_fitted_meshes) {
      auto field =
          structure_surface_field(fit->mesh, p.work_label, options.separation.max_depth_mm);
      if (!field) return field.status();
      fitted_fields.push_back({p.work_label, std::move(*field)});
    }
    fitted.push_back(std::move(fit->mesh));
    report.structures.push_back(std::move(fit->report));
  }

  // A structure was repaired against the labels of the structures fitted after it: where
  // its nodes lie inside one of their fitted meshes, it is repaired once more, from where
  // it is (anchored there, no pre-fit, no unfolding pass, the region around the bad nodes),
  // against every other structure's fitted mesh.
  if (options.exclude_fitted_meshes && options.structure.repair) {
    report.second_repairs = nlohmann::json::array();
    for (std::size_t i = 0; i + 1 < plan.size(); ++i) {
      const auto inside_later = [&]() {
        std::int64_t n = 0;
        for (std::size_t j = i + 1; j < plan.size(); ++j) {
          for (std::int64_t p = 0; p < fitted[i].num_points(); ++p) {
            n += fitted_fields[j].field->value(fitted[i].point(p), nullptr) <
                         -kInterpenetrationTolerance
                     ? 1
                     : 0;
          }
        }
        return n;
      };
      const std::int64_t before = inside_later();
      if (before == 0) continue;
      const auto stage = std::chrono::steady_clock::now();
      RepairOptions again = options.structure.repair_options;
      again.prefit = false;
      again.unfold_pass = false;
      again.optimize.region = optimize::Region::kBad;
      std::vector<Label> others;
      std::vector<FittedNeighbour> fields;
      for (std::size_t j = 0; j < plan.size(); ++j) {
        if (j == i) continue;
        others.push_back(plan[j].work_label);
        fields.push_back(fitted_fields[j]);
      }
      auto r = repair_mapped_mesh(&fitted[i], work, plan[i].work_label, others, again, fields);
      if (!r)
        return Status::error(r.status().code(),
                             plan[i].structure.role + " (second repair): " + r.status().message());
      auto field =
          structure_surface_field(fitted[i], plan[i].work_label, options.separation.max_depth_mm);
      if (!field) return field.status();
      fitted_fields[i].field = std::move(*field);
      const double repair_seconds = seconds_since(stage);
      StructureFitReport& sr = report.structures[i];
      sr.seconds.repair += repair_seconds;
      sr.seconds.total += repair_seconds;
      auto scores = rescore(fitted[i], plan[i].work_label, work, options.structure.score, &sr);
      if (!scores) return scores.status();
      nlohmann::json entry = {
          {"structure", plan[i].structure.role}, {"label", plan[i].structure.label},
          {"nodes_inside_later_before", before}, {"nodes_inside_later_after", inside_later()},
          {"seconds", repair_seconds},           {"repair", r->to_json()}};
      entry.update(*scores);
      report.second_repairs.push_back(std::move(entry));
    }
  }

  std::vector<const mesh::Mesh*> pointers;
  for (const auto& m : fitted) pointers.push_back(&m);
  auto joined = mesh::append_meshes(pointers);
  if (!joined) return joined.status();
  out.mesh = std::move(*joined);

  // Interpenetration per ordered pair, on the working labels (distinct per structure).
  const auto measure_pairs = [&](std::vector<Interpenetration>* pairs, double* deepest) {
    pairs->clear();
    *deepest = 0;
    for (const auto& a : plan)
      for (const auto& b : plan) {
        if (a.work_label == b.work_label) continue;
        Interpenetration i = measure_interpenetration(out.mesh, a.work_label, b.work_label);
        i.a = a.structure.label;
        i.b = b.structure.label;
        *deepest = std::max(*deepest, i.max_depth_mm);
        pairs->push_back(i);
      }
  };
  if (options.separate && plan.size() >= 2) {
    measure_pairs(&report.interpenetration_fitted, &report.max_penetration_fitted_mm);
    std::vector<Label> work_labels;
    for (const auto& p : plan) work_labels.push_back(p.work_label);
    auto separation = separate_structures(&out.mesh, work_labels, options.separation);
    if (!separation) return separation.status();
    report.separation = separation->to_json();
    // The structures whose nodes moved are scored again (the report's "fitted" numbers are
    // the final mesh's); what they were before is kept in the separation's entry.
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const SeparationStructure& s = separation->structures[i];
      nlohmann::json& entry = report.separation["structures"][i];
      entry["structure"] = plan[i].structure.role;
      entry["label"] = plan[i].structure.label;
      if (s.moved_nodes == 0) continue;
      auto scores = rescore(out.mesh, plan[i].work_label, work, options.structure.score,
                            &report.structures[i]);
      if (!scores) return scores.status();
      entry.update(*scores);
    }
  }
  measure_pairs(&report.interpenetration, &report.max_penetration_mm);

  // The patient's labels (the values of the map) and names on the cells.
  std::map<Label, Label> patient_of;
  std::map<Label, std::vector<std::string>> names;
  for (const auto& p : plan) {
    patient_of[p.work_label] = p.structure.label;
    names[p.structure.label].push_back(p.t->name);
  }
  for (Label& l : out.mesh.labels) l = patient_of[l];
  out.mesh.label_names.clear();
  for (const auto& [label, n] : names) out.mesh.label_names[label] = shared_name(n);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace voxmesh::fit
