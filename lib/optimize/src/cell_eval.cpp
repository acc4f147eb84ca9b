#include "cell_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "element_jacobians.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::optimize::detail {

namespace {

double scaled(const Mat3<double>& m) {
  const double l = m.col(0).norm() * m.col(1).norm() * m.col(2).norm();
  return l > 0 ? det3(m) / l : 0.0;
}

}  // namespace

CellEval evaluate_cell(const mesh::Mesh& mesh, std::int64_t c) {
  const mesh::CellType type = mesh.cell_type(c);
  const Index* nodes = mesh.cell_nodes(c);
  const int n = mesh::num_cell_nodes(type);
  const double* x[mesh::kMaxCellNodes];
  for (int i = 0; i < n; ++i) x[i] = mesh.point(nodes[i]);
  return evaluate_cell(type, x);
}

CellEval evaluate_cell(mesh::CellType type, const double* const* x) {
  CellEval e;
  e.min_det = std::numeric_limits<double>::infinity();
  if (type == mesh::CellType::kTetrahedron) {
    const quality::TetKeys k = quality::tet_keys(x[0], x[1], x[2], x[3]);
    e.min_det = k.volume6;
    if (k.volume6 <= 0) {
      e.inverted_corners = 4;
      e.quality = 0;
    } else {
      e.quality = quality::dihedral_deg_from_key(k.max_key);
    }
    return e;
  }
  e.quality = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num_corner_samples(type); ++i) {
    const Mat3<double> m = corner_sample<double>(type, x, i);
    const double d = det3(m);
    e.min_det = std::min(e.min_det, d);
    if (d <= 0) ++e.inverted_corners;
    e.quality = std::min(e.quality, scaled(m));
  }
  for (int g = 0; g < num_gauss_samples(type); ++g) {
    const Mat3<double> m = hex_gauss_sample<double>(x, g);
    const double d = det3(m);
    e.min_det = std::min(e.min_det, d);
    if (d <= 0) ++e.inverted_gauss;
    e.quality = std::min(e.quality, scaled(m));
  }
  if (!std::isfinite(e.quality)) e.quality = 0;  // a 2-D cell: no samples
  if (!std::isfinite(e.min_det)) e.min_det = 0;
  return e;
}

double quality_target(mesh::CellType type, const OptimizeOptions& options) {
  switch (type) {
    case mesh::CellType::kHexahedron:
      return options.target_scaled_jacobian;
    case mesh::CellType::kTetrahedron:
      return options.target_dihedral_deg;
    default:
      return 0;
  }
}

double mean_edge_length(const mesh::Mesh& mesh, std::int64_t c) {
  const mesh::CellTypeInfo& info = mesh::cell_info(mesh.cell_type(c));
  const Index* nodes = mesh.cell_nodes(c);
  double sum = 0;
  for (int e = 0; e < info.num_edges; ++e) {
    const double* a = mesh.point(nodes[info.edges[e][0]]);
    const double* b = mesh.point(nodes[info.edges[e][1]]);
    sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                     (a[2] - b[2]) * (a[2] - b[2]));
  }
  return info.num_edges > 0 ? sum / info.num_edges : 0.0;
}

}  // namespace voxmesh::optimize::detail
