#include "voxmesh/optimize/optimize.h"

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "cell_eval.h"
#include "costs.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::optimize {

namespace {

using detail::CellEval;
using detail::evaluate_cell;
using detail::is_bad;
using mesh::CellType;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Below the round check's tolerance (1e-9), so a cell the barrier accepts passes it.
constexpr double kFloorSlack = 1e-10;

bool is_volume(const mesh::Mesh& mesh, std::int64_t c) {
  return mesh::cell_dimension(mesh.cell_type(c)) == 3;
}

bool is_held(NodeRole r) { return r == NodeRole::kOnSurface || r == NodeRole::kOnCurve; }

int surface_count(NodeRole r) {
  return r == NodeRole::kOnSurface ? 1 : r == NodeRole::kOnCurve ? 2 : 0;
}

// Largest |phi| over the node's surfaces.
double surface_distance(const NodeConstraints& c, Index p, const double* x) {
  double d = 0;
  for (int k = 0; k < surface_count(c.role[p]); ++k) {
    d = std::max(d, std::abs(c.surfaces[c.surface[p][k]]->value(x, nullptr)));
  }
  return d;
}

// Mean edge length of the cells around a node.
double node_size(const mesh::Mesh& mesh, const mesh::NodeCells& inc, Index p) {
  double s = 0;
  int n = 0;
  for (const Index* c = inc.begin(p); c != inc.end(p); ++c) {
    if (!is_volume(mesh, *c)) continue;
    s += detail::mean_edge_length(mesh, *c);
    ++n;
  }
  return n > 0 ? s / n : 1.0;
}

// The exclusions of each node (node_constraints.h), as ranges into one sorted list.
struct ExclusionIndex {
  std::vector<std::size_t> order;  // indices into constraints.exclusions
  std::unordered_map<Index, std::array<std::size_t, 2>> range;  // node -> [begin, end)
  explicit ExclusionIndex(const NodeConstraints& c) {
    order.resize(c.exclusions.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return c.exclusions[a].node < c.exclusions[b].node;
    });
    for (std::size_t i = 0; i < order.size();) {
      std::size_t j = i;
      const Index p = c.exclusions[order[i]].node;
      while (j < order.size() && c.exclusions[order[j]].node == p) ++j;
      range[p] = {i, j};
      i = j;
    }
  }
  bool has(Index p) const { return range.count(p) > 0; }
  // Calls f(exclusion) for each exclusion of p.
  template <class F>
  void each(const NodeConstraints& c, Index p, const F& f) const {
    const auto it = range.find(p);
    if (it == range.end()) return;
    for (std::size_t k = it->second[0]; k < it->second[1]; ++k) f(c.exclusions[order[k]]);
  }
  // Largest c - phi over p's exclusions (<= 0: clear of all; -inf when none).
  double violation(const NodeConstraints& c, Index p, const double* x) const {
    double v = -std::numeric_limits<double>::infinity();
    each(c, p, [&](const Exclusion& e) {
      v = std::max(v, c.exclusion_clearance_mm - c.surfaces[e.field]->value(x, nullptr));
    });
    return v;
  }
};

// A violation is counted beyond this (mm): the squared hinge ends a hair inside its kink.
constexpr double kExclusionSlack = 1e-6;
// Row weight of a violated exclusion against a held surface in the projection's
// least-squares step (conflicting rows: the exclusion wins by this factor squared).
constexpr double kExclusionRowWeight = 30.0;

// glog (under Ceres) prints warnings about failed evaluations, which the shape barrier
// produces on purpose: raise its threshold while a solve runs.
class QuietGlog {
 public:
  QuietGlog() {
    std::lock_guard<std::mutex> lock(mutex());
    if (depth()++ == 0) {
      saved() = FLAGS_minloglevel;
      FLAGS_minloglevel = std::max(FLAGS_minloglevel, google::GLOG_FATAL);
    }
  }
  ~QuietGlog() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--depth() == 0) FLAGS_minloglevel = saved();
  }
  QuietGlog(const QuietGlog&) = delete;
  QuietGlog& operator=(const QuietGlog&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& depth() {
    static int d = 0;
    return d;
  }
  static int& saved() {
    static int s = 0;
    return s;
  }
};

struct FreeRegion {
  std::vector<Index> free_nodes;  // parameter blocks that may move
  std::vector<Index> cells;       // volume cells with a free node
  std::vector<char> is_free;      // #points
  std::vector<double> cell_size;  // mean edge length per entry of `cells`
  std::int64_t seeds = 0;         // bad cells + held nodes off their surfaces
};

class Optimizer {
 public:
  Optimizer(mesh::Mesh& mesh, const NodeConstraints& cons, const OptimizeOptions& opt,
            OptimizeReport& report)
      : mesh_(mesh),
        cons_(cons),
        opt_(opt),
        report_(report),
        inc_(mesh::node_cells(mesh)),
        excl_(cons) {
    threads_ = opt.num_threads > 0
                   ? opt.num_threads
                   : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    for (std::size_t i = 0; i < cons.anchors.size(); ++i) anchor_of_[cons.anchors[i].node] = i;
    for (Index p = 0; p < static_cast<Index>(mesh.num_points()); ++p) {
      if (is_held(cons.role[p])) held_.push_back(p);
      if (excl_.has(p)) excluded_.push_back(p);
    }
  }

