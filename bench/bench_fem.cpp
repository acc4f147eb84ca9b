// Benchmarks of the FE solver on hexahedral meshes of the 4-shell sphere phantom in a box
// of exterior medium (label 0 -> 5, sigma 0.33 S/m; the box is meshed whole), at 2 mm and
// 1 mm voxels (1 M and 8 M hexahedra): assembly, and CG with incomplete Cholesky or
// Jacobi on u = -z (E0 = 1 V/m) on the box faces. Counters: nodes, cells, matrix entries,
// iterations, setup/solve seconds, and the benchmark's own peak RSS (the process peak is
// reset through /proc/self/clear_refs before each run, so earlier benchmarks do not count;
// the cached mesh and matrix are part of it).
// Run: build/bench/voxmesh_bench --benchmark_filter=Fem
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "voxmesh/core/system.h"
#include "voxmesh/fem/assembly.h"
#include "voxmesh/fem/solve.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace {

using namespace voxmesh;

constexpr Label kFemExterior = 5;

// Resets VmHWM to the current RSS (Linux >= 4.0); peak_memory_bytes() then reports the
// peak since this call.
void fem_reset_peak_memory() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}

struct FemProblem {
  mesh::Mesh mesh;
  fem::ConductivityModel sigma;
  fem::DirichletCondition dirichlet;
  fem::SparseMatrix k;
};

const FemProblem& fem_problem(int voxel_mm, bool with_matrix) {
  static std::map<int, std::unique_ptr<FemProblem>> cache;
  auto& slot = cache[voxel_mm];
  if (!slot) {
    slot = std::make_unique<FemProblem>();
    validate::SpherePhantomOptions po;
    po.voxel_mm = voxel_mm;
    image::LabelImage image = validate::make_sphere_phantom(po).value();
    for (Label& l : image.labels()) {
      if (l == 0) l = kFemExterior;
    }
    pipeline::VoxelMeshOptions mo;
    mo.element = voxel::ElementType::kHex;
    slot->mesh = pipeline::mesh_label_image(image, mo).value().mesh;
    const double s[5] = {0.33, 1.79, 0.01, 0.43, 0.33};
    for (Label l = 1; l <= 5; ++l) slot->sigma.by_label[l] = {s[l - 1], s[l - 1]};
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    const mesh::Mesh& m = slot->mesh;
    for (std::int64_t p = 0; p < m.num_points(); ++p)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], m.point(p)[k]);
        hi[k] = std::max(hi[k], m.point(p)[k]);
      }
    for (std::int64_t p = 0; p < m.num_points(); ++p) {
      bool face = false;
      for (int k = 0; k < 3; ++k) {
        face = face || std::abs(m.point(p)[k] - lo[k]) < 1e-9 ||
               std::abs(m.point(p)[k] - hi[k]) < 1e-9;
      }
      if (face) {
        slot->dirichlet.nodes.push_back(static_cast<Index>(p));
        slot->dirichlet.values.push_back(-m.point(p)[2] * 1e-3);  // u = -E0 z, V
      }
    }
  }
  if (with_matrix && slot->k.rows() == 0) {
    slot->k = fem::assemble_stiffness(slot->mesh, slot->sigma).value();
  }
  return *slot;
}

void BM_FemAssemble(benchmark::State& state) {
  const FemProblem& p = fem_problem(static_cast<int>(state.range(0)), false);
  fem_reset_peak_memory();
  const double base = static_cast<double>(peak_memory_bytes());
  std::int64_t nnz = 0;
  for (auto _ : state) {
    auto k = fem::assemble_stiffness(p.mesh, p.sigma);
    if (!k) {
      state.SkipWithError(k.status().message().c_str());
      return;
    }
    nnz = k->nonZeros();
    benchmark::DoNotOptimize(k->valuePtr());
  }
  state.counters["nodes"] = static_cast<double>(p.mesh.num_points());
  state.counters["cells"] = static_cast<double>(p.mesh.num_cells());
  state.counters["nnz"] = static_cast<double>(nnz);
  state.counters["peak_GiB"] = static_cast<double>(peak_memory_bytes()) / (1 << 30);
  state.counters["added_GiB"] = (static_cast<double>(peak_memory_bytes()) - base) / (1 << 30);
}
BENCHMARK(BM_FemAssemble)
    ->Arg(2)
    ->Arg(1)
    ->ArgName("voxel_mm")
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

void BM_FemSolve(benchmark::State& state) {
  const FemProblem& p = fem_problem(static_cast<int>(state.range(0)), true);
  fem::SolveOptions o;
  const fem::Preconditioner kinds[3] = {fem::Preconditioner::kIncompleteCholesky,
                                        fem::Preconditioner::kJacobi,
                                        fem::Preconditioner::kAggregationAmg};
  const char* names[3] = {"IC", "Jacobi", "AMG"};
  o.preconditioner = kinds[state.range(1)];
  o.relative_tolerance = 1e-8;
  fem_reset_peak_memory();
  const double base = static_cast<double>(peak_memory_bytes());
  fem::SolveReport report;
  for (auto _ : state) {
    auto u =
        fem::solve_linear_system(p.k, Eigen::VectorXd::Zero(p.k.rows()), p.dirichlet, o, &report);
    if (!u) {
      state.SkipWithError(u.status().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(u->data());
  }
  state.counters["unknowns"] = static_cast<double>(report.unknowns);
  state.counters["iterations"] = report.iterations;
  state.counters["setup_s"] = report.setup_s;
  state.counters["cg_s"] = report.solve_s;
  state.counters["peak_GiB"] = static_cast<double>(peak_memory_bytes()) / (1 << 30);
  state.counters["added_GiB"] = (static_cast<double>(peak_memory_bytes()) - base) / (1 << 30);
  std::printf("# voxel %d mm, %s: %s\n", static_cast<int>(state.range(0)), names[state.range(1)],
              report.brief().c_str());
}
BENCHMARK(BM_FemSolve)
    ->ArgsProduct({{2, 1}, {0, 1, 2}})
    ->ArgNames({"voxel_mm", "precond"})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace
