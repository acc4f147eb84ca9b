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
#include "voxmesh/core/timer.h"

namespace voxmesh::fem {
namespace {

using Clock = std::chrono::steady_clock;

Status invalid(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

// K_ff of the free nodes (free_index[i] >= 0).
void reduce_matrix(const SparseMatrix& k, const std::vector<Index>& free_index,
                   const std::vector<Index>& free_nodes, SparseMatrix& kff) {
  const std::int64_t nf = static_cast<std::int64_t>(free_nodes.size());
  const auto* outer = k.outerIndexPtr();
  const auto* inner = k.innerIndexPtr();
  const double* values = k.valuePtr();
  std::vector<std::int64_t> counts(nf + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nf), [&](const auto& range) {
    for (std::int64_t r = range.begin(); r != range.end(); ++r) {
      const Index i = free_nodes[r];
      std::int64_t n = 0;
      for (auto e = outer[i]; e < outer[i + 1]; ++e) n += free_index[inner[e]] >= 0;
      counts[r + 1] = n;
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

// b_f = load_f - K_fd u_d.
void reduce_load(const SparseMatrix& k, const Eigen::VectorXd& load,
                 const std::vector<Index>& free_index, const std::vector<Index>& free_nodes,
                 const Eigen::VectorXd& u_fixed, Eigen::VectorXd& b) {
  const std::int64_t nf = static_cast<std::int64_t>(free_nodes.size());
  const auto* outer = k.outerIndexPtr();
  const auto* inner = k.innerIndexPtr();
  const double* values = k.valuePtr();
  b.resize(nf);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nf), [&](const auto& range) {
    for (std::int64_t r = range.begin(); r != range.end(); ++r) {
      const Index i = free_nodes[r];
      double rhs = load[i];
      for (auto e = outer[i]; e < outer[i + 1]; ++e) {
        if (free_index[inner[e]] < 0) rhs -= values[e] * u_fixed[inner[e]];
      }
      b[r] = rhs;
    }
  });
}

// Natural ordering: voxel meshes come numbered plane by plane, which suits IC; AMD would
// cost time and memory on millions of nodes. On the Eigen base type: Eigen would copy a
// derived class into its Ref<> wrapper.
using IcCg = Eigen::ConjugateGradient<
    SparseMatrix::Base, Eigen::Lower | Eigen::Upper,
    Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>;
using JacobiCg = Eigen::ConjugateGradient<SparseMatrix::Base, Eigen::Lower | Eigen::Upper,
                                          Eigen::DiagonalPreconditioner<double>>;

template <class Solver>
void run_cg(const Solver& cg, const Eigen::VectorXd& b, Eigen::VectorXd& x, SolveReport& report) {
  const auto t = Clock::now();
  x = cg.solve(b);
  report.solve_s = seconds_since(t);
  report.iterations = static_cast<int>(cg.iterations());
  report.relative_residual = cg.error();
  report.converged = cg.info() == Eigen::Success;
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

struct LinearSolver::Impl {
  const SparseMatrix* k = nullptr;
  SolveOptions options;
  std::vector<Index> fixed_nodes;
  bool pure_neumann = false;
  std::vector<Index> free_index;  // #points: position among the free nodes, -1 when fixed
  std::vector<Index> free_nodes;
  SparseMatrix kff;  // the CG objects keep a reference to it: the Impl never moves
  std::unique_ptr<IcCg> ic;
  std::unique_ptr<JacobiCg> jacobi;
  std::unique_ptr<detail::AggregationAmg> amg;
};

LinearSolver::LinearSolver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LinearSolver::LinearSolver(LinearSolver&&) noexcept = default;
LinearSolver& LinearSolver::operator=(LinearSolver&&) noexcept = default;
LinearSolver::~LinearSolver() = default;

Result<LinearSolver> LinearSolver::prepare(const SparseMatrix& k,
                                           const std::vector<Index>& fixed_nodes,
                                           const SolveOptions& options, SolveReport* report_out) {
  const auto setup_start = Clock::now();
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const std::int64_t n = k.rows();
  if (k.cols() != n) return invalid("solve: the matrix is not square");
  if (n == 0) return invalid("solve: empty system");
  if (!k.isCompressed()) return invalid("solve: the matrix must be compressed");
  auto impl = std::make_unique<Impl>();
  impl->k = &k;
  impl->options = options;
  impl->fixed_nodes = fixed_nodes;
  impl->free_index.assign(n, 0);
  for (const Index node : fixed_nodes) {
    if (node < 0 || node >= n) {
      return invalid("solve: Dirichlet node " + std::to_string(node) + " out of range");
    }
    if (impl->free_index[node] < 0) {
      return invalid("solve: Dirichlet node " + std::to_string(node) + " given twice");
    }
    impl->free_index[node] = -1;
  }
  // Pure Neumann: constants are in the kernel. Fix node 0 to 0 (any node does, the system
  // stays consistent for a balanced load) and remove the mean afterwards.
  impl->pure_neumann = fixed_nodes.empty();
  if (impl->pure_neumann) impl->free_index[0] = -1;
  for (std::int64_t i = 0; i < n; ++i) {
    if (impl->free_index[i] >= 0) {
      impl->free_index[i] = static_cast<Index>(impl->free_nodes.size());
      impl->free_nodes.push_back(static_cast<Index>(i));
    }
  }
  // A free node without stiffness (in no cell) makes K_ff singular.
  for (const Index i : impl->free_nodes) {
    if (!(k.coeff(i, i) > 0)) {
      return invalid("solve: node " + std::to_string(i) +
                     " has no positive stiffness (in no cell?) and no Dirichlet value");
    }
  }
  SolveReport report;
  report.unknowns = static_cast<std::int64_t>(impl->free_nodes.size());
  if (!impl->free_nodes.empty()) {
    reduce_matrix(k, impl->free_index, impl->free_nodes, impl->kff);
    report.nonzeros = impl->kff.nonZeros();
    bool ok = false;
    const SparseMatrix::Base& kff = impl->kff;
    if (options.preconditioner == Preconditioner::kIncompleteCholesky) {
      impl->ic = std::make_unique<IcCg>();
      impl->ic->setTolerance(options.relative_tolerance);
      impl->ic->setMaxIterations(options.max_iterations);
      impl->ic->compute(kff);
      ok = impl->ic->info() == Eigen::Success;
    } else if (options.preconditioner == Preconditioner::kAggregationAmg) {
      impl->amg = std::make_unique<detail::AggregationAmg>();
      ok = impl->amg->build(kff);
    } else {
      impl->jacobi = std::make_unique<JacobiCg>();
      impl->jacobi->setTolerance(options.relative_tolerance);
      impl->jacobi->setMaxIterations(options.max_iterations);
      impl->jacobi->compute(kff);
      ok = impl->jacobi->info() == Eigen::Success;
    }
    if (!ok) {
      return Status::error(ErrorCode::kQualityFailure,
                           "solve: the preconditioner could not be built (matrix not positive "
                           "definite?)");
    }
  }
  report.setup_s = seconds_since(setup_start);
  if (report_out) *report_out = report;
  return LinearSolver(std::move(impl));
}

Result<Eigen::VectorXd> LinearSolver::solve(const Eigen::VectorXd& load,
                                            const std::vector<double>& fixed_values,
                                            SolveReport* report_out) const {
  const Impl& m = *impl_;
  const std::int64_t n = m.k->rows();
  if (load.size() != n) {
    return invalid("solve: load has " + std::to_string(load.size()) + " rows, the matrix " +
                   std::to_string(n));
  }
  if (fixed_values.size() != m.fixed_nodes.size()) {
    return invalid("solve: " + std::to_string(m.fixed_nodes.size()) + " Dirichlet nodes but " +
                   std::to_string(fixed_values.size()) + " values");
  }
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (std::size_t d = 0; d < m.fixed_nodes.size(); ++d) {
    if (!std::isfinite(fixed_values[d])) {
      return invalid("solve: Dirichlet value of node " + std::to_string(m.fixed_nodes[d]) +
                     " is not finite");
    }
    u[m.fixed_nodes[d]] = fixed_values[d];
  }
  if (m.pure_neumann) {
    const double sum = load.sum(), scale = load.cwiseAbs().sum();
    if (!(std::abs(sum) <= 1e-8 * scale)) {
      char buf[160];
      std::snprintf(buf, sizeof(buf),
                    "solve: pure Neumann problem with an incompatible load (sum %.3e of "
                    "total %.3e; the currents in and out must balance)",
                    sum, scale);
      return invalid(buf);
    }
  }
  SolveReport report;
  report.unknowns = static_cast<std::int64_t>(m.free_nodes.size());
  report.nonzeros = m.kff.nonZeros();
  if (m.free_nodes.empty()) {
    report.converged = true;
    if (report_out) *report_out = report;
    return u;
  }
  Eigen::VectorXd b, x;
  reduce_load(*m.k, load, m.free_index, m.free_nodes, u, b);
  if (m.ic) {
    run_cg(*m.ic, b, x, report);
  } else if (m.amg) {
    const auto t = Clock::now();
    const detail::FcgResult r = detail::flexible_cg(m.kff, b, *m.amg, m.options.relative_tolerance,
                                                    m.options.max_iterations, x);
    report.solve_s = seconds_since(t);
    report.iterations = r.iterations;
    report.relative_residual = r.relative_residual;
    report.converged = r.converged;
  } else {
    run_cg(*m.jacobi, b, x, report);
  }
  if (report_out) *report_out = report;
  if (!report.converged) {
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "solve: CG did not converge in %d iterations (relative residual %.3e, "
                  "asked %.1e)",
                  report.iterations, report.relative_residual, m.options.relative_tolerance);
    return Status::error(ErrorCode::kQualityFailure, buf);
  }
  for (std::size_t r = 0; r < m.free_nodes.size(); ++r) u[m.free_nodes[r]] = x[r];
  if (m.pure_neumann) u.array() -= u.mean();
  return u;
}

Result<Eigen::VectorXd> solve_linear_system(const SparseMatrix& k, const Eigen::VectorXd& load,
                                            const DirichletCondition& dirichlet,
                                            const SolveOptions& options, SolveReport* report_out) {
  if (dirichlet.values.size() != dirichlet.nodes.size()) {
    return invalid("solve: " + std::to_string(dirichlet.nodes.size()) + " Dirichlet nodes but " +
                   std::to_string(dirichlet.values.size()) + " values");
  }
  if (load.size() != k.rows()) {
    return invalid("solve: load has " + std::to_string(load.size()) + " rows, the matrix " +
                   std::to_string(k.rows()));
  }
  SolveReport setup;
  auto solver = LinearSolver::prepare(k, dirichlet.nodes, options, &setup);
  if (!solver) return solver.status();
  SolveReport report;
  auto u = solver->solve(load, dirichlet.values, &report);
  report.setup_s = setup.setup_s;
  if (report_out) *report_out = report;
  return u;
}

}  // namespace voxmesh::fem
