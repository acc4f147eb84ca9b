// Error measures of potentials against a reference (shared/docs/validation.md).
#pragma once

#include <vector>

namespace voxmesh::fem {

// Subtracts the mean (empty in, empty out).
std::vector<double> average_referenced(const std::vector<double>& values);

// Both vectors average-referenced first, same size >= 2, reference not constant.
// Bad input is not an error code but visible in the result: mismatched sizes, fewer than
// 2 values, a constant or non-finite reference -> every field NaN. A constant numeric
// field -> rdm NaN (no topography), mag 0, lnmag -inf, re 1.
struct TopographyErrors {
  double rdm = 0;    // || u/||u|| - ua/||ua|| ||, 0..2, 0 ideal
  double mag = 0;    // ||u|| / ||ua||, 1 ideal
  double lnmag = 0;  // ln(mag)
  double re = 0;     // ||u - ua|| / ||ua||
};
TopographyErrors topography_errors(const std::vector<double>& numeric,
                                   const std::vector<double>& analytic);

// || u - ua ||_2 / || ua ||_2 without referencing (nodal values of a Dirichlet problem).
// NaN for mismatched sizes, empty vectors or a zero reference.
double relative_l2(const std::vector<double>& numeric, const std::vector<double>& analytic);

}  // namespace voxmesh::fem
