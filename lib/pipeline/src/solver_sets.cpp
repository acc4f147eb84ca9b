#include "voxmesh/pipeline/solver_sets.h"

#include <cmath>
#include <string>

namespace voxmesh::pipeline {

int add_box_node_sets(mesh::Mesh& mesh, const image::ImageGeometry& geometry) {
  constexpr double kTolerance = 1e-6;  // voxels
  static const char* kNames[3][2] = {{"XMIN", "XMAX"}, {"YMIN", "YMAX"}, {"ZMIN", "ZMAX"}};
  mesh::NodeSet sets[3][2];
  for (int a = 0; a < 3; ++a) {
    for (int s = 0; s < 2; ++s) sets[a][s].name = kNames[a][s];
  }
  for (std::int64_t p = 0; p < mesh.num_points(); ++p) {
    const double* x = mesh.point(p);
    const Eigen::Vector3d index = geometry.physical_to_index(Eigen::Vector3d(x[0], x[1], x[2]));
    for (int a = 0; a < 3; ++a) {
      if (std::abs(index[a] + 0.5) <= kTolerance) sets[a][0].nodes.push_back(static_cast<Index>(p));
      const double high = static_cast<double>(geometry.size()[a]) - 0.5;
      if (std::abs(index[a] - high) <= kTolerance) {
        sets[a][1].nodes.push_back(static_cast<Index>(p));
      }
    }
  }
  int added = 0;
  for (auto& axis : sets) {
    for (mesh::NodeSet& set : axis) {
      if (set.nodes.empty()) continue;
      mesh.node_sets.push_back(std::move(set));
      ++added;
    }
  }
  return added;
}

}  // namespace voxmesh::pipeline
