#include "voxmesh/mesh/separate.h"

#include <algorithm>
#include <map>

#include "voxmesh/mesh/operations.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::mesh {

namespace {

std::pair<Label, Label> ordered(Label a, Label b) {
  return a < b ? std::pair{a, b} : std::pair{b, a};
}

void sort_faces(std::vector<CellFace>& faces) {
  std::sort(faces.begin(), faces.end(), [](const CellFace& x, const CellFace& y) {
    return x.cell != y.cell ? x.cell < y.cell : x.local < y.local;
  });
}

void set_face_set(Mesh& mesh, FaceSet set) {
  sort_faces(set.faces);
  for (FaceSet& s : mesh.face_sets) {
    if (s.name == set.name) {
      s = std::move(set);
      return;
    }
  }
  mesh.face_sets.push_back(std::move(set));
}

// Appends a copy of node p (its point and point attributes); returns the new id.
Index copy_node(Mesh& mesh, Index p) {
  const Index id = static_cast<Index>(mesh.num_points());
  for (int d = 0; d < 3; ++d)
    mesh.points.push_back(mesh.points[3 * static_cast<std::size_t>(p) + d]);
  for (Attribute& a : mesh.point_data.items()) {
    const std::size_t k = static_cast<std::size_t>(a.components);
    const std::size_t from = static_cast<std::size_t>(p) * k;
    for (std::size_t j = 0; j < k; ++j) {
      if (a.type == AttributeType::kFloat64) {
        a.real.push_back(a.real[from + j]);
      } else {
        a.integer.push_back(a.integer[from + j]);
      }
    }
  }
  return id;
}

}  // namespace

Status SeparateOptions::validate() const {
  if (all && !pairs.empty()) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "separate every interface or listed pairs, not both");
  }
  for (const auto& [a, b] : pairs) {
    if (a == b || a == kBackground || b == kBackground) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "cannot separate label " + std::to_string(a) + " from " +
                               std::to_string(b) +
                               ": a pair needs two different tissue labels (not 0)");
    }
  }
  return Status::ok();
}

bool SeparateOptions::separates(Label a, Label b) const {
  if (a == b || a == kBackground || b == kBackground) return false;
  if (all) return true;
  const auto key = ordered(a, b);
  return std::any_of(pairs.begin(), pairs.end(),
                     [&](const auto& p) { return ordered(p.first, p.second) == key; });
}

std::string label_set_name(const Mesh& mesh, Label label) {
  const auto it = mesh.label_names.find(label);
  return it != mesh.label_names.end() ? it->second : "LABEL_" + std::to_string(label);
}

void add_outer_face_sets(Mesh& mesh) {
  if (mesh.dimension() != 3) return;
  const NodeCells inc = node_cells(mesh);
  const FaceTable table = build_faces(mesh, inc, FaceSelection::kBoundary);
  std::map<Label, std::vector<CellFace>> outer;
  for (const Face& f : table.faces) {
    outer[mesh.labels[f.cell[0]]].push_back({f.cell[0], f.local[0]});
  }
  for (auto& [label, faces] : outer) {
    set_face_set(mesh, {"S_" + label_set_name(mesh, label) + "_OUTER", std::move(faces)});
  }
}

void add_face_set_node_sets(Mesh& mesh) {
  for (const FaceSet& fs : mesh.face_sets) {
    if (fs.name.rfind("S_", 0) != 0) continue;
    NodeSet ns{"N_" + fs.name.substr(2), {}};
    for (const CellFace& f : fs.faces) {
      const LocalFace& lf = cell_info(mesh.cell_type(f.cell)).faces[f.local];
      const Index* v = mesh.cell_nodes(f.cell);
      for (int i = 0; i < lf.size; ++i) ns.nodes.push_back(v[lf.nodes[i]]);
    }
    std::sort(ns.nodes.begin(), ns.nodes.end());
    ns.nodes.erase(std::unique(ns.nodes.begin(), ns.nodes.end()), ns.nodes.end());
    auto it = std::find_if(mesh.node_sets.begin(), mesh.node_sets.end(),
                           [&](const NodeSet& s) { return s.name == ns.name; });
    if (it != mesh.node_sets.end()) {
      *it = std::move(ns);
    } else {
      mesh.node_sets.push_back(std::move(ns));
    }
  }
}