  // Returns whether a round was restored (its result was worse than its start).
  bool run() {
    std::int64_t last_bad = std::numeric_limits<std::int64_t>::max();
    for (int round = 0; round < opt_.max_rounds; ++round) {
      FreeRegion region = build_region(round);
      if (region.free_nodes.empty()) {
        if (round == 0 && region.seeds > 0) {
          report_.notes.push_back("no node near the bad elements may move (all fixed)");
        }
        break;
      }
      report_.free_nodes = static_cast<std::int64_t>(region.free_nodes.size());
      report_.problem_cells = static_cast<std::int64_t>(region.cells.size());
      ++report_.rounds;
      // Positions to restore if the round makes things worse.
      std::vector<double> saved(3 * region.free_nodes.size());
      for (std::size_t i = 0; i < region.free_nodes.size(); ++i) {
        std::copy_n(mesh_.point(region.free_nodes[i]), 3, saved.data() + 3 * i);
      }
      const std::vector<CellEval> before = evaluate(region.cells);
      std::vector<char> frozen(mesh_.num_points(), 0);
      untangle(region, frozen);
      shape(region, before, frozen, opt_.region == Region::kAll && round == 0);
      project(region, frozen);
      const std::vector<CellEval> after = evaluate(region.cells);
      std::string why;
      if (worse(region, before, after, &why)) {
        for (std::size_t i = 0; i < region.free_nodes.size(); ++i) {
          std::copy_n(saved.data() + 3 * i, 3, mesh_.points.data() + 3 * region.free_nodes[i]);
        }
        report_.notes.push_back("round " + std::to_string(round + 1) + " restored: " + why);
        return true;
      }
      std::int64_t bad = 0;
      for (std::size_t i = 0; i < region.cells.size(); ++i) {
        bad += is_bad(after[i], mesh_.cell_type(region.cells[i]), opt_) ? 1 : 0;
      }
      for (Index p : region.free_nodes) {  // held nodes still off their surfaces
        if (!is_held(cons_.role[p])) continue;
        bad += surface_distance(cons_, p, mesh_.point(p)) >
               opt_.surface_tolerance * node_size(mesh_, inc_, p);
      }
      for (Index p : region.free_nodes) bad += violating(p) ? 1 : 0;
      if (bad == 0 || bad >= last_bad) break;  // done here, or no progress
      last_bad = bad;
    }
    return false;
  }

  // Held nodes farther than surface_tolerance x their size from their surfaces.
  std::int64_t held_off_surface() const {
    std::int64_t n = 0;
    for (Index p : held_) {
      n += surface_distance(cons_, p, mesh_.point(p)) >
           opt_.surface_tolerance * node_size(mesh_, inc_, p);
    }
    return n;
  }

 private:
  bool violating(Index p) const {
    return excl_.violation(cons_, p, mesh_.point(p)) > kExclusionSlack;
  }

