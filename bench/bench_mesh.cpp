// Benchmarks of the voxel path on the 1 mm 4-shell phantom (200^3 voxels, 3.3 M tissue
// voxels, 16.3 M tets): meshing alone and binary VTU writing, reported as elements/s.
// Run: build/bench/voxmesh_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "voxmesh/io/mesh_io.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/phantom.h"

namespace {

using namespace voxmesh;

const image::LabelImage& phantom_1mm() {
  static const image::LabelImage image = [] {
    validate::SpherePhantomOptions o;
    o.voxel_mm = 1.0;
    return validate::make_sphere_phantom(o).value();
  }();
  return image;
}

void BM_MeshPhantom(benchmark::State& state) {
  pipeline::VoxelMeshOptions o;
  o.element = static_cast<voxel::ElementType>(state.range(0));
  o.shift.surface_factor = o.shift.interface_factor = state.range(1) / 100.0;
  std::int64_t cells = 0;
  for (auto _ : state) {
    auto r = pipeline::mesh_label_image(phantom_1mm(), o);
    if (!r) {
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    cells = r->mesh.num_cells();
    benchmark::DoNotOptimize(r->mesh.connectivity.data());
  }
  state.counters["elements"] = static_cast<double>(cells);
  state.counters["elements_per_s"] =
      benchmark::Counter(static_cast<double>(cells), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MeshPhantom)
    ->ArgsProduct({{static_cast<int>(voxel::ElementType::kHex),
                    static_cast<int>(voxel::ElementType::kTet5),
                    static_cast<int>(voxel::ElementType::kTet6)},
                   {0, 30}})
    ->ArgNames({"element", "shift%"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void BM_WriteMesh(benchmark::State& state, const char* ext) {
  pipeline::VoxelMeshOptions o;
  o.element = voxel::ElementType::kTet5;
  auto r = pipeline::mesh_label_image(phantom_1mm(), o);
  if (!r) {
    state.SkipWithError(r.status().message().c_str());
    return;
  }
  const std::string path =
      (std::filesystem::temp_directory_path() / "voxmesh_bench").string() + ext;
  for (auto _ : state) {
    auto s = io::write_mesh(r->mesh, path);
    if (!s) {
      state.SkipWithError(s.message().c_str());
      return;
    }
  }
  const double bytes = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
  state.counters["elements_per_s"] = benchmark::Counter(
      static_cast<double>(r->mesh.num_cells()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB_per_s"] =
      benchmark::Counter(bytes / 1e6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["file_MB"] = bytes / 1e6;
}
BENCHMARK_CAPTURE(BM_WriteMesh, vtu, ".vtu")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_WriteMesh, msh, ".msh")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_WriteMesh, vista, ".v")->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
