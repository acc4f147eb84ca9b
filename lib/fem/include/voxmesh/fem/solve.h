// Solution of K u = load with Dirichlet values by preconditioned conjugate gradients.
// Dirichlet nodes are eliminated (their columns moved to the right-hand side). Measured on
// the embedded 4-shell phantom (hexahedra, box faces Dirichlet, 2-core VM): at 2 mm (1 M
// unknowns) AMG needs 28 iterations, IC 99, Jacobi 166; at 1 mm (7.9 M) AMG again 28,
// IC 181, Jacobi 322 (bench/bench_fem.cpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/assembly.h"

namespace voxmesh::fem {

enum class Preconditioner {
  // Eigen::IncompleteCholesky (Lin-More, natural ordering) in Eigen's CG; serial
  // factorisation and triangular solves.
  kIncompleteCholesky,
  kJacobi,  // diagonal, in Eigen's CG
  // Aggregation AMG (plain aggregation, K-cycle, l1-Jacobi smoothing; Notay 2010) in a
  // flexible CG: iteration counts nearly independent of the mesh size. The default.
  kAggregationAmg,
};

struct SolveOptions {
  Preconditioner preconditioner = Preconditioner::kAggregationAmg;
  double relative_tolerance = 1e-10;  // ||r|| / ||b|| of the reduced system
  int max_iterations = 20000;
  Status validate() const;
};

struct DirichletCondition {
  std::vector<Index> nodes;    // unique
  std::vector<double> values;  // V, one per node
};

struct SolveReport {
  std::int64_t unknowns = 0;  // free nodes
  std::int64_t nonzeros = 0;  // of the reduced matrix
  int iterations = 0;
  double relative_residual = 0;
  bool converged = false;
  double setup_s = 0;  // reduction + preconditioner
  double solve_s = 0;  // CG iterations
  std::string brief() const;
};

// The system reduced to the free nodes of a fixed set of Dirichlet nodes, with its
// preconditioner built once, for many loads and Dirichlet values (a dipole study solves
// dozens of sources on one mesh). `k` must outlive the solver.
class LinearSolver {
 public:
  // `fixed_nodes` unique; empty: pure Neumann (node 0 is fixed at 0 and every solution has
  // mean zero; loads must sum to zero). report: unknowns, nonzeros, setup_s. Errors as
  // solve_linear_system's.
  static Result<LinearSolver> prepare(const SparseMatrix& k, const std::vector<Index>& fixed_nodes,
                                      const SolveOptions& options = {},
                                      SolveReport* report = nullptr);
  // u (#points) with u = fixed_values (one per fixed node) there. report: iterations,
  // residual, solve_s.
  Result<Eigen::VectorXd> solve(const Eigen::VectorXd& load,
                                const std::vector<double>& fixed_values,
                                SolveReport* report = nullptr) const;

  LinearSolver(LinearSolver&&) noexcept;
  LinearSolver& operator=(LinearSolver&&) noexcept;
  ~LinearSolver();

 private:
  struct Impl;
  explicit LinearSolver(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// u (#points) with u = values at the Dirichlet nodes (LinearSolver::prepare, then solve). Without
// Dirichlet nodes the problem is pure Neumann: the load must sum to zero (relative 1e-8, else
// kInvalidArgument); one node is fixed and the result has mean zero. Not converged within
// max_iterations: kQualityFailure with the residual reached. kInvalidArgument for inconsistent
// sizes.
Result<Eigen::VectorXd> solve_linear_system(const SparseMatrix& k, const Eigen::VectorXd& load,
                                            const DirichletCondition& dirichlet,
                                            const SolveOptions& options = {},
                                            SolveReport* report = nullptr);

}  // namespace voxmesh::fem