  std::vector<CellEval> evaluate(const std::vector<Index>& cells) const {
    std::vector<CellEval> out(cells.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size(), 256), [&](auto r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = evaluate_cell(mesh_, cells[i]);
    });
    return out;
  }

  double target(Index c) const { return detail::quality_target(mesh_.cell_type(c), opt_); }

  // A round is worse when more of its cells are inverted; or, as many inverted, when a
  // cell valid before is inverted now, or the worst quality (per cell type) among the
  // cells valid before drops below both its start and the type's target.
  bool worse(const FreeRegion& region, const std::vector<CellEval>& before,
             const std::vector<CellEval>& after, std::string* why) const {
    std::int64_t inv0 = 0, inv1 = 0, broken = 0;
    constexpr int kSlots = mesh::kNumCellTypes;
    std::array<double, kSlots> min0, min1;
    min0.fill(std::numeric_limits<double>::infinity());
    min1.fill(std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < before.size(); ++i) {
      inv0 += before[i].inverted() ? 1 : 0;
      inv1 += after[i].inverted() ? 1 : 0;
      if (before[i].inverted()) continue;
      if (after[i].inverted()) {
        ++broken;
        continue;
      }
      const int t = mesh::cell_type_slot(mesh_.cell_type(region.cells[i]));
      min0[t] = std::min(min0[t], before[i].quality);
      min1[t] = std::min(min1[t], after[i].quality);
    }
    if (inv1 > inv0) {
      *why = std::to_string(inv1) + " inverted elements instead of " + std::to_string(inv0);
      return true;
    }
    if (inv1 < inv0) return false;
    if (broken > 0) {
      *why = std::to_string(broken) + " valid elements would be inverted";
      return true;
    }
    for (int t = 0; t < kSlots; ++t) {
      if (!std::isfinite(min0[t])) continue;
      const double floor =
          std::min(min0[t], detail::quality_target(mesh::kCellTypes[t].type, opt_));
      if (min1[t] < floor - 1e-9) {
        *why = std::string("the worst ") + mesh::kCellTypes[t].name + " would drop from " +
               fmt(min0[t]) + " to " + fmt(min1[t]);
        return true;
      }
    }
    return false;
  }

  FreeRegion build_region(int round) const {
    const std::int64_t np = mesh_.num_points(), nc = mesh_.num_cells();
    FreeRegion reg;
    reg.is_free.assign(np, 0);
    std::vector<char> in(np, 0);
    if (opt_.region == Region::kAll && round == 0) {
      std::fill(in.begin(), in.end(), 1);
    } else {
      std::vector<char> bad(nc, 0);
      tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nc, 4096), [&](auto r) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          if (is_volume(mesh_, c) && is_bad(evaluate_cell(mesh_, c), mesh_.cell_type(c), opt_)) {
            bad[c] = 1;
          }
        }
      });
      std::vector<char> off(held_.size(), 0);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, held_.size(), 256), [&](auto r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Index p = held_[i];
          const double tol = opt_.surface_tolerance * node_size(mesh_, inc_, p);
          off[i] = surface_distance(cons_, p, mesh_.point(p)) > tol ? 1 : 0;
        }
      });
      std::vector<Index> layer;
      for (std::int64_t c = 0; c < nc; ++c) {
        if (!bad[c]) continue;
        ++reg.seeds;
        const Index* nodes = mesh_.cell_nodes(c);
        for (int k = 0; k < mesh_.cell_size(c); ++k) {
          if (!in[nodes[k]]) {
            in[nodes[k]] = 1;
            layer.push_back(nodes[k]);
          }
        }
      }
      for (Index p : excluded_) {  // nodes inside an exclusion
        if (!violating(p)) continue;
        ++reg.seeds;
        if (!in[p]) {
          in[p] = 1;
          layer.push_back(p);
        }
      }
      for (std::size_t i = 0; i < held_.size(); ++i) {
        if (!off[i]) continue;
        ++reg.seeds;
        if (!in[held_[i]]) {
          in[held_[i]] = 1;
          layer.push_back(held_[i]);
        }
      }
      // Grow by rings of neighbours (nodes sharing a cell).
      grow_rings(layer, in, [](Index) { return true; });
    }
    std::vector<Index> cells;
    for (std::int64_t p = 0; p < np; ++p) {
      if (!in[p] || cons_.role[p] == NodeRole::kFixed || inc_.degree(static_cast<Index>(p)) == 0) {
        continue;
      }
      reg.is_free[p] = 1;
      reg.free_nodes.push_back(static_cast<Index>(p));
      for (const Index* c = inc_.begin(static_cast<Index>(p)); c != inc_.end(static_cast<Index>(p));
           ++c) {
        if (is_volume(mesh_, *c) && !repeats_node(*c)) cells.push_back(*c);
      }
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    reg.cells = std::move(cells);
    reg.cell_size.resize(reg.cells.size());
    for (std::size_t i = 0; i < reg.cells.size(); ++i) {
      reg.cell_size[i] = detail::mean_edge_length(mesh_, reg.cells[i]);
    }
    return reg;
  }

  // A cell naming a node twice cannot be a Ceres residual (one block twice) and cannot be
  // repaired by moving nodes: it stays out of the problem, its nodes free elsewhere.
  bool repeats_node(Index c) const {
    const Index* v = mesh_.cell_nodes(c);
    const int n = mesh_.cell_size(c);
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        if (v[a] == v[b]) return true;
      }
    }
    return false;
  }

  // The untangle threshold of a cell: beta x the ideal det of its size.
  double beta(Index c, double h) const {
    const double ideal =
        mesh_.cell_type(c) == CellType::kTetrahedron ? h * h * h / std::sqrt(2.0) : h * h * h;
    return std::max(opt_.untangle_beta * ideal, std::numeric_limits<double>::min());
  }

  std::vector<double*> blocks(Index c) {
    std::vector<double*> b(mesh_.cell_size(c));
    const Index* nodes = mesh_.cell_nodes(c);
    for (std::size_t k = 0; k < b.size(); ++k) b[k] = mesh_.points.data() + 3 * nodes[k];
    return b;
  }

  // Adds opt_.rings rings of neighbours (nodes sharing a cell) to the node set `in`,
  // starting from `layer` (consumed); only nodes `admit` accepts join.
  template <class Admit>
  void grow_rings(std::vector<Index>& layer, std::vector<char>& in, const Admit& admit) const {
    for (int ring = 0; ring < opt_.rings && !layer.empty(); ++ring) {
      std::vector<Index> next;
      for (Index p : layer) {
        for (const Index* c = inc_.begin(p); c != inc_.end(p); ++c) {
          const Index* nodes = mesh_.cell_nodes(*c);
          for (int k = 0; k < mesh_.cell_size(*c); ++k) {
            const Index q = nodes[k];
            if (!in[q] && admit(q)) {
              in[q] = 1;
              next.push_back(q);
            }
          }
        }
      }
      layer.swap(next);
    }
  }

  bool movable(const FreeRegion& reg, const std::vector<char>& frozen, Index p) const {
    return reg.is_free[p] && !frozen[p];
  }

  bool has_movable(const FreeRegion& reg, const std::vector<char>& frozen, Index c) const {
    const Index* nodes = mesh_.cell_nodes(c);
    for (int k = 0; k < mesh_.cell_size(c); ++k) {
      if (movable(reg, frozen, nodes[k])) return true;
    }
    return false;
  }

  // Surface and anchor residuals of the movable nodes.
  void add_node_residuals(ceres::Problem& problem, const FreeRegion& reg,
                          const std::vector<char>& frozen) {
    for (Index p : reg.free_nodes) {
      if (frozen[p]) continue;
      double* x = mesh_.points.data() + 3 * p;
      const int ns = surface_count(cons_.role[p]);
      const auto a = anchor_of_.find(p);
      if (ns == 0 && a == anchor_of_.end() && !excl_.has(p)) continue;
      const double h = node_size(mesh_, inc_, p);
      excl_.each(cons_, p, [&](const Exclusion& e) {
        problem.AddResidualBlock(
            detail::make_exclusion_cost(cons_.surfaces[e.field].get(), e.weight, h,
                                        cons_.exclusion_clearance_mm),
            nullptr, x);
      });
      for (int k = 0; k < ns; ++k) {
        problem.AddResidualBlock(
            detail::make_surface_cost(cons_.surfaces[cons_.surface[p][k]].get(),
                                      opt_.surface_weight, h),
            nullptr, x);
      }
      if (a != anchor_of_.end()) {
        const Anchor& an = cons_.anchors[a->second];
        problem.AddResidualBlock(detail::make_anchor_cost(an.target.data(), an.weight, h), nullptr,
                                 x);
      }
    }
  }

  // Every parameter block of the problem that may not move is set constant.
  void set_constant_blocks(ceres::Problem& problem, const FreeRegion& reg,
                           const std::vector<char>& frozen) {
    std::vector<double*> params;
    problem.GetParameterBlocks(&params);
    for (double* x : params) {
      const Index p = static_cast<Index>((x - mesh_.points.data()) / 3);
      if (!movable(reg, frozen, p)) problem.SetParameterBlockConstant(x);
    }
  }

  // Untangling is a zero-residual problem (every hinge can vanish): Levenberg-Marquardt
  // with sparse normal Cholesky converges fast. The shape residuals mu - 1 cannot all
  // vanish (a large-residual problem): the Gauss-Newton model then promises a reduction
  // to zero, and LM crawls with tiny trust regions (measured: a single tet 200
  // iterations from mu 7 to 3.9). L-BFGS on the same cost reaches the optimum in about 10
  // iterations, its Wolfe line search backs off from steps where the barrier fails, and
  // it needs O(n) memory.
  StageReport solve(const std::string& name, ceres::Problem& problem, bool line_search) {
    StageReport st;
    st.name = name;
    const auto t0 = Clock::now();
    ceres::Solver::Options so;
    if (line_search) {
      so.minimizer_type = ceres::LINE_SEARCH;
      so.line_search_direction_type = ceres::LBFGS;
    } else {
      so.minimizer_type = ceres::TRUST_REGION;
      so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      // Measured on the 8 mm sphere phantom (6.4 k hexes held on label surfaces): CHOLMOD's
      // supernodal factorisation over Debian's ATLAS spent minutes per solve in dense
      // triangular solves (3-D meshes fill in), with OpenMP threads spinning beside it.
      // Conjugate gradients on the normal equations need only products with the sparse
      // Jacobian (memory and time linear in the problem) and LM tolerates inexact steps.
      // (Eigen's simplicial Cholesky: no solve finished within 200 s either.)
      so.linear_solver_type = ceres::CGNR;
      so.preconditioner_type = ceres::JACOBI;
    }
    so.num_threads = threads_;
    so.max_num_iterations = opt_.max_iterations;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = std::getenv("VOXMESH_OPT_DEBUG") != nullptr;
    // L-BFGS: a relative cost change of 1e-6 is far below what changes an element.
    so.function_tolerance = line_search ? 1e-6 : 1e-8;
    ceres::Solver::Summary sum;
    {
      QuietGlog quiet;
      ceres::Solve(so, &problem, &sum);
    }
    st.iterations = sum.num_successful_steps + sum.num_unsuccessful_steps;
    st.initial_cost = sum.initial_cost;
    st.final_cost = sum.final_cost;
    st.termination =
        std::string(ceres::TerminationTypeToString(sum.termination_type)) + ": " + sum.message;
    st.seconds = seconds_since(t0);
    return st;
  }

  // Stage 1: only when a problem cell has a sample below its threshold.
  void untangle(const FreeRegion& reg, const std::vector<char>& frozen) {
    StageReport st;
    st.name = "untangle";
    const auto t0 = Clock::now();
    // Half the threshold: the squared hinge approaches det = beta from below (its gradient
    // vanishes there), so a solved sample ends just under beta.
    auto below_threshold = [&](std::size_t i) {
      return evaluate_cell(mesh_, reg.cells[i]).min_det <
             0.5 * beta(reg.cells[i], reg.cell_size[i]);
    };
    auto below = [&]() {
      return tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(0, reg.cells.size(), 1024), std::int64_t{0},
          [&](const tbb::blocked_range<std::size_t>& r, std::int64_t n) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) n += below_threshold(i);
            return n;
          },
          std::plus<std::int64_t>());
    };
    std::int64_t count = below();
    if (count == 0) {
      st.termination = "skipped: no determinant below the threshold";
      st.seconds = seconds_since(t0);
      report_.stages.push_back(st);
      return;
    }
    const std::int64_t initial = count;
    if (opt_.laplacian_start) count = smooth_start(reg, frozen, count, below);
    std::string start = "";
    if (count < initial) {
      start = "Laplacian start: " + std::to_string(initial) + " -> " + std::to_string(count) +
              " elements below the threshold; ";
    }
    // First around the cells below the threshold only (their nodes grown by `rings` rings,
    // every other node constant), then, if cells are still below it, over the whole
    // region. A fold is local, and the hinges of cells far from it are zero and stay so:
    // measured on a fitted femur (58 k hexes, 29 k problem cells, a few below the
    // threshold after a projection), the whole-region solve took 91 iterations and 34 s.
    bool first = true;
    auto solves = [&](const std::vector<char>& fixed_here) {
      for (int solve_no = 0; solve_no < 3 && count > 0; ++solve_no) {
        ceres::Problem problem;
        for (std::size_t i = 0; i < reg.cells.size(); ++i) {
          const Index c = reg.cells[i];
          if (!has_movable(reg, fixed_here, c)) continue;
          problem.AddResidualBlock(
              detail::make_untangle_cost(mesh_.cell_type(c), beta(c, reg.cell_size[i])), nullptr,
              blocks(c));
        }
        // No surface or anchor residuals here: they cannot all vanish, and with them LM no
        // longer solves a zero-residual problem (measured, 8 mm phantom held on its label
        // surfaces: 603 iterations, 37 s, 6 cells still below the threshold). Held nodes
        // move only as far as the hinges push them; the shape stage pulls them back.
        set_constant_blocks(problem, reg, fixed_here);
        StageReport s = solve("untangle", problem, false);
        if (first) {
          st = s;
          first = false;
        } else {
          st.iterations += s.iterations;
          st.final_cost = s.final_cost;
          st.termination = s.termination;
        }
        const std::int64_t now = below();
        const bool progress = now < count;
        count = now;
        if (!progress) break;
      }
    };
    if (count > 0) {
      std::vector<char> near(mesh_.num_points(), 0);
      std::vector<Index> layer;
      for (std::size_t i = 0; i < reg.cells.size(); ++i) {
        if (!below_threshold(i)) continue;
        const Index c = reg.cells[i];
        const Index* nodes = mesh_.cell_nodes(c);
        for (int k = 0; k < mesh_.cell_size(c); ++k) {
          if (!near[nodes[k]] && movable(reg, frozen, nodes[k])) {
            near[nodes[k]] = 1;
            layer.push_back(nodes[k]);
          }
        }
      }
      grow_rings(layer, near, [&](Index q) { return movable(reg, frozen, q); });
      std::vector<char> local = frozen;
      for (Index p : reg.free_nodes) local[p] = local[p] || !near[p];
      solves(local);
      if (count > 0) solves(frozen);
    }
    if (st.termination.empty()) st.termination = "no solve needed";
    st.termination =
        start + st.termination + " (" + std::to_string(count) + " elements below the threshold)";
    st.seconds = seconds_since(t0);
    report_.stages.push_back(st);
  }

  // A starting point for untangling: Laplacian smoothing (Jacobi, edge neighbours) of the
  // free interior nodes, kept only if fewer cells end below the threshold. Folds a node
  // moved past its neighbours are local minima of the hinge; the average of the
  // neighbours is usually on the right side again.
  template <class Below>
  std::int64_t smooth_start(const FreeRegion& reg, const std::vector<char>& frozen,
                            std::int64_t count, const Below& below) {
    std::vector<Index> nodes;
    for (Index p : reg.free_nodes) {
      if (cons_.role[p] == NodeRole::kFree && !frozen[p] && anchor_of_.count(p) == 0 &&
          !excl_.has(p)) {
        nodes.push_back(p);
      }
    }
    if (nodes.empty()) return count;
    std::vector<double> saved(3 * nodes.size()), next(3 * nodes.size());
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      std::copy_n(mesh_.point(nodes[i]), 3, saved.data() + 3 * i);
    }
    for (int it = 0; it < 10; ++it) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 256), [&](auto r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Index p = nodes[i];
          double sum[3] = {0, 0, 0};
          int n = 0;
          for (const Index* c = inc_.begin(p); c != inc_.end(p); ++c) {
            const mesh::CellTypeInfo& info = mesh::cell_info(mesh_.cell_type(*c));
            const Index* v = mesh_.cell_nodes(*c);
            for (int e = 0; e < info.num_edges; ++e) {
              const Index a = v[info.edges[e][0]], b = v[info.edges[e][1]];
              if (a != p && b != p) continue;
              const double* q = mesh_.point(a == p ? b : a);
              for (int d = 0; d < 3; ++d) sum[d] += q[d];
              ++n;
            }
          }
          for (int d = 0; d < 3; ++d) next[3 * i + d] = n > 0 ? sum[d] / n : mesh_.point(p)[d];
        }
      });
      for (std::size_t i = 0; i < nodes.size(); ++i) {
        std::copy_n(next.data() + 3 * i, 3, mesh_.points.data() + 3 * nodes[i]);
      }
    }
    const std::int64_t now = below();
    if (now < count) return now;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      std::copy_n(saved.data() + 3 * i, 3, mesh_.points.data() + 3 * nodes[i]);
    }
    return count;
  }

  // Stage 2: the barrier. Cells still inverted keep their nodes (frozen), so every cell
  // with a moving node starts valid.
  void shape(const FreeRegion& reg, const std::vector<CellEval>& round_start,
             std::vector<char>& frozen, bool whole) {
    const auto t0 = Clock::now();
    const std::vector<CellEval> evals = evaluate(reg.cells);
    // Per cell the floor of the round check (worse()) made a barrier of the cost: no cell
    // valid at the start may end below min(its start quality, its target), so the line
    // search never accepts what the round would restore, and a surface residual that
    // cannot be met without spoiling a cell stops short instead. The quality at the start
    // of this stage is included so that a cell the untangling left lower still evaluates.
    std::vector<double> floors(reg.cells.size(), -std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < reg.cells.size(); ++i) {
      if (round_start[i].inverted() || evals[i].inverted()) continue;
      floors[i] =
          std::min({round_start[i].quality, evals[i].quality, target(reg.cells[i])}) - kFloorSlack;
    }
    for (std::size_t i = 0; i < reg.cells.size(); ++i) {
      if (evals[i].inverted()) {
        const Index* nodes = mesh_.cell_nodes(reg.cells[i]);
        for (int k = 0; k < mesh_.cell_size(reg.cells[i]); ++k) frozen[nodes[k]] = 1;
      }
    }
    // Where shape work is needed: nodes of cells below a target, held nodes off their
    // surfaces, anchored nodes; grown by `rings` rings of movable nodes. Everything else
    // of the region keeps its place in this stage (after a good untangling most of the
    // region meets the targets, and the stage's cost is per element). Region kAll in its
    // first round shapes every free node.
    std::vector<Index> layer;
    std::vector<char> in(mesh_.num_points(), 0);
    auto seed = [&](Index p) {
      if (movable(reg, frozen, p) && !in[p]) {
        in[p] = 1;
        layer.push_back(p);
      }
    };
    for (std::size_t i = 0; i < reg.cells.size(); ++i) {
      const Index c = reg.cells[i];
      if (!is_bad(evals[i], mesh_.cell_type(c), opt_)) continue;
      const Index* nodes = mesh_.cell_nodes(c);
      for (int k = 0; k < mesh_.cell_size(c); ++k) seed(nodes[k]);
    }
    for (Index p : reg.free_nodes) {
      if (anchor_of_.count(p) > 0 || violating(p) ||
          (is_held(cons_.role[p]) && surface_distance(cons_, p, mesh_.point(p)) >
                                         opt_.surface_tolerance * node_size(mesh_, inc_, p))) {
        seed(p);
      }
    }
    if (layer.empty() && !whole) {
      StageReport st;
      st.name = "shape";
      st.termination = "skipped: every element of the region meets the targets";
      st.seconds = seconds_since(t0);
      report_.stages.push_back(st);
      return;
    }
    std::vector<char> fixed_here = frozen;  // nodes this stage does not move
    if (!whole) {
      grow_rings(layer, in, [&](Index q) { return movable(reg, frozen, q); });
      for (Index p : reg.free_nodes) {
        if (!in[p]) fixed_here[p] = 1;
      }
    }
    shape_solve(reg, floors, fixed_here, t0);
  }

  void shape_solve(const FreeRegion& reg, const std::vector<double>& floors,
                   const std::vector<char>& frozen, Clock::time_point t0) {
    ceres::Problem problem;
    for (std::size_t i = 0; i < reg.cells.size(); ++i) {
      const Index c = reg.cells[i];
      if (!has_movable(reg, frozen, c)) continue;
      problem.AddResidualBlock(detail::make_shape_cost(mesh_.cell_type(c), floors[i]), nullptr,
                               blocks(c));
    }
    add_node_residuals(problem, reg, frozen);
    StageReport st;
    if (problem.NumResidualBlocks() == 0) {
      st.name = "shape";
      st.termination = "skipped: no valid element with a moving node";
    } else {
      set_constant_blocks(problem, reg, frozen);
      st = solve("shape", problem, true);
    }
    st.seconds = seconds_since(t0);
    report_.stages.push_back(st);
  }

  // Quality acceptance of a node move: every cell around it valid and not below the lower
  // of its previous quality and its target.
  bool acceptable(Index p, const std::vector<double>& floor) const {
    std::size_t i = 0;
    for (const Index* c = inc_.begin(p); c != inc_.end(p); ++c) {
      if (!is_volume(mesh_, *c)) continue;
      const CellEval e = evaluate_cell(mesh_, *c);
      if (e.inverted() || e.quality < floor[i++] - 1e-12) return false;
    }
    return true;
  }

  // Whether moving p kept each of its exclusions no deeper than before: phi_e not below
  // min(its previous value, the clearance).
  bool exclusions_kept(Index p, const std::vector<double>& before) const {
    std::size_t i = 0;
    bool ok = true;
    excl_.each(cons_, p, [&](const Exclusion& e) {
      const double phi = cons_.surfaces[e.field]->value(mesh_.point(p), nullptr);
      ok = ok && phi >= std::min(before[i], cons_.exclusion_clearance_mm) - 1e-12;
      ++i;
    });
    return ok;
  }

  // Stage 3: Newton steps of held nodes onto phi = 0 (minimum-norm step for the two
  // surfaces of a curve node), halved until acceptable, else left where the solve put them.
  // A violated exclusion is one more constraint row, phi_e = clearance + tol / 4 (a little
  // beyond the hinge's kink, where the shape stage's squared hinge leaves a node); rows
  // that conflict (a held surface inside the neighbour, or on its interface: parallel
  // gradients) get the regularised least-squares compromise, the exclusion rows weighted
  // kExclusionRowWeight: non-penetration first. No step takes an exclusion deeper.
  void project(const FreeRegion& reg, const std::vector<char>& frozen) {
    StageReport st;
    st.name = "project";
    const auto t0 = Clock::now();
    std::int64_t nodes = 0, moved = 0, remaining = 0, still_inside = 0;
    std::vector<double> floor, excl_before;
    for (Index p : reg.free_nodes) {
      const int ns = surface_count(cons_.role[p]);
      if (frozen[p] || (ns == 0 && !(excl_.has(p) && violating(p)))) continue;
      ++nodes;
      double* x = mesh_.points.data() + 3 * p;
      const double tol = opt_.surface_tolerance * node_size(mesh_, inc_, p);
      bool any = false;
      for (int it = 0; it < 8; ++it) {
        Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor, 8, 3> g(0, 3);
        Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1> r(0);
        double off = 0;
        const auto add_row = [&](const SurfaceField& f, double goal, bool always,
                                 double row_weight) {
          double gr[3];
          const double phi = f.value(x, gr);
          if (!always && phi >= goal - 0.25 * tol) return phi;
          const Eigen::Index k = g.rows();
          if (k >= 8) return phi;
          g.conservativeResize(k + 1, 3);
          r.conservativeResize(k + 1);
          g.row(k) = row_weight * Eigen::RowVector3d(gr[0], gr[1], gr[2]);
          r[k] = row_weight * (phi - goal);
          return phi;
        };
        for (int k = 0; k < ns; ++k) {
          const double phi = add_row(*cons_.surfaces[cons_.surface[p][k]], 0, true, 1.0);
          off = std::max(off, std::abs(phi) - 0.5 * tol);
        }
        excl_before.clear();
        excl_.each(cons_, p, [&](const Exclusion& e) {
          const double goal = cons_.exclusion_clearance_mm + 0.25 * tol;
          const double phi = add_row(*cons_.surfaces[e.field], goal, false, kExclusionRowWeight);
          excl_before.push_back(phi);
          if (phi < cons_.exclusion_clearance_mm + kExclusionSlack) off = std::max(off, 1.0);
        });
        if (off <= 0 || g.rows() == 0) break;
        // Regularised minimum-norm step for rows [first, end) of g.
        const auto step = [&](Eigen::Index first) -> Eigen::Vector3d {
          const Eigen::Index n = g.rows() - first;
          if (n <= 0) return Eigen::Vector3d::Zero();
          const Eigen::MatrixXd gs = g.bottomRows(n);
          const Eigen::MatrixXd gg = gs * gs.transpose();
          const double reg_eps = 1e-9 * std::max(1.0, gg.trace());
          const Eigen::VectorXd y =
              (gg + reg_eps * Eigen::MatrixXd::Identity(n, n)).ldlt().solve(r.tail(n));
          const Eigen::Vector3d d = -gs.transpose() * y;
          return d.allFinite() ? d : Eigen::Vector3d::Zero();
        };
        const Eigen::Vector3d dx = step(0);
        if (dx.squaredNorm() == 0) break;
        floor.clear();
        for (const Index* c = inc_.begin(p); c != inc_.end(p); ++c) {
          if (!is_volume(mesh_, *c)) continue;
          const CellEval e = evaluate_cell(mesh_, *c);
          floor.push_back(std::min(e.quality, target(*c)));
        }
        const Eigen::Vector3d x0(x[0], x[1], x[2]);
        const auto try_step = [&](const Eigen::Vector3d& d) {
          for (double a = 1; a >= 0.125; a *= 0.5) {
            for (int k = 0; k < 3; ++k) x[k] = x0[k] + a * d[k];
            if (acceptable(p, floor) && exclusions_kept(p, excl_before)) return true;
          }
          return false;
        };
        bool ok = try_step(dx);
        // Else the exclusions alone (the surface left where it is): out of the neighbour
        // with the smallest move.
        if (!ok && g.rows() > ns) {
          const Eigen::Vector3d de = step(ns);
          ok = de.squaredNorm() > 0 && try_step(de);
        }
        if (!ok) {
          for (int d = 0; d < 3; ++d) x[d] = x0[d];
          break;
        }
        any = true;
      }
      moved += any ? 1 : 0;
      remaining += ns > 0 && surface_distance(cons_, p, x) > tol ? 1 : 0;
      still_inside += violating(p) ? 1 : 0;
    }
    if (nodes == 0) {
      st.termination = "skipped: no moving node on a surface or in an exclusion";
    } else {
      st.termination = std::to_string(moved) + " of " + std::to_string(nodes) +
                       " held or excluded nodes moved, " + std::to_string(remaining) +
                       " beyond the tolerance";
      if (!excluded_.empty()) {
        st.termination += ", " + std::to_string(still_inside) + " violating an exclusion";
      }
    }
    st.seconds = seconds_since(t0);
    report_.stages.push_back(st);
  }

  mesh::Mesh& mesh_;
  const NodeConstraints& cons_;
  const OptimizeOptions& opt_;
  OptimizeReport& report_;
  const mesh::NodeCells inc_;
  int threads_ = 1;
  ExclusionIndex excl_;
  std::unordered_map<Index, std::size_t> anchor_of_;
  std::vector<Index> held_;
  std::vector<Index> excluded_;  // nodes with an exclusion
};

