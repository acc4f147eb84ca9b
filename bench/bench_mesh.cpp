// Benchmarks of the voxel path on the 1 mm 4-shell phantom (200^3 voxels, 3.3 M tissue
// voxels, 16.3 M tets): meshing alone (isotropic and graded) and binary VTU writing,
// reported as elements/s.
// Run: build/bench/voxmesh_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/report.h"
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

// Meshes the phantom with `o` per iteration; elements and elements/s as counters.
void mesh_phantom(benchmark::State& state, const pipeline::VoxelMeshOptions& o) {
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

void BM_MeshPhantom(benchmark::State& state) {
  pipeline::VoxelMeshOptions o;
  o.element = static_cast<voxel::ElementType>(state.range(0));
  o.shift.surface_factor = o.shift.interface_factor = state.range(1) / 100.0;
  mesh_phantom(state, o);
}
BENCHMARK(BM_MeshPhantom)
    ->ArgsProduct({{static_cast<int>(voxel::ElementType::kHex),
                    static_cast<int>(voxel::ElementType::kTet5),
                    static_cast<int>(voxel::ElementType::kTet6)},
                   {0, 30}})
    ->ArgNames({"element", "shift%"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// Graded meshes (e_max = 2^level e_min) of the same phantom; element 0 = hex stands for
// hybrid (hex + tet + pyramid transitions).
void BM_MeshPhantomGraded(benchmark::State& state) {
  pipeline::VoxelMeshOptions o;
  o.element = static_cast<voxel::ElementType>(state.range(0));
  o.octree.max_level = static_cast<int>(state.range(1));
  mesh_phantom(state, o);
}
BENCHMARK(BM_MeshPhantomGraded)
    ->ArgsProduct({{static_cast<int>(voxel::ElementType::kHex),
                    static_cast<int>(voxel::ElementType::kTet5),
                    static_cast<int>(voxel::ElementType::kTet6)},
                   {1, 3}})
    ->ArgNames({"element", "level"})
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

// Topology of the 1 mm phantom's tet5 mesh (16.3 M tets, 3.3 M nodes): node-to-cell
// incidence, all faces, boundary faces only. Counters give the bytes each result holds
// (the structures' own memory; the process peak comes from /usr/bin/time -v on a
// --benchmark_filter run).
const mesh::Mesh& phantom_tet5() {
  static const mesh::Mesh m = [] {
    pipeline::VoxelMeshOptions o;
    o.element = voxel::ElementType::kTet5;
    return pipeline::mesh_label_image(phantom_1mm(), o).value().mesh;
  }();
  return m;
}

void BM_Incidence(benchmark::State& state) {
  const mesh::Mesh& m = phantom_tet5();
  double bytes = 0;
  for (auto _ : state) {
    const mesh::NodeCells inc = mesh::node_cells(m);
    bytes = static_cast<double>(inc.start.size() * sizeof(inc.start[0]) +
                                inc.cells.size() * sizeof(inc.cells[0]));
    benchmark::DoNotOptimize(inc.cells.data());
  }
  state.counters["result_MB"] = bytes / 1e6;
  state.counters["cells_per_s"] = benchmark::Counter(static_cast<double>(m.num_cells()),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Incidence)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Faces(benchmark::State& state) {
  const mesh::Mesh& m = phantom_tet5();
  const mesh::NodeCells inc = mesh::node_cells(m);
  const auto selection = static_cast<mesh::FaceSelection>(state.range(0));
  mesh::FaceTable t;
  for (auto _ : state) {
    t = mesh::build_faces(m, inc, selection);
    benchmark::DoNotOptimize(t.faces.data());
  }
  state.counters["faces"] = static_cast<double>(t.num_faces);
  state.counters["boundary"] = static_cast<double>(t.num_boundary);
  state.counters["result_MB"] = static_cast<double>(t.faces.size() * sizeof(mesh::Face)) / 1e6;
  state.counters["cells_per_s"] = benchmark::Counter(static_cast<double>(m.num_cells()),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Faces)
    ->Arg(static_cast<int>(mesh::FaceSelection::kAll))
    ->Arg(static_cast<int>(mesh::FaceSelection::kBoundary))
    ->ArgName("selection")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

void BM_Quality(benchmark::State& state) {
  const mesh::Mesh& m = phantom_tet5();
  for (auto _ : state) {
    auto q = quality::measure_quality(m);
    benchmark::DoNotOptimize(q.total.volume);
  }
  state.counters["cells_per_s"] = benchmark::Counter(static_cast<double>(m.num_cells()),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Quality)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
