#include "voxmesh/fem/solve.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/IterativeLinearSolvers>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "aggregation_amg.h"
#include "huge_pages.h"

namespace voxmesh::fem {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

Status invalid(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

// K_ff of the free nodes (free_index[i] >= 0) and b_f = load_f - K_fd u_d.
void reduce(const SparseMatrix& k, const Eigen::VectorXd& load,
            const std::vector<Index>& free_index, const std::vector<Index>& free_nodes,
            const Eigen::VectorXd& u_fixed, SparseMatrix& kff, Eigen::VectorXd& b) {
  const std::int64_t nf = static_cast<std::int64_t>(free_nodes.size());
  const auto* outer = k.outerIndexPtr();
  const auto* inner = k.innerIndexPtr();
  const double* values = k.valuePtr();
  std::vector<std::int64_t> counts(nf + 1, 0);
  b.resize(nf);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nf), [&](const auto& range) {
    for (std::int64_t r = range.begin(); r != range.end(); ++r) {
      const Index i = free_nodes[r];
      std::int64_t n = 0;
      double rhs = load[i];
      for (auto e = outer[i]; e < outer[i + 1]; ++e) {
        if (free_index[inner[e]] >= 0) {
          ++n;
        } else {
          rhs -= values[e] * u_fixed[inner[e]];
        }
      }
      counts[r + 1] = n;
      b[r] = rhs;
    }
  });
  for (std::int64_t r = 0; r < nf; ++r) counts[r + 1] += counts[r];
  kff.resize(nf, nf);
  kff.makeCompressed();
  kff.resizeNonZeros(counts[nf]);
  detail::advise_huge_pages(kff.innerIndexPtr(), sizeof(*kff.innerIndexPtr()) * counts[nf]);
  detail::advise_huge_pages(kff.valuePtr(), sizeof(double) * counts[nf]);
  auto* ko = kff.outerIndexPtr();
  for (std::int64_t r = 0; r <= nf; ++r) ko[r] = static_cast<SparseMatrix::StorageIndex>(counts[r]);
  auto* ki = kff.innerIndexPtr();
  double* kv = kff.valuePtr();
  // Free nodes keep their order, so each reduced row stays sorted.
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nf), [&](const auto& range) {
    for (std::int64_t r = range.begin(); r != range.end(); ++r) {
      const Index i = free_nodes[r];
      std::int64_t p = counts[r];
      for (auto e = outer[i]; e < outer[i + 1]; ++e) {
        const Index f = free_index[inner[e]];
        if (f >= 0) {
          ki[p] = f;
          kv[p] = values[e];
          ++p;
        }
      }
    }
  });
}

// Takes the Eigen base type: Eigen would copy a derived class into its Ref<> wrapper.
template <class Solver>
Status run_cg(Solver& cg, const SparseMatrix::Base& kff, const Eigen::VectorXd& b,
              const SolveOptions& options, Eigen::VectorXd& x, SolveReport& report,
              Clock::time_point setup_start) {
  cg.setTolerance(options.relative_tolerance);
  cg.setMaxIterations(options.max_iterations);
  cg.compute(kff);
  report.setup_s = seconds_since(setup_start);
  if (cg.info() != Eigen::Success) {
    return Status::error(ErrorCode::kQualityFailure,
                         "solve: the preconditioner could not be built (matrix not positive "
                         "definite?)");
  }
  const auto t = Clock::now();
  x = cg.solve(b);
  report.solve_s = seconds_since(t);
  report.iterations = static_cast<int>(cg.iterations());
  report.relative_residual = cg.error();
  report.converged = cg.info() == Eigen::Success;
  return Status::ok();
}

}  // namespace

Status SolveOptions::validate() const {
  if (!std::isfinite(relative_tolerance) || relative_tolerance <= 0 || relative_tolerance >= 1) {
    return invalid("solve: relative_tolerance must be in (0, 1)");
  }
  if (max_iterations < 1) return invalid("solve: max_iterations must be >= 1");
  if (preconditioner != Preconditioner::kIncompleteCholesky &&
      preconditioner != Preconditioner::kJacobi &&
      preconditioner != Preconditioner::kAggregationAmg) {
    return invalid("solve: unknown preconditioner");
  }
  return Status::ok();
}

std::string SolveReport::brief() const {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "%lld unknowns, %lld nonzeros: %s after %d CG iterations (relative residual "
                "%.2e), setup %.2f s, solve %.2f s",
                static_cast<long long>(unknowns), static_cast<long long>(nonzeros),
                converged ? "converged" : "NOT converged", iterations, relative_residual, setup_s,
                solve_s);
  return buf;
}

