#include "voxmesh/fem/error_norms.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "voxmesh/fem/element.h"

namespace voxmesh::fem {
namespace {

Status invalid(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

struct Sums {
  double error2 = 0, reference2 = 0;
  std::int64_t bad_cell = -1;
};

}  // namespace

Result<EnergyNorm> energy_norm_error(const mesh::Mesh& mesh, const ConductivityModel& sigma,
                                     const Eigen::VectorXd& u,
                                     const std::function<Vec3(const Vec3& x_mm)>& exact_gradient,
                                     const std::vector<char>& cell_mask,
                                     const AssemblyOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  if (u.size() != mesh.num_points()) {
    return invalid("energy norm: u has " + std::to_string(u.size()) + " rows, the mesh " +
                   std::to_string(mesh.num_points()) + " points");
  }
  if (!cell_mask.empty() && static_cast<std::int64_t>(cell_mask.size()) != mesh.num_cells()) {
    return invalid("energy norm: the cell mask has " + std::to_string(cell_mask.size()) +
                   " entries, the mesh " + std::to_string(mesh.num_cells()) + " cells");
  }
  if (!exact_gradient) return invalid("energy norm: no exact gradient");
  VOXMESH_RETURN_IF_ERROR(sigma.validate_for(mesh));
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (!is_supported_element(mesh.cell_type(c))) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           "energy norm: cell " + std::to_string(c) + " is a " +
                               mesh::cell_type_name(mesh.cell_type(c)) +
                               ", not a supported volume element");
    }
    if (mesh.uniform_type) break;
  }
  const int degree = options.degree + 2;
  const double length = options.length_unit_m;
  const double vol_scale = length * length * length;

  // Deterministic reduction (fixed split): the same sum for every thread count. The exact
  // gradient is called from several threads at once.
  const Sums total = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::int64_t>(0, mesh.num_cells(), 4096), Sums{},
      [&](const tbb::blocked_range<std::int64_t>& range, Sums s) {
        double coords[3 * kMaxCellNodes], n[kMaxCellNodes], grad[kMaxCellNodes][3];
        for (std::int64_t c = range.begin(); c != range.end(); ++c) {
          if (!cell_mask.empty() && !cell_mask[c]) continue;
          const CellType t = mesh.cell_type(c);
          const int nn = mesh::num_cell_nodes(t);
          const Index* nodes = mesh.cell_nodes(c);
          double centroid[3] = {0, 0, 0};
          for (int i = 0; i < nn; ++i)
            for (int k = 0; k < 3; ++k) {
              coords[3 * i + k] = mesh.point(nodes[i])[k];
              centroid[k] += coords[3 * i + k] / nn;
            }
          const std::array<double, 9> st = sigma.tensor(mesh.labels[c], centroid);
          for (const QuadraturePoint& q : quadrature_rule(t, degree)) {
            const double det = physical_gradients(t, coords, q.xi, n, grad);
            if (!(det > 0)) {
              if (s.bad_cell < 0) s.bad_cell = c;
              break;
            }
            Vec3 x{0, 0, 0};
            double gh[3] = {0, 0, 0};
            for (int i = 0; i < nn; ++i)
              for (int k = 0; k < 3; ++k) {
                x[k] += n[i] * coords[3 * i + k];
                gh[k] += u[nodes[i]] * grad[i][k] / length;  // V/m
              }
            const Vec3 ge = exact_gradient(x);
            const double e[3] = {gh[0] - ge[0], gh[1] - ge[1], gh[2] - ge[2]};
            double ese = 0, gsg = 0;
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b) {
                ese += e[a] * st[3 * a + b] * e[b];
                gsg += ge[a] * st[3 * a + b] * ge[b];
              }
            const double w = q.weight * det * vol_scale;
            s.error2 += w * ese;
            s.reference2 += w * gsg;
          }
        }
        return s;
      },
      [](Sums a, const Sums& b) {
        a.error2 += b.error2;
        a.reference2 += b.reference2;
        if (a.bad_cell < 0 || (b.bad_cell >= 0 && b.bad_cell < a.bad_cell)) a.bad_cell = b.bad_cell;
        return a;
      });
  if (total.bad_cell >= 0) {
    return Status::error(ErrorCode::kQualityFailure, "energy norm: cell " +
                                                         std::to_string(total.bad_cell) +
                                                         " has det J <= 0 at a quadrature point");
  }
  EnergyNorm norm;
  norm.error = std::sqrt(std::max(0.0, total.error2));
  norm.reference = std::sqrt(std::max(0.0, total.reference2));
  return norm;
}

}  // namespace voxmesh::fem
