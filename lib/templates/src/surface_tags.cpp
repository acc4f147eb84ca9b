#include "voxmesh/templates/surface_tags.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <utility>

#include "voxmesh/mesh/topology.h"

namespace voxmesh::templates {

const std::vector<std::string>& meniscus_surfaces() {
  static const std::vector<std::string> s = {"femoral",   "tibial",     "inner_rim",
                                             "outer_rim", "horn_start", "horn_end"};
  return s;
}
const std::vector<std::string>& bone_surfaces() {
  static const std::vector<std::string> s = {"cartilage_interface", "rest"};
  return s;
}
const std::vector<std::string>& cartilage_surfaces() {
  static const std::vector<std::string> s = {"articular", "bone_interface", "rest"};
  return s;
}

std::string surface_set_name(const std::string& template_name, const std::string& surface) {
  std::string s = template_name + "_" + surface;
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

Status set_surface_tags(mesh::Mesh* mesh, const std::string& template_name,
                        const std::vector<std::string>& surfaces,
                        std::vector<std::vector<mesh::CellFace>> faces) {
  if (faces.size() != surfaces.size())
    return Status::error(ErrorCode::kInvalidArgument,
                         "set_surface_tags: " + std::to_string(faces.size()) + " face lists for " +
                             std::to_string(surfaces.size()) + " surfaces");
  if (surfaces.size() > 31)
    return Status::error(ErrorCode::kInvalidArgument, "set_surface_tags: more than 31 surfaces");
  mesh->face_sets.clear();
  mesh->node_sets.clear();
  std::vector<std::int32_t> tags(static_cast<std::size_t>(mesh->num_points()), 0);
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    auto& list = faces[i];
    if (list.empty()) continue;
    std::sort(list.begin(), list.end(), [](const mesh::CellFace& a, const mesh::CellFace& b) {
      return a.cell != b.cell ? a.cell < b.cell : a.local < b.local;
    });
    list.erase(std::unique(list.begin(), list.end()), list.end());
    std::vector<Index> nodes;
    for (const auto& f : list) {
      const auto& lf = mesh::cell_info(mesh->cell_type(f.cell)).faces[f.local];
      const Index* v = mesh->cell_nodes(f.cell);
      for (int k = 0; k < lf.size; ++k) nodes.push_back(v[lf.nodes[k]]);
    }
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (Index n : nodes) tags[n] |= std::int32_t{1} << i;
    const std::string name = surface_set_name(template_name, surfaces[i]);
    mesh->face_sets.push_back({name, std::move(list)});
    mesh->node_sets.push_back({name, std::move(nodes)});
  }
  mesh->point_data.set(mesh::Attribute::int32(kSurfaceTagsAttribute, 1, std::move(tags)));
  return Status::ok();
}

std::vector<BoundaryFace> boundary_faces(const mesh::Mesh& mesh) {
  const mesh::NodeCells incidence = mesh::node_cells(mesh);
  const mesh::FaceTable table = mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundary);
  std::vector<BoundaryFace> out;
  out.reserve(table.faces.size());
  for (const auto& f : table.faces) {
    if (!f.boundary()) continue;
    BoundaryFace b{};
    b.face = mesh::CellFace{f.cell[0], f.local[0]};
    const auto nodes = mesh::face_nodes(mesh, f, 0);
    const int n = nodes[3] < 0 ? 3 : 4;
    double c[3] = {0, 0, 0};
    for (int k = 0; k < n; ++k)
      for (int d = 0; d < 3; ++d) c[d] += mesh.point(nodes[k])[d] / n;
    // Newell's normal: the area vector of the (possibly warped) polygon.
    double nv[3] = {0, 0, 0};
    for (int k = 0; k < n; ++k) {
      const double* p = mesh.point(nodes[k]);
      const double* q = mesh.point(nodes[(k + 1) % n]);
      nv[0] += (p[1] - q[1]) * (p[2] + q[2]);
      nv[1] += (p[2] - q[2]) * (p[0] + q[0]);
      nv[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    const double len = std::sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
    for (int d = 0; d < 3; ++d) {
      b.centroid[d] = c[d];
      b.normal[d] = len > 0 ? nv[d] / len : 0;
    }
    out.push_back(b);
  }
  return out;
}

Status tag_boundary_faces(mesh::Mesh* mesh, const std::string& template_name,
                          const std::vector<std::string>& surfaces,
                          const std::function<int(const BoundaryFace&)>& classify) {
  std::vector<std::vector<mesh::CellFace>> faces(surfaces.size());
  for (const auto& b : boundary_faces(*mesh)) {
    const int s = classify(b);
    if (s < 0 || s >= static_cast<int>(surfaces.size()))
      return Status::error(ErrorCode::kInternal, "tag_boundary_faces: surface index out of range");
    faces[s].push_back(b.face);
  }
  return set_surface_tags(mesh, template_name, surfaces, std::move(faces));
}

SurfaceCoverage surface_coverage(const mesh::Mesh& mesh) {
  SurfaceCoverage cov;
  const mesh::NodeCells incidence = mesh::node_cells(mesh);
  const mesh::FaceTable table = mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundary);
  std::map<std::pair<Index, int>, int> count;
  for (const auto& f : table.faces)
    if (f.boundary()) count[{f.cell[0], f.local[0]}] = 0;
  cov.boundary_faces = static_cast<std::int64_t>(count.size());
  for (const auto& set : mesh.face_sets)
    for (const auto& f : set.faces) {
      auto it = count.find({f.cell, f.local});
      if (it == count.end())
        ++cov.not_boundary;
      else
        ++it->second;
    }
  for (const auto& [face, n] : count) {
    if (n == 0) ++cov.untagged;
    if (n > 1) ++cov.multiply_tagged;
  }
  return cov;
}

}  // namespace voxmesh::templates
