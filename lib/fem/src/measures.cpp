// Topography and magnitude errors (shared/docs/validation.md, "Error measures"; RDM and
// MAG as in Meijs et al. 1989 and Wolters et al. 2007).
#include "voxmesh/fem/measures.h"

#include <cmath>
#include <limits>

namespace voxmesh::fem {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double l2(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

}  // namespace

std::vector<double> average_referenced(const std::vector<double>& values) {
  if (values.empty()) return {};
  double mean = 0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  std::vector<double> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) out[i] = values[i] - mean;
  return out;
}

TopographyErrors topography_errors(const std::vector<double>& numeric,
                                   const std::vector<double>& analytic) {
  TopographyErrors e{kNaN, kNaN, kNaN, kNaN};
  if (numeric.size() != analytic.size() || numeric.size() < 2) return e;
  const std::vector<double> u = average_referenced(numeric);
  const std::vector<double> ua = average_referenced(analytic);
  const double nu = l2(u), na = l2(ua);
  if (!(na > 0) || !std::isfinite(na) || !std::isfinite(nu)) return e;
  double diff = 0, topo = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    diff += (u[i] - ua[i]) * (u[i] - ua[i]);
    if (nu > 0) {
      const double t = u[i] / nu - ua[i] / na;
      topo += t * t;
    }
  }
  e.rdm = nu > 0 ? std::sqrt(topo) : kNaN;  // a constant numeric field has no topography
  e.mag = nu / na;
  e.lnmag = std::log(e.mag);  // -inf for a constant numeric field
  e.re = std::sqrt(diff) / na;
  return e;
}

double relative_l2(const std::vector<double>& numeric, const std::vector<double>& analytic) {
  if (numeric.size() != analytic.size() || numeric.empty()) return kNaN;
  double diff = 0, ref = 0;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    diff += (numeric[i] - analytic[i]) * (numeric[i] - analytic[i]);
    ref += analytic[i] * analytic[i];
  }
  if (!(ref > 0)) return kNaN;
  return std::sqrt(diff / ref);
}

}  // namespace voxmesh::fem