Result<SeparateReport> separate_labels(Mesh& mesh, const SeparateOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  SeparateReport report;
  if (!options.enabled() || mesh.num_cells() == 0) return report;
  NodeCells inc = node_cells(mesh);

  // The interface faces of separated pairs, on both sides, before any node is copied.
  {
    const FaceTable table = build_faces(mesh, inc, FaceSelection::kBoundaryAndInterface);
    std::map<std::pair<Label, Label>, std::vector<CellFace>> sides;  // (own, other) -> faces
    for (const Face& f : table.faces) {
      if (f.boundary()) continue;
      const Label a = mesh.labels[f.cell[0]], b = mesh.labels[f.cell[1]];
      if (!options.separates(a, b)) continue;
      ++report.interface_faces;
      sides[{a, b}].push_back({f.cell[0], f.local[0]});
      sides[{b, a}].push_back({f.cell[1], f.local[1]});
    }
    for (auto& [key, faces] : sides) {
      set_face_set(mesh,
                   {"S_" + label_set_name(mesh, key.first) + "_" + label_set_name(mesh, key.second),
                    std::move(faces)});
    }
  }

  // Node sets gain the copies of their nodes: collected here, merged at the end.
  std::vector<std::vector<int>> sets_holding;
  if (!mesh.node_sets.empty()) {
    sets_holding.resize(static_cast<std::size_t>(mesh.num_points()));
    for (std::size_t s = 0; s < mesh.node_sets.size(); ++s) {
      for (Index p : mesh.node_sets[s].nodes) sets_holding[p].push_back(static_cast<int>(s));
    }
  }
  std::vector<std::vector<Index>> added_to_set(mesh.node_sets.size());

  const Index num_original = static_cast<Index>(mesh.num_points());
  std::vector<Index> copy_origin;  // original of each appended copy
  std::vector<Label> labels;
  std::vector<int> group;  // union-find over positions in `labels`
  std::vector<Index> node_of_group;
  for (Index p = 0; p < num_original; ++p) {
    labels.clear();
    for (const Index* c = inc.begin(p); c != inc.end(p); ++c) labels.push_back(mesh.labels[*c]);
    std::sort(labels.begin(), labels.end());
    labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
    if (labels.size() < 2) continue;
    const std::size_t n = labels.size();
    group.resize(n);
    for (std::size_t i = 0; i < n; ++i) group[i] = static_cast<int>(i);
    auto find = [&](int i) {
      while (group[i] != i) i = group[i] = group[group[i]];
      return i;
    };
    bool any_separated = false;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        if (options.separates(labels[i], labels[j])) {
          any_separated = true;
        } else {
          const int ri = find(static_cast<int>(i)), rj = find(static_cast<int>(j));
          group[std::max(ri, rj)] = std::min(ri, rj);  // the root stays the smallest label
        }
      }
    }
    if (!any_separated) continue;
    // Roots in label order: the first keeps p, each further root gets a copy.
    node_of_group.assign(n, -1);
    int groups = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const int r = find(static_cast<int>(i));
      if (node_of_group[r] >= 0) continue;
      if (groups++ == 0) {
        node_of_group[r] = p;
      } else {
        node_of_group[r] = copy_node(mesh, p);
        copy_origin.push_back(p);
      }
      if (groups > 1 && !sets_holding.empty()) {
        for (int s : sets_holding[p]) added_to_set[s].push_back(node_of_group[r]);
      }
    }
    if (groups == 1) {
      ++report.nodes_kept_joined;
      continue;
    }
    for (const Index* c = inc.begin(p); c != inc.end(p); ++c) {
      const std::size_t pos = static_cast<std::size_t>(
          std::lower_bound(labels.begin(), labels.end(), mesh.labels[*c]) - labels.begin());
      const Index target = node_of_group[find(static_cast<int>(pos))];
      if (target == p) continue;
      Index* v = mesh.cell_nodes(*c);
      for (int i = 0; i < mesh.cell_size(*c); ++i) {
        if (v[i] == p) v[i] = target;
      }
    }
  }
  for (std::size_t s = 0; s < mesh.node_sets.size(); ++s) {
    auto& nodes = mesh.node_sets[s].nodes;
    nodes.insert(nodes.end(), added_to_set[s].begin(), added_to_set[s].end());
    std::sort(nodes.begin(), nodes.end());
  }
  report.nodes_added = mesh.num_points() - num_original;
  // Copies were appended; put each right after its original, so the producer's numbering
  // (and its bandwidth: slice order stays slice order) survives the separation.
  if (report.nodes_added > 0) {
    std::vector<Index> copies_before(static_cast<std::size_t>(num_original) + 1, 0);
    for (Index origin : copy_origin) ++copies_before[static_cast<std::size_t>(origin) + 1];
    for (Index p = 0; p < num_original; ++p) copies_before[p + 1] += copies_before[p];
    std::vector<Index> new_of_old(static_cast<std::size_t>(mesh.num_points()));
    std::vector<Index> placed(static_cast<std::size_t>(num_original), 0);
    for (Index p = 0; p < num_original; ++p) new_of_old[p] = p + copies_before[p];
    for (std::size_t i = 0; i < copy_origin.size(); ++i) {
      const Index origin = copy_origin[i];
      new_of_old[static_cast<std::size_t>(num_original) + i] =
          origin + copies_before[origin] + 1 + placed[origin]++;
    }
    VOXMESH_RETURN_IF_ERROR(permute_nodes(mesh, new_of_old));
  }
  return report;
}

}  // namespace voxmesh::mesh
