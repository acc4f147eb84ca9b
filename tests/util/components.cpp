#include "util/components.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace voxmesh::testutil {

namespace {

int find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

// Connected components of each label (voxels joined across faces): the component id of
// every voxel (-1 for background) and their count.
std::pair<std::vector<int>, int> image_components(const image::LabelImage& img) {
  const auto& n = img.size();
  std::vector<int> parent(static_cast<std::size_t>(img.num_voxels()));
  std::iota(parent.begin(), parent.end(), 0);
  for (std::int64_t k = 0; k < n[2]; ++k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const Label l = img.at(i, j, k);
        const std::int64_t next[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        for (const auto& q : next) {
          if (l == kBackground || q[0] >= n[0] || q[1] >= n[1] || q[2] >= n[2]) continue;
          if (img.at(q[0], q[1], q[2]) != l) continue;
          const int a = find(parent, int(img.flat_index(i, j, k)));
          const int b = find(parent, int(img.flat_index(q[0], q[1], q[2])));
          parent[std::max(a, b)] = std::min(a, b);
        }
      }
    }
  }
  std::vector<int> id(parent.size(), -1);
  std::map<int, int> root_id;
  for (std::int64_t v = 0; v < img.num_voxels(); ++v) {
    if (img.labels()[v] == kBackground) continue;
    const int r = find(parent, int(v));
    id[v] = root_id.emplace(r, int(root_id.size())).first->second;
  }
  return {id, int(root_id.size())};
}

// Connected components per label of the mesh: tets joined by shared nodes.
std::map<Label, int> mesh_components(const mesh::Mesh& m) {
  std::map<Label, int> out;
  std::vector<Label> labels(m.labels);
  std::sort(labels.begin(), labels.end());
  labels.erase(std::unique(labels.begin(), labels.end()), labels.end());
  for (Label l : labels) {
    std::vector<int> parent(static_cast<std::size_t>(m.num_points()));
    std::iota(parent.begin(), parent.end(), 0);
    std::vector<char> used(parent.size(), 0);
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      if (m.labels[c] != l) continue;
      const Index* n = m.cell_nodes(c);
      for (int k = 0; k < 4; ++k) {
        used[n[k]] = 1;
        const int a = find(parent, n[0]), b = find(parent, n[k]);
        parent[std::max(a, b)] = std::min(a, b);
      }
    }
    for (std::size_t v = 0; v < parent.size(); ++v) {
      if (used[v] && find(parent, int(v)) == int(v)) ++out[l];
    }
  }
  return out;
}

// Image components (face-connected) without a tet of their label whose centroid lies in
// one of their voxels or next to one (26-neighbourhood): components the mesh lost.
int lost_components(const mesh::Mesh& m, const image::LabelImage& img) {
  const auto [id, count] = image_components(img);
  std::vector<char> found(static_cast<std::size_t>(count), 0);
  const auto& n = img.size();
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) centroid += Eigen::Map<const Eigen::Vector3d>(m.point(v[k])) / 4;
    const Eigen::Vector3d x = img.geometry().physical_to_index(centroid);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const std::int64_t i = std::llround(x[0]) + dx, j = std::llround(x[1]) + dy,
                             k = std::llround(x[2]) + dz;
          if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
          if (img.at(i, j, k) != m.labels[c]) continue;
          found[static_cast<std::size_t>(id[img.flat_index(i, j, k)])] = 1;
        }
      }
    }
  }
  return int(std::count(found.begin(), found.end(), 0));
}

}  // namespace voxmesh::testutil
