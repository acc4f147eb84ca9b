// Error measures of potentials against a reference (shared/docs/validation.md).
#pragma once

#include <vector>

namespace voxmesh::fem {

// Subtracts the mean.
std::vector<double> average_referenced(const std::vector<double>& values);

// Both vectors average-referenced first, same size >= 2, reference not constant.
struct TopographyErrors {
  double rdm = 0;    // || u/||u|| - ua/||ua|| ||, 0..2, 0 ideal
  double mag = 0;    // ||u|| / ||ua||, 1 ideal
  double lnmag = 0;  // ln(mag)
  double re = 0;     // ||u - ua|| / ||ua||
};
TopographyErrors topography_errors(const std::vector<double>& numeric,
                                   const std::vector<double>& analytic);

// || u - ua ||_2 / || ua ||_2 without referencing (nodal values of a Dirichlet problem).
double relative_l2(const std::vector<double>& numeric, const std::vector<double>& analytic);

}  // namespace voxmesh::fem