// Fewer inverted or bad elements; or as many, and a better worst quality or surface fit.
bool improved(const QualitySnapshot& b, const QualitySnapshot& a) {
  if (a.inverted_cells != b.inverted_cells) return a.inverted_cells < b.inverted_cells;
  if (a.violating_nodes != b.violating_nodes) return a.violating_nodes < b.violating_nodes;
  if (a.max_penetration_mm < b.max_penetration_mm - 1e-9) return true;
  if (a.below_targets != b.below_targets) return a.below_targets < b.below_targets;
  if (a.inverted_corners + a.inverted_gauss_points !=
      b.inverted_corners + b.inverted_gauss_points) {
    return a.inverted_corners + a.inverted_gauss_points <
           b.inverted_corners + b.inverted_gauss_points;
  }
  return (a.hexes > 0 && a.min_scaled_jacobian > b.min_scaled_jacobian + 1e-9) ||
         (a.hexes > 0 && a.p1_scaled_jacobian > b.p1_scaled_jacobian + 1e-9) ||
         (a.tets > 0 && a.min_dihedral_deg > b.min_dihedral_deg + 1e-9) ||
         a.surface_distance_mean < b.surface_distance_mean * (1 - 1e-6);
}

}  // namespace

const char* region_name(Region r) { return r == Region::kAll ? "all" : "bad"; }

