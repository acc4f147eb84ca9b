#include "voxmesh/validate/perturb.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/report.h"

namespace voxmesh::validate {

Status PerturbOptions::validate() const {
  if (!(fraction >= 0 && fraction <= 10)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "perturb fraction must be in [0, 10] (of the local edge length)");
  }
  if (!(node_fraction > 0 && node_fraction <= 1)) {
    return Status::error(ErrorCode::kInvalidArgument, "perturb node fraction must be in (0, 1]");
  }
  return Status::ok();
}

Result<PerturbReport> perturb_interior_nodes(mesh::Mesh& mesh, const PerturbOptions& options) {
  if (auto s = options.validate(); !s) return s;
  if (mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument, "perturb: the mesh has no volume cells");
  }
  if (mesh.num_cells() > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge, "perturb: more cells than 32-bit ids can number");
  }
  const std::int64_t n = mesh.num_points();
  PerturbReport report;
  report.inverted_before = static_cast<std::int64_t>(quality::find_invalid_cells(mesh).size());

  // Movable: a 3-D cell uses it, every cell of it is 3-D with one label, no selected face.
  const mesh::NodeCells incidence = mesh::node_cells(mesh);
  std::vector<char> movable(static_cast<std::size_t>(n), 0);
  for (Index p = 0; p < n; ++p) {
    if (incidence.degree(p) == 0) continue;
    const Label label = mesh.labels[*incidence.begin(p)];
    bool ok = true;
    for (const Index* c = incidence.begin(p); c != incidence.end(p) && ok; ++c) {
      ok = mesh::cell_dimension(mesh.cell_type(*c)) == 3 && mesh.labels[*c] == label;
    }
    movable[p] = ok;
  }
  const mesh::FaceTable faces =
      mesh::build_faces(mesh, incidence, mesh::FaceSelection::kBoundaryAndInterface);
  for (const mesh::Face& f : faces.faces) {
    for (Index v : mesh::face_nodes(mesh, f)) {
      if (v >= 0) movable[v] = 0;
    }
  }

  // Mean edge length per node, on the input positions.
  std::vector<double> edge_sum(static_cast<std::size_t>(n), 0);
  std::vector<int> edge_count(static_cast<std::size_t>(n), 0);
  for (const auto& e : mesh::unique_edges(mesh, incidence)) {
    const double* a = mesh.point(e[0]);
    const double* b = mesh.point(e[1]);
    const double len = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                 (a[2] - b[2]) * (a[2] - b[2]));
    for (Index v : e) {
      edge_sum[v] += len;
      ++edge_count[v];
    }
  }

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> cube(-1.0, 1.0);
  for (Index p = 0; p < n; ++p) {
    if (!movable[p] || edge_count[p] == 0) continue;
    ++report.movable;
    const bool selected = unit(rng) < options.node_fraction;
    double u[3];
    do {
      for (double& c : u) c = cube(rng);
    } while (u[0] * u[0] + u[1] * u[1] + u[2] * u[2] > 1.0);
    if (!selected) continue;
    const double h = edge_sum[p] / edge_count[p];
    const double scale = options.fraction * h;
    double* x = mesh.points.data() + 3 * static_cast<std::int64_t>(p);
    for (int d = 0; d < 3; ++d) x[d] += scale * u[d];
    const double rel = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * options.fraction;
    report.max_relative = std::max(report.max_relative, rel);
    report.max_displacement_mm = std::max(report.max_displacement_mm, rel * h);
    ++report.moved;
  }
  report.inverted_after = static_cast<std::int64_t>(quality::find_invalid_cells(mesh).size());
  return report;
}

}  // namespace voxmesh::validate
