// Errors of an FE solution against an exact one, integrated over the cells.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/analytic.h"
#include "voxmesh/fem/assembly.h"

namespace voxmesh::fem {

struct EnergyNorm {
  double error = 0;      // sqrt(int grad e . sigma grad e dV), e = u_h - u (SI: sqrt(W))
  double reference = 0;  // sqrt(int grad u . sigma grad u dV)
  double relative() const { return reference > 0 ? error / reference : 0; }
};

// Over the cells with cell_mask[c] != 0 (empty mask: all), sigma the cell's tensor, the
// exact gradient (V/m at a point in mm) sampled at the quadrature points of degree
// options.degree + 2 (tets included). exact_gradient is called from several threads at once
// (TBB): it must be thread-safe (a const analytic solution is, if its methods keep no state).
// Deterministic sum. kInvalidArgument for sizes or a bad model, kQualityFailure for det J <= 0.
Result<EnergyNorm> energy_norm_error(const mesh::Mesh& mesh, const ConductivityModel& sigma,
                                     const Eigen::VectorXd& u,
                                     const std::function<Vec3(const Vec3& x_mm)>& exact_gradient,
                                     const std::vector<char>& cell_mask,
                                     const AssemblyOptions& options = {});

}  // namespace voxmesh::fem