Result<Region> parse_region(const std::string& name) {
  if (name == "bad") return Region::kBad;
  if (name == "all") return Region::kAll;
  return Status::error(ErrorCode::kInvalidArgument,
                       "region must be 'bad' or 'all', got '" + name + "'");
}

const char* optimize_outcome_name(OptimizeOutcome o) {
  switch (o) {
    case OptimizeOutcome::kDone:
      return "done";
    case OptimizeOutcome::kTargetMissed:
      return "target missed";
    case OptimizeOutcome::kUnchanged:
      return "unchanged";
  }
  return "unknown";
}

Status OptimizeOptions::validate() const {
  auto bad = [](const std::string& m) {
    return Status::error(ErrorCode::kInvalidArgument, "optimize options: " + m);
  };
  if (rings < 0) return bad("rings must be >= 0");
  if (!(target_scaled_jacobian >= 0 && target_scaled_jacobian <= 1)) {
    return bad("target scaled Jacobian must be in [0, 1]");
  }
  if (!(target_dihedral_deg >= 0 && target_dihedral_deg < 70.53)) {
    return bad("target dihedral angle must be in [0, 70.5) degrees");
  }
  if (!(untangle_beta > 0 && untangle_beta <= 1)) return bad("untangle beta must be in (0, 1]");
  if (max_iterations < 1) return bad("max iterations must be >= 1");
  if (max_rounds < 1) return bad("max rounds must be >= 1");
  if (!(surface_weight > 0 && std::isfinite(surface_weight))) {
    return bad("surface weight must be positive");
  }
  if (!(surface_tolerance > 0 && std::isfinite(surface_tolerance))) {
    return bad("surface tolerance must be positive");
  }
  if (num_threads < 0) return bad("num threads must be >= 0 (0: all)");
  return Status::ok();
}