Result<Eigen::VectorXd> solve_linear_system(const SparseMatrix& k, const Eigen::VectorXd& load,
                                            const DirichletCondition& dirichlet,
                                            const SolveOptions& options, SolveReport* report_out) {
  const auto setup_start = Clock::now();
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const std::int64_t n = k.rows();
  if (k.cols() != n) return invalid("solve: the matrix is not square");
  if (load.size() != n) {
    return invalid("solve: load has " + std::to_string(load.size()) + " rows, the matrix " +
                   std::to_string(n));
  }
  if (n == 0) return invalid("solve: empty system");
  if (dirichlet.values.size() != dirichlet.nodes.size()) {
    return invalid("solve: " + std::to_string(dirichlet.nodes.size()) + " Dirichlet nodes but " +
                   std::to_string(dirichlet.values.size()) + " values");
  }
  if (!k.isCompressed()) return invalid("solve: the matrix must be compressed");

  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  std::vector<Index> free_index(n, 0);
  for (std::size_t d = 0; d < dirichlet.nodes.size(); ++d) {
    const Index node = dirichlet.nodes[d];
    if (node < 0 || node >= n) {
      return invalid("solve: Dirichlet node " + std::to_string(node) + " out of range");
    }
    if (free_index[node] < 0) {
      return invalid("solve: Dirichlet node " + std::to_string(node) + " given twice");
    }
    if (!std::isfinite(dirichlet.values[d])) {
      return invalid("solve: Dirichlet value of node " + std::to_string(node) + " is not finite");
    }
    free_index[node] = -1;
    u[node] = dirichlet.values[d];
  }
  const bool pure_neumann = dirichlet.nodes.empty();
  if (pure_neumann) {
    // Constants are in the kernel: the load must be orthogonal to them. Fix node 0 to 0
    // (any node does, the system stays consistent) and remove the mean afterwards.
    const double sum = load.sum(), scale = load.cwiseAbs().sum();
    if (!(std::abs(sum) <= 1e-8 * scale)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf),
                    "solve: pure Neumann problem with an incompatible load (sum %.3e of "
                    "total %.3e; the currents in and out must balance)",
                    sum, scale);
      return invalid(buf);
    }
    free_index[0] = -1;
  }
  std::vector<Index> free_nodes;
  free_nodes.reserve(n);
  for (std::int64_t i = 0; i < n; ++i) {
    if (free_index[i] >= 0) {
      free_index[i] = static_cast<Index>(free_nodes.size());
      free_nodes.push_back(static_cast<Index>(i));
    }
  }
  // A free node without stiffness (in no cell) makes K_ff singular.
  for (const Index i : free_nodes) {
    if (!(k.coeff(i, i) > 0)) {
      return invalid("solve: node " + std::to_string(i) +
                     " has no positive stiffness (in no cell?) and no Dirichlet value");
    }
  }

  SolveReport report;
  report.unknowns = static_cast<std::int64_t>(free_nodes.size());
  if (free_nodes.empty()) {
    report.converged = true;
    report.setup_s = seconds_since(setup_start);
    if (report_out) *report_out = report;
    return u;
  }
  SparseMatrix kff;
  Eigen::VectorXd b;
  reduce(k, load, free_index, free_nodes, u, kff, b);
  report.nonzeros = kff.nonZeros();

  Eigen::VectorXd x;
  if (options.preconditioner == Preconditioner::kIncompleteCholesky) {
    // Natural ordering: voxel meshes come numbered plane by plane, which suits IC; AMD
    // would cost time and memory on millions of nodes.
    Eigen::ConjugateGradient<
        SparseMatrix::Base, Eigen::Lower | Eigen::Upper,
        Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
        cg;
    VOXMESH_RETURN_IF_ERROR(run_cg(cg, kff, b, options, x, report, setup_start));
  } else if (options.preconditioner == Preconditioner::kAggregationAmg) {
    detail::AggregationAmg amg;
    if (!amg.build(kff)) {
      return Status::error(ErrorCode::kQualityFailure,
                           "solve: the multigrid hierarchy could not be built (matrix not "
                           "positive definite?)");
    }
    report.setup_s = seconds_since(setup_start);
    const auto t = Clock::now();
    const detail::FcgResult r =
        detail::flexible_cg(kff, b, amg, options.relative_tolerance, options.max_iterations, x);
    report.solve_s = seconds_since(t);
    report.iterations = r.iterations;
    report.relative_residual = r.relative_residual;
    report.converged = r.converged;
  } else {
    Eigen::ConjugateGradient<SparseMatrix::Base, Eigen::Lower | Eigen::Upper,
                             Eigen::DiagonalPreconditioner<double>>
        cg;
    VOXMESH_RETURN_IF_ERROR(run_cg(cg, kff, b, options, x, report, setup_start));
  }
  if (report_out) *report_out = report;
  if (!report.converged) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "solve: CG did not converge in %d iterations (relative residual %.3e, "
                  "asked %.1e)",
                  report.iterations, report.relative_residual, options.relative_tolerance);
    return Status::error(ErrorCode::kQualityFailure, buf);
  }
  for (std::size_t r = 0; r < free_nodes.size(); ++r) u[free_nodes[r]] = x[r];
  if (pure_neumann) u.array() -= u.mean();
  return u;
}

}  // namespace voxmesh::fem
