#include "aggregation_amg.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "huge_pages.h"

namespace voxmesh::fem::detail {
namespace {

constexpr Index kCoarsestSize = 3000;  // direct (sparse LDLT) solve below this size
constexpr int kMaxLevels = 16;
constexpr int kMaxAggregate = 8;       // nodes per aggregate in the first pass
constexpr double kStrength = 0.25;     // -a_ij >= 0.25 max_k(-a_ik): strong coupling
constexpr double kKCycleTrust = 0.25;  // one inner step suffices below this residual ratio
constexpr std::int64_t kGrain = 4096;

// Sized once, in huge pages when large.
void allocate(Eigen::VectorXd& v, Eigen::Index n) {
  v.resize(n);
  advise_huge_pages(v.data(), sizeof(double) * static_cast<std::size_t>(n));
  v.setZero();
}

template <class F>
void parallel_rows(std::int64_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, kGrain), [&](const auto& range) {
    for (std::int64_t i = range.begin(); i != range.end(); ++i) f(i);
  });
}

// out = b - A x.
void csr_residual(const Csr& a, const Eigen::VectorXd& x, const Eigen::VectorXd& b,
                  Eigen::VectorXd& out) {
  const auto* outer = a.outerIndexPtr();
  const auto* inner = a.innerIndexPtr();
  const double* v = a.valuePtr();
  out.resize(a.rows());
  parallel_rows(a.rows(), [&](std::int64_t i) {
    double s = b[i];
    for (auto e = outer[i]; e < outer[i + 1]; ++e) s -= v[e] * x[inner[e]];
    out[i] = s;
  });
}

// Greedy aggregation over strong negative couplings (plain aggregation):
//  1. a node whose strong neighbours are all free seeds an aggregate with up to
//     kMaxAggregate - 1 of them, strongest first;
//  2. a free node joins the aggregate it is most strongly coupled to;
//  3. what is left forms aggregates of free strong neighbours, or singletons.
Index aggregate(const Csr& a, std::vector<Index>& agg) {
  const std::int64_t n = a.rows();
  const auto* outer = a.outerIndexPtr();
  const auto* inner = a.innerIndexPtr();
  const double* v = a.valuePtr();
  // Strength threshold per row.
  std::vector<double> threshold(n);
  parallel_rows(n, [&](std::int64_t i) {
    double m = 0;
    for (auto e = outer[i]; e < outer[i + 1]; ++e) {
      if (inner[e] != i) m = std::max(m, -v[e]);
    }
    threshold[i] = m > 0 ? kStrength * m : 1e300;
  });
  auto strong = [&](std::int64_t i, std::int64_t e) {
    return inner[e] != i && -v[e] >= threshold[i];
  };
  agg.assign(n, -1);
  Index nc = 0;
  std::vector<std::pair<double, Index>> cand;
  for (std::int64_t i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    cand.clear();
    bool all_free = true;
    for (auto e = outer[i]; e < outer[i + 1]; ++e) {
      if (!strong(i, e)) continue;
      if (agg[inner[e]] >= 0) {
        all_free = false;
        break;
      }
      cand.emplace_back(-v[e], inner[e]);
    }
    if (!all_free || cand.empty()) continue;
    const std::size_t take = std::min<std::size_t>(cand.size(), kMaxAggregate - 1);
    std::partial_sort(cand.begin(), cand.begin() + take, cand.end(),
                      [](const auto& x, const auto& y) { return x.first > y.first; });
    agg[i] = nc;
    for (std::size_t c = 0; c < take; ++c) agg[cand[c].second] = nc;
    ++nc;
  }
  // Pass 2: join the most strongly coupled aggregate (fixed from pass 1, so order-free).
  std::vector<Index> joined(n, -1);
  parallel_rows(n, [&](std::int64_t i) {
    if (agg[i] >= 0) return;
    double best = 0;
    for (auto e = outer[i]; e < outer[i + 1]; ++e) {
      if (strong(i, e) && agg[inner[e]] >= 0 && -v[e] > best) {
        best = -v[e];
        joined[i] = agg[inner[e]];
      }
    }
  });
  for (std::int64_t i = 0; i < n; ++i) {
    if (agg[i] < 0 && joined[i] >= 0) agg[i] = joined[i];
  }
  // Pass 3.
  for (std::int64_t i = 0; i < n; ++i) {
    if (agg[i] >= 0) continue;
    agg[i] = nc;
    int size = 1;
    for (auto e = outer[i]; e < outer[i + 1] && size < kMaxAggregate; ++e) {
      if (strong(i, e) && agg[inner[e]] < 0) {
        agg[inner[e]] = nc;
        ++size;
      }
    }
    ++nc;
  }
  return nc;
}