QualitySnapshot measure_snapshot(const mesh::Mesh& mesh, const NodeConstraints& constraints,
                                 const OptimizeOptions& options) {
  const std::int64_t nc = mesh.num_cells();
  struct Acc {
    std::int64_t cells = 0, inv = 0, invc = 0, invg = 0, hexes = 0, tets = 0, below = 0;
    double min_tet = std::numeric_limits<double>::infinity();
  };
  std::vector<double> hex_q(nc, std::numeric_limits<double>::quiet_NaN());
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, nc, 4096), Acc{},
      [&](const tbb::blocked_range<std::int64_t>& r, Acc a) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          if (!is_volume(mesh, c)) continue;
          const CellType t = mesh.cell_type(c);
          const CellEval e = evaluate_cell(mesh, c);
          ++a.cells;
          a.inv += e.inverted() ? 1 : 0;
          a.invc += e.inverted_corners;
          a.invg += e.inverted_gauss;
          a.below += is_bad(e, t, options) ? 1 : 0;
          if (t == CellType::kHexahedron) {
            ++a.hexes;
            hex_q[c] = e.quality;
          } else if (t == CellType::kTetrahedron) {
            ++a.tets;
            a.min_tet = std::min(a.min_tet, e.quality);
          }
        }
        return a;
      },
      [](Acc a, const Acc& b) {
        a.cells += b.cells;
        a.inv += b.inv;
        a.invc += b.invc;
        a.invg += b.invg;
        a.hexes += b.hexes;
        a.tets += b.tets;
        a.below += b.below;
        a.min_tet = std::min(a.min_tet, b.min_tet);
        return a;
      });
  QualitySnapshot s;
  s.cells = acc.cells;
  s.inverted_cells = acc.inv;
  s.inverted_corners = acc.invc;
  s.inverted_gauss_points = acc.invg;
  s.hexes = acc.hexes;
  s.tets = acc.tets;
  s.below_targets = acc.below;
  s.min_dihedral_deg = acc.tets > 0 ? acc.min_tet : 0;
  if (acc.hexes > 0) {
    hex_q.erase(std::remove_if(hex_q.begin(), hex_q.end(), [](double v) { return std::isnan(v); }),
                hex_q.end());
    auto at = [&](double f) {
      const std::size_t k = static_cast<std::size_t>(f * static_cast<double>(hex_q.size() - 1));
      std::nth_element(hex_q.begin(), hex_q.begin() + k, hex_q.end());
      return hex_q[k];
    };
    s.p5_scaled_jacobian = at(0.05);
    s.p1_scaled_jacobian = at(0.01);
    s.min_scaled_jacobian = *std::min_element(hex_q.begin(), hex_q.end());
  }
  const std::int64_t np = mesh.num_points();
  if (static_cast<std::int64_t>(constraints.role.size()) == np &&
      static_cast<std::int64_t>(constraints.surface.size()) == np) {
    double sum = 0, mx = 0;
    std::int64_t n = 0;
    for (std::int64_t p = 0; p < np; ++p) {
      if (!is_held(constraints.role[p])) continue;
      const double d = surface_distance(constraints, static_cast<Index>(p), mesh.point(p));
      sum += d;
      mx = std::max(mx, d);
      ++n;
    }
    s.held_nodes = n;
    s.surface_distance_mean = n > 0 ? sum / n : 0;
    s.surface_distance_max = mx;
  }
  if (!constraints.exclusions.empty()) {
    // Per node: the smallest phi - clearance and the smallest phi over its exclusions.
    std::unordered_map<Index, std::array<double, 2>> worst;
    const int nf = static_cast<int>(constraints.surfaces.size());
    for (const Exclusion& e : constraints.exclusions) {
      if (e.node < 0 || e.node >= np || e.field < 0 || e.field >= nf) continue;
      const double phi = constraints.surfaces[e.field]->value(mesh.point(e.node), nullptr);
      auto [it, fresh] = worst.try_emplace(e.node, std::array<double, 2>{phi, phi});
      if (!fresh) it->second = {std::min(it->second[0], phi), std::min(it->second[1], phi)};
    }
    s.excluded_nodes = static_cast<std::int64_t>(worst.size());
    for (const auto& [node, w] : worst) {
      s.violating_nodes += w[0] < constraints.exclusion_clearance_mm - kExclusionSlack ? 1 : 0;
      if (w[1] < 0) {
        ++s.penetrating_nodes;
        s.max_penetration_mm = std::max(s.max_penetration_mm, -w[1]);
      }
    }
  }
  return s;
}

Result<OptimizeReport> optimize_mesh(mesh::Mesh& mesh, const NodeConstraints& constraints,
                                     const OptimizeOptions& options) {
  const auto t0 = Clock::now();
  if (Status s = options.validate(); !s) return s;
  if (mesh.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument, "optimize: the mesh has no volume cells");
  }
  if (mesh.num_cells() > kMaxIndex || mesh.num_points() > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge, "optimize: more than 2^31 cells or points");
  }
  if (Status s = constraints.validate(mesh.num_points()); !s) return s;
  for (double v : mesh.points) {
    if (!std::isfinite(v)) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "optimize: a node coordinate is not finite");
    }
  }

  OptimizeReport report;
  report.before = measure_snapshot(mesh, constraints, options);
  const std::vector<double> input = mesh.points;
  const bool needed = report.before.below_targets > 0 || options.region == Region::kAll ||
                      report.before.surface_distance_max > 0 || report.before.violating_nodes > 0;
  bool restored = false;
  std::int64_t off_surface = 0;
  std::optional<Optimizer> opt;
  if (needed) {
    opt.emplace(mesh, constraints, options, report);
    restored = opt->run();
  }
  report.after = measure_snapshot(mesh, constraints, options);
  const QualitySnapshot& b = report.before;
  if (report.after.inverted_cells > b.inverted_cells) {
    mesh.points = input;
    report.notes.push_back("the result had " + std::to_string(report.after.inverted_cells) +
                           " inverted elements: input positions restored");
    report.after = b;
  } else if (mesh.points != input && !improved(b, report.after)) {
    // Moved but no better (e.g. inverted elements whose nodes are all fixed): keep the
    // input, so a mesh that cannot be repaired comes back as it was.
    mesh.points = input;
    report.notes.push_back("no improvement: input positions restored");
    report.after = b;
  }
  const bool changed = mesh.points != input;
  if (opt) off_surface = opt->held_off_surface();  // at the final positions
  const QualitySnapshot& a = report.after;
  // Done only when every target is met: no element inverted or below its target, every
  // held node on its surface within tolerance, and no round thrown away.
  if (a.inverted_cells == 0 && a.below_targets == 0 && off_surface == 0 && a.violating_nodes == 0 &&
      !restored) {
    report.outcome = OptimizeOutcome::kDone;
  } else {
    report.outcome = changed ? OptimizeOutcome::kTargetMissed : OptimizeOutcome::kUnchanged;
    if (off_surface > 0) {
      report.notes.push_back(std::to_string(off_surface) +
                             " held nodes stay farther than surface_tolerance from their "
                             "surfaces");
    }
    if (a.inverted_cells > 0) {
      report.notes.push_back(std::to_string(a.inverted_cells) + " elements stay inverted");
    }
    if (a.violating_nodes > 0) {
      report.notes.push_back(std::to_string(a.violating_nodes) +
                             " nodes stay inside an exclusion's clearance (" +
                             std::to_string(a.penetrating_nodes) + " inside, deepest " +
                             fmt(a.max_penetration_mm) + " mm)");
    }
    if (a.hexes > 0 && a.min_scaled_jacobian < options.target_scaled_jacobian) {
      report.notes.push_back("min hex scaled Jacobian " + fmt(a.min_scaled_jacobian) +
                             " below the target " + fmt(options.target_scaled_jacobian));
    }
    if (a.tets > 0 && a.min_dihedral_deg < options.target_dihedral_deg) {
      report.notes.push_back("min tet dihedral angle " + fmt(a.min_dihedral_deg) +
                             " deg below the target " + fmt(options.target_dihedral_deg));
    }
  }
  if (!changed && needed && report.outcome == OptimizeOutcome::kUnchanged) {
    report.notes.push_back("no improvement possible: input positions kept");
  }
  report.seconds = seconds_since(t0);
  return report;
}

}  // namespace voxmesh::optimize
