// Benchmarks of the mesh optimiser (optimize.h): the tangled 4 mm sphere phantom (hex and
// tet5, interior nodes displaced at random by up to 0.7 edge, boundary and interfaces
// fixed) and a 1 M-element hex block with about 1 % of its elements tangled, region kBad.
// laplacian:0 measures the Ceres stages alone (no Laplacian start).
// Counters: inverted elements and worst quality before/after, Ceres iterations, seconds.
// Measured (2 shared cores, load average 10-14, so wall times are 3-5x the CPU's):
//   4 mm phantom hex, 51,104 cells, 14,342 inverted: 0 inverted, min SJ 0.947, 0.45 s
//   (the Laplacian start untangles it; shape skipped, targets met). tet5, 255,520 cells,
//   9,022 inverted: 0 inverted, min dihedral 18.8 degrees, 0.56 s. Without the
//   Laplacian start the hex case did not finish in 25 min (LM on 85 k parameters).
//   1 M hex block, 9,520 inverted (0.95 %), region kBad: 0 inverted, min SJ 0.306,
//   23.5 s wall, peak RSS 287 MB (/usr/bin/time -v, mesh generation included).
// Run: build/bench/voxmesh_bench --benchmark_filter=Optimize
//      (/usr/bin/time -v for the peak memory of one benchmark)
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/optimize/optimize.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace {

using namespace voxmesh;

// Boundary and interface nodes fixed, the rest free (what --fix-boundary does).
optimize::NodeConstraints fixed_boundary(const mesh::Mesh& m) {
  const mesh::NodeCells inc = mesh::node_cells(m);
  const mesh::FaceTable faces =
      mesh::build_faces(m, inc, mesh::FaceSelection::kBoundaryAndInterface);
  optimize::NodeConstraints c;
  c.role.assign(m.num_points(), optimize::NodeRole::kFree);
  c.surface.assign(m.num_points(), {-1, -1});
  for (const mesh::Face& f : faces.faces) {
    for (Index p : mesh::face_nodes(m, f)) {
      if (p >= 0) c.role[p] = optimize::NodeRole::kFixed;
    }
  }
  return c;
}

// Free nodes, each with probability `fraction`, displaced uniformly in a ball of radius
// `amount` x `edge`.
void tangle(mesh::Mesh& m, const optimize::NodeConstraints& c, double edge, double amount,
            double fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), pick(0, 1);
  for (std::int64_t p = 0; p < m.num_points(); ++p) {
    if (c.role[p] != optimize::NodeRole::kFree || pick(rng) >= fraction) continue;
    Eigen::Vector3d d;
    do {
      d = Eigen::Vector3d(u(rng), u(rng), u(rng));
    } while (d.squaredNorm() > 1);
    for (int k = 0; k < 3; ++k) m.points[3 * p + k] += amount * edge * d[k];
  }
}

void report(benchmark::State& state, const optimize::OptimizeReport& r) {
  int iterations = 0;
  double untangle = 0, shape = 0, project = 0;
  for (const auto& s : r.stages) {
    iterations += s.iterations;
    (s.name == "untangle" ? untangle : s.name == "shape" ? shape : project) += s.seconds;
  }
  state.counters["cells"] = static_cast<double>(r.before.cells);
  state.counters["inv_before"] = static_cast<double>(r.before.inverted_cells);
  state.counters["inv_after"] = static_cast<double>(r.after.inverted_cells);
  if (r.before.hexes > 0) {
    state.counters["sj_before"] = r.before.min_scaled_jacobian;
    state.counters["sj_after"] = r.after.min_scaled_jacobian;
    state.counters["sj_p1_after"] = r.after.p1_scaled_jacobian;
  }
  if (r.before.tets > 0) {
    state.counters["dih_before"] = r.before.min_dihedral_deg;
    state.counters["dih_after"] = r.after.min_dihedral_deg;
  }
  state.counters["below_after"] = static_cast<double>(r.after.below_targets);
  state.counters["iterations"] = iterations;
  state.counters["rounds"] = r.rounds;
  state.counters["free_nodes"] = static_cast<double>(r.free_nodes);
  state.counters["problem_cells"] = static_cast<double>(r.problem_cells);
  state.counters["s_untangle"] = untangle;
  state.counters["s_shape"] = shape;
  state.counters["s_project"] = project;
  state.counters["s_total"] = r.seconds;
  state.counters["outcome"] = static_cast<double>(r.outcome);
}

void BM_OptimizeTangledSphere(benchmark::State& state) {
  validate::SpherePhantomOptions po;
  po.voxel_mm = 4.0;
  const image::LabelImage image = validate::make_sphere_phantom(po).value();
  pipeline::VoxelMeshOptions o;
  o.element = static_cast<voxel::ElementType>(state.range(0));
  for (auto _ : state) {
    state.PauseTiming();
    mesh::Mesh m = pipeline::mesh_label_image(image, o).value().mesh;
    const optimize::NodeConstraints c = fixed_boundary(m);
    tangle(m, c, po.voxel_mm, 0.7, 1.0, 42);
    state.ResumeTiming();
    optimize::OptimizeOptions oo;
    oo.laplacian_start = state.range(1) != 0;
    auto r = optimize::optimize_mesh(m, c, oo);
    if (!r) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    report(state, *r);
    // VOXMESH_BENCH_OUT=dir: the tangled input and the result, for the referee.
    if (const char* dir = std::getenv("VOXMESH_BENCH_OUT")) {
      const std::string name = std::string(dir) + "/sphere4_" +
                               (state.range(0) == 0 ? "hex" : "tet5") + "_lap" +
                               std::to_string(state.range(1)) + ".vtu";
      if (Status s = io::write_mesh(m, name); !s) state.SkipWithError(s.message().c_str());
    }
  }
}
BENCHMARK(BM_OptimizeTangledSphere)
    ->ArgsProduct({{static_cast<int>(voxel::ElementType::kHex),
                    static_cast<int>(voxel::ElementType::kTet5)},
                   {1, 0}})
    ->ArgNames({"element", "laplacian"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

void BM_Optimize1MHexBlockRegionBad(benchmark::State& state) {
  image::LabelImage image(
      image::ImageGeometry::axis_aligned({100, 100, 100}, Eigen::Vector3d::Ones()).value());
  for (std::int64_t k = 0; k < 100; ++k) {
    for (std::int64_t j = 0; j < 100; ++j) {
      for (std::int64_t i = 0; i < 100; ++i) image.at(i, j, k) = 1;
    }
  }
  pipeline::VoxelMeshOptions o;
  for (auto _ : state) {
    state.PauseTiming();
    mesh::Mesh m = pipeline::mesh_label_image(image, o).value().mesh;
    const optimize::NodeConstraints c = fixed_boundary(m);
    // About 1 node in 70 moved by up to 0.9 edge: about 1 % of the elements tangled.
    tangle(m, c, 1.0, 0.9, 1.0 / 70, 7);
    state.ResumeTiming();
    optimize::OptimizeOptions oo;
    oo.num_threads = 2;
    auto r = optimize::optimize_mesh(m, c, oo);
    if (!r) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    report(state, *r);
  }
}
BENCHMARK(BM_Optimize1MHexBlockRegionBad)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