// A_c = P^T A P for P(i, agg[i]) = 1, rows sorted.
Csr galerkin(const Csr& a, const std::vector<Index>& agg, Index nc) {
  const std::int64_t n = a.rows();
  const auto* outer = a.outerIndexPtr();
  const auto* inner = a.innerIndexPtr();
  const double* v = a.valuePtr();
  // Members of each aggregate (CSR).
  std::vector<std::int64_t> start(nc + 1, 0);
  for (std::int64_t i = 0; i < n; ++i) ++start[agg[i] + 1];
  for (Index c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<Index> members(n);
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::int64_t i = 0; i < n; ++i) members[fill[agg[i]]++] = static_cast<Index>(i);
  }
  struct Scratch {
    std::vector<Index> stamp, slot;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<std::int64_t> counts(nc + 1, 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nc, 1024), [&](const auto& range) {
    Scratch& s = scratch.local();
    if (s.stamp.empty()) s.stamp.assign(nc, -1);
    for (Index c = range.begin(); c != range.end(); ++c) {
      std::int64_t k = 0;
      for (auto m = start[c]; m < start[c + 1]; ++m) {
        const Index i = members[m];
        for (auto e = outer[i]; e < outer[i + 1]; ++e) {
          const Index cj = agg[inner[e]];
          if (s.stamp[cj] != c) {
            s.stamp[cj] = c;
            ++k;
          }
        }
      }
      counts[c + 1] = k;
    }
  });
  for (Index c = 0; c < nc; ++c) counts[c + 1] += counts[c];
  Csr ac(nc, nc);
  ac.makeCompressed();
  ac.resizeNonZeros(counts[nc]);
  auto* co = ac.outerIndexPtr();
  auto* ci = ac.innerIndexPtr();
  double* cv = ac.valuePtr();
  for (Index c = 0; c <= nc; ++c) co[c] = static_cast<Csr::StorageIndex>(counts[c]);
  for (auto& s : scratch) std::fill(s.stamp.begin(), s.stamp.end(), -1);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nc, 1024), [&](const auto& range) {
    Scratch& s = scratch.local();
    if (s.stamp.empty()) s.stamp.assign(nc, -1);
    if (s.slot.empty()) s.slot.assign(nc, 0);
    std::vector<std::pair<Index, double>> row;
    for (Index c = range.begin(); c != range.end(); ++c) {
      row.clear();
      for (auto m = start[c]; m < start[c + 1]; ++m) {
        const Index i = members[m];
        for (auto e = outer[i]; e < outer[i + 1]; ++e) {
          const Index cj = agg[inner[e]];
          if (s.stamp[cj] != c) {
            s.stamp[cj] = c;
            s.slot[cj] = static_cast<Index>(row.size());
            row.emplace_back(cj, 0.0);
          }
          row[s.slot[cj]].second += v[e];
        }
      }
      std::sort(row.begin(), row.end());
      std::int64_t p = counts[c];
      for (const auto& [col, val] : row) {
        ci[p] = col;
        cv[p] = val;
        ++p;
      }
    }
  });
  return ac;
}

// l1-Jacobi (Baker, Falgout, Kolev, Yang 2011): D_ii = sum_j |a_ij|, a convergent
// smoother without a damping parameter, robust to conductivity jumps and distortion.
Eigen::VectorXd l1_inverse_diagonal(const Csr& a) {
  Eigen::VectorXd d(a.rows());
  const auto* outer = a.outerIndexPtr();
  const double* v = a.valuePtr();
  parallel_rows(a.rows(), [&](std::int64_t i) {
    double s = 0;
    for (auto e = outer[i]; e < outer[i + 1]; ++e) s += std::abs(v[e]);
    d[i] = s > 0 ? 1.0 / s : 0.0;
  });
  return d;
}

}  // namespace

void csr_multiply(const Csr& a, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  const auto* outer = a.outerIndexPtr();
  const auto* inner = a.innerIndexPtr();
  const double* v = a.valuePtr();
  y.resize(a.rows());
  parallel_rows(a.rows(), [&](std::int64_t i) {
    double s = 0;
    for (auto e = outer[i]; e < outer[i + 1]; ++e) s += v[e] * x[inner[e]];
    y[i] = s;
  });
}

double parallel_dot(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<Eigen::Index>(0, a.size(), 1 << 14), 0.0,
      [&](const tbb::blocked_range<Eigen::Index>& r, double s) {
        return s + a.segment(r.begin(), r.size()).dot(b.segment(r.begin(), r.size()));
      },
      [](double x, double y) { return x + y; });
}

bool AggregationAmg::build(const Csr& a) {
  levels_.clear();
  levels_.reserve(kMaxLevels);
  levels_.emplace_back();
  levels_[0].a = &a;
  while (true) {
    Level& l = levels_.back();
    const Csr& m = *l.a;
    l.inv_diag = l1_inverse_diagonal(m);
    if (m.rows() <= kCoarsestSize || static_cast<int>(levels_.size()) == kMaxLevels) break;
    l.num_coarse = aggregate(m, l.aggregate);
    // Coarsening stalled (e.g. no strong couplings left): stop here.
    if (l.num_coarse > 0.8 * m.rows()) {
      l.aggregate.clear();
      l.num_coarse = 0;
      break;
    }
    Csr coarse = galerkin(m, l.aggregate, l.num_coarse);
    levels_.emplace_back();
    Level& c = levels_.back();
    c.own = std::move(coarse);
    c.a = &c.own;  // stable: levels_ never reallocates (reserved)
  }
  Eigen::SparseMatrix<double> last = *levels_.back().a;
  coarsest_.compute(last);
  scratch_.assign(levels_.size(), Scratch{});
  for (std::size_t l = 0; l + 1 < levels_.size(); ++l) {
    Scratch& s = scratch_[l];
    const Eigen::Index n = levels_[l].a->rows(), nc = levels_[l].num_coarse;
    allocate(s.t, n);
    allocate(s.rc, nc);
    allocate(s.ec, nc);
    if (l > 0) {  // the K-cycle runs on the coarse levels only
      for (Eigen::VectorXd* v : {&s.c1, &s.v1, &s.c2, &s.v2, &s.rr}) allocate(*v, n);
    }
  }
  return coarsest_.info() == Eigen::Success;
}

double AggregationAmg::operator_complexity() const {
  double total = 0;
  for (const Level& l : levels_) total += static_cast<double>(l.a->nonZeros());
  return total / static_cast<double>(levels_[0].a->nonZeros());
}

void AggregationAmg::apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
  if (levels_.size() == 1) {
    z = coarsest_.solve(r);
    return;
  }
  cycle(0, r, z);
}

// One two-grid step at `level` with the coarse problem solved by coarse_solve.
void AggregationAmg::cycle(int level, const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
  const Level& l = levels_[level];
  Scratch& s = scratch_[level];
  const Csr& a = *l.a;
  const std::int64_t n = a.rows();
  z.resize(n);
  parallel_rows(n, [&](std::int64_t i) { z[i] = l.inv_diag[i] * r[i]; });  // pre-smoothing
  csr_residual(a, z, r, s.t);
  s.rc.setZero();
  for (std::int64_t i = 0; i < n; ++i) s.rc[l.aggregate[i]] += s.t[i];  // P^T t
  coarse_solve(level + 1, s.rc, s.ec);
  parallel_rows(n, [&](std::int64_t i) { z[i] += s.ec[l.aggregate[i]]; });
  csr_residual(a, z, r, s.t);
  parallel_rows(n, [&](std::int64_t i) { z[i] += l.inv_diag[i] * s.t[i]; });  // post-smoothing
}

// Approximate A_level^-1 b: exact on the coarsest level, else the K-cycle: up to two
// flexible-CG steps preconditioned by cycle(level) (Notay & Vassilevski 2008).
void AggregationAmg::coarse_solve(int level, const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  if (level == static_cast<int>(levels_.size()) - 1) {
    x = coarsest_.solve(b);
    return;
  }
  const Csr& a = *levels_[level].a;
  Scratch& s = scratch_[level];
  cycle(level, b, s.c1);
  csr_multiply(a, s.c1, s.v1);
  const double rho1 = parallel_dot(s.c1, s.v1), alpha1 = parallel_dot(s.c1, b);
  if (!(rho1 > 0)) {
    x = s.c1;
    return;
  }
  s.rr = b - (alpha1 / rho1) * s.v1;
  if (s.rr.norm() <= kKCycleTrust * b.norm()) {
    x = (alpha1 / rho1) * s.c1;
    return;
  }
  cycle(level, s.rr, s.c2);
  csr_multiply(a, s.c2, s.v2);
  const double gamma = parallel_dot(s.c2, s.v1), beta = parallel_dot(s.c2, s.v2),
               alpha2 = parallel_dot(s.c2, s.rr);
  const double rho2 = beta - gamma * gamma / rho1;
  if (!(rho2 > 0)) {
    x = (alpha1 / rho1) * s.c1;
    return;
  }
  x = (alpha1 / rho1 - gamma * alpha2 / (rho1 * rho2)) * s.c1 + (alpha2 / rho2) * s.c2;
}

FcgResult flexible_cg(const Csr& a, const Eigen::VectorXd& b, const AggregationAmg& amg,
                      double tolerance, int max_iterations, Eigen::VectorXd& x) {
  FcgResult res;
  const std::int64_t n = a.rows();
  allocate(x, n);
  const double bnorm = std::sqrt(parallel_dot(b, b));
  if (bnorm == 0) {
    res.converged = true;
    return res;
  }
  Eigen::VectorXd r, z, p, q;
  for (Eigen::VectorXd* v : {&r, &z, &p, &q}) allocate(*v, n);
  r = b;
  amg.apply(r, z);
  p = z;
  while (res.iterations < max_iterations) {
    csr_multiply(a, p, q);
    const double pq = parallel_dot(p, q);
    if (!(pq > 0)) break;
    const double alpha = parallel_dot(p, r) / pq;
    parallel_rows(n, [&](std::int64_t i) {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
    });
    ++res.iterations;
    res.relative_residual = std::sqrt(parallel_dot(r, r)) / bnorm;
    if (res.relative_residual <= tolerance) {
      res.converged = true;
      break;
    }
    amg.apply(r, z);
    // FCG(1): the new direction A-orthogonal to the previous one.
    const double beta = parallel_dot(z, q) / pq;
    parallel_rows(n, [&](std::int64_t i) { p[i] = z[i] - beta * p[i]; });
  }
  return res;
}

}  // namespace voxmesh::fem::detail
