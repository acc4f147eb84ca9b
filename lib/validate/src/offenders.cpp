#include "voxmesh/validate/offenders.h"

#include <algorithm>
#include <cstdio>

namespace voxmesh::validate {

Offender node_offender(const mesh::Mesh& mesh, std::int64_t node) {
  Offender o;
  o.id = node;
  if (node >= 0 && node < mesh.num_points()) {
    for (int d = 0; d < 3; ++d) o.position[d] = mesh.point(node)[d];
  }
  return o;
}

Offender cell_offender(const mesh::Mesh& mesh, std::int64_t cell) {
  Offender o;
  o.id = cell;
  if (cell < 0 || cell >= mesh.num_cells()) return o;
  const Index* v = mesh.cell_nodes(cell);
  int used = 0;
  for (int i = 0; i < mesh.cell_size(cell); ++i) {
    if (v[i] < 0 || v[i] >= mesh.num_points()) continue;
    for (int d = 0; d < 3; ++d) o.position[d] += mesh.point(v[i])[d];
    ++used;
  }
  if (used > 0) {
    for (double& x : o.position) x /= used;
  }
  return o;
}

std::vector<Offender> first_offenders(const mesh::Mesh& mesh, std::vector<std::int64_t> ids,
                                      bool cells) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (ids.size() > static_cast<std::size_t>(kMaxOffenders)) ids.resize(kMaxOffenders);
  std::vector<Offender> out;
  for (std::int64_t id : ids) {
    out.push_back(cells ? cell_offender(mesh, id) : node_offender(mesh, id));
  }
  return out;
}

std::string describe(const Offender& o, bool cell) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s %lld at (%.6g, %.6g, %.6g)", cell ? "cell" : "node",
                static_cast<long long>(o.id), o.position[0], o.position[1], o.position[2]);
  return buf;
}

}  // namespace voxmesh::validate
