// Internal: aggregation-based algebraic multigrid (Notay's AGMG scheme, simplified) as
// the preconditioner of a flexible CG, for the reduced FE systems of solve.cpp.
//   Notay, "An aggregation-based algebraic multigrid method", ETNA 37 (2010);
//   Napov & Notay, "An algebraic multigrid method with guaranteed convergence rate",
//   SISC 34 (2012).
// Plain (unsmoothed) aggregation keeps every coarse matrix as sparse as the fine one
// (A_c = P^T A P is a sum of entries by aggregate pairs, one pass), and the K-cycle (two
// flexible-CG steps on each coarse level) recovers the convergence a V-cycle of plain
// aggregation lacks. Damped-Jacobi smoothing, parallel (TBB) products and dot products.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <memory>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/fem/assembly.h"

namespace voxmesh::fem::detail {

using Csr = SparseMatrix::Base;

class AggregationAmg {
 public:
  // Builds the hierarchy of the SPD matrix a (kept by reference: it must outlive this).
  // False when a coarse matrix is singular (not SPD).
  bool build(const Csr& a);
  // z = B r, one K-cycle from the finest level. Not thread-safe (shared work vectors).
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const;
  int num_levels() const { return static_cast<int>(levels_.size()); }
  // Sum of the levels' nonzeros over the finest's.
  double operator_complexity() const;

 private:
  struct Level {
    const Csr* a = nullptr;  // the finest points to the caller's matrix
    Csr own;                 // coarse levels
    Eigen::VectorXd inv_diag;
    std::vector<Index> aggregate;  // fine node -> coarse node (next level)
    Index num_coarse = 0;
  };
  // Work vectors per level, allocated once: a fresh 64 MB vector per cycle would cost a
  // page fault per 4 KB on every use. cycle(l) and the K-cycle at l touch only level l's.
  struct Scratch {
    Eigen::VectorXd t, rc, ec;           // cycle(l): residual, coarse residual/correction
    Eigen::VectorXd c1, v1, c2, v2, rr;  // coarse_solve(l): the two K-cycle steps
  };
  void cycle(int level, const Eigen::VectorXd& r, Eigen::VectorXd& z) const;
  void coarse_solve(int level, const Eigen::VectorXd& r, Eigen::VectorXd& z) const;

  std::vector<Level> levels_;
  mutable std::vector<Scratch> scratch_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> coarsest_;
};

// y = A x, parallel over rows.
void csr_multiply(const Csr& a, const Eigen::VectorXd& x, Eigen::VectorXd& y);
// Deterministic parallel dot product.
double parallel_dot(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

struct FcgResult {
  int iterations = 0;
  double relative_residual = 0;
  bool converged = false;
};
// Flexible CG (Notay 2000: the preconditioner may vary between iterations) from x = 0.
FcgResult flexible_cg(const Csr& a, const Eigen::VectorXd& b, const AggregationAmg& amg,
                      double tolerance, int max_iterations, Eigen::VectorXd& x);

}  // namespace voxmesh::fem::detail
