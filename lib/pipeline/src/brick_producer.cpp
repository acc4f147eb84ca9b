#include "voxmesh/pipeline/brick_producer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "voxel_coordinates.h"
#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::pipeline {

namespace detail {

void to_physical(const image::ImageGeometry& g, std::vector<double>& pts) {
  const Eigen::Matrix3d m = g.index_to_physical_matrix();
  const Eigen::Vector3d o = g.origin();
  const std::int64_t n = static_cast<std::int64_t>(pts.size() / 3);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, 1 << 14), [&](const auto& r) {
    for (std::int64_t i = r.begin(); i != r.end(); ++i) {
      double* p = pts.data() + 3 * i;
      const Eigen::Vector3d x = o + m * Eigen::Vector3d(p[0] - 0.5, p[1] - 0.5, p[2] - 0.5);
      p[0] = x[0];
      p[1] = x[1];
      p[2] = x[2];
    }
  });
}

}  // namespace detail

using detail::to_physical;

Status BrickMeshOptions::validate() const {
  VOXMESH_RETURN_IF_ERROR(bricks.validate());
  VOXMESH_RETURN_IF_ERROR(shift.validate());
  if (max_flatten_rounds < 0) {
    return Status::error(ErrorCode::kInvalidArgument, "flattening rounds must be >= 0");
  }
  VOXMESH_RETURN_IF_ERROR(octree.validate());
  return Status::ok();
}

voxel::GradedElement graded_element(voxel::ElementType element) {
  switch (element) {
    case voxel::ElementType::kTet5:
      return voxel::GradedElement::kTet5;
    case voxel::ElementType::kTet6:
      return voxel::GradedElement::kTet6;
    case voxel::ElementType::kHex:
      break;
  }
  return voxel::GradedElement::kHybrid;
}

namespace {

// Non-background voxels of the image (an upper bound of meshed bricks * e_min^3).
std::int64_t count_tissue_voxels(const image::LabelImage& image) {
  const auto& labels = image.labels();
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, labels.size(), 1 << 16), std::int64_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::int64_t n) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) n += labels[i] != kBackground;
        return n;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; });
}

std::int64_t estimate_bytes(const image::LabelImage& image, const BrickMeshOptions& options,
                            std::int64_t tissue_voxels) {
  const std::int64_t e = options.bricks.e_min;
  std::int64_t lattice = 1;
  for (int a = 0; a < 3; ++a) lattice *= (image.size()[a] + e - 1) / e + 1;
  // Bricks: at most one per tissue voxel; partial majorities can add a few, so bound by
  // all bricks when e > 1.
  const std::int64_t bricks = e == 1 ? tissue_voxels : std::min(lattice, tissue_voxels);
  const int per_brick = voxel::elements_per_brick(options.element);
  const int nodes_per_cell = mesh::num_cell_nodes(voxel::element_cell_type(options.element));
  const std::int64_t cells = bricks * per_brick;
  const std::int64_t nodes = std::min(lattice, bricks * 8);
  std::int64_t bytes = 0;
  bytes += e == 1 ? 0 : lattice * 2;                        // brick labels
  bytes += lattice * 4;                                     // lattice -> node id
  bytes += nodes * 24 * (options.shift.enabled() ? 2 : 1);  // positions (+ unshifted copy)
  bytes += cells * (nodes_per_cell * 4 + 2);                // connectivity + labels
  return bytes;
}

// Bricks -> octree -> graded elements -> (shift, recentre) -> physical coordinates.
Result<BrickMeshProduct> produce_graded(const image::LabelImage& image,
                                        const voxel::BrickGrid& grid,
                                        const BrickMeshOptions& options, PhaseTimer& timer,
                                        const ProgressCallback& progress) {
  report_progress(progress, "octree", 0.15);
  auto tree = voxel::CellOctree::build(grid, options.octree);
  if (!tree) return tree.status();
  timer.lap("octree");

  report_progress(progress, "elements", 0.3);
  auto graded = voxel::emit_graded_elements(grid, *tree, graded_element(options.element));
  if (!graded) return graded.status();
  timer.lap("elements");

  BrickMeshProduct out;
  out.octree = tree->report();
  out.graded = graded->report;
  out.bricks = tree->report().bricks;
  voxel::GradedNodes& nodes = graded->nodes;
  std::vector<double> unshifted;
  if (options.shift.enabled()) {
    report_progress(progress, "shift", 0.45);
    unshifted = nodes.lattice.positions;
    auto shifted = boundary::shift_nodes(grid, nodes.lattice, options.shift);
    if (!shifted) return shifted.status();
    out.shift = *shifted;
    voxel::recentre_nodes(nodes);
    timer.lap("shift");
  }
  out.mesh = std::move(graded->mesh);
  out.mesh.points = std::move(nodes.lattice.positions);
  nodes = {};  // free the lattice before the finishing stage
  to_physical(image.geometry(), out.mesh.points);
  if (options.shift.enabled()) {
    to_physical(image.geometry(), unshifted);
    out.mesh.point_data.set(
        mesh::Attribute::float64(boundary::kUnshiftedPositionAttribute, 3, std::move(unshifted)));
    if (graded_element(options.element) == voxel::GradedElement::kHybrid) {
      out.flatten = boundary::orient_boundary_quads(out.mesh, options.max_flatten_rounds);
    }
  }
  timer.lap("coordinates");
  out.phase_seconds = timer.phases();
  return out;
}

}  // namespace

Result<BrickMeshProduct> produce_brick_mesh(const image::LabelImage& image,
                                            const BrickMeshOptions& options,
                                            const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  PhaseTimer timer;
  const std::int64_t tissue = count_tissue_voxels(image);
  if (tissue == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "the image has no non-background voxel to mesh");
  }
  const std::int64_t need = estimate_bytes(image, options, tissue);
  const std::int64_t have = available_memory_bytes();
  if (have > 0 && need > have) {
    return Status::error(ErrorCode::kTooLarge,
                         "meshing needs about " + format_bytes(static_cast<double>(need)) +
                             " but only " + format_bytes(static_cast<double>(have)) +
                             " of memory is available (larger bricks, e_min, need less)");
  }
  report_progress(progress, "bricks", 0.0);
  auto grid = voxel::BrickGrid::create(image, options.bricks);
  if (!grid) return grid.status();
  timer.lap("bricks");

  if (options.octree.graded()) {
    return produce_graded(image, *grid, options, timer, progress);
  }

  report_progress(progress, "nodes", 0.2);
  auto lattice = voxel::number_lattice_nodes(*grid);
  if (!lattice) return lattice.status();
  timer.lap("nodes");

  BrickMeshProduct out;
  std::vector<double> unshifted;
  if (options.shift.enabled()) {
    report_progress(progress, "shift", 0.35);
    unshifted = lattice->positions;
    auto shifted = boundary::shift_nodes(*grid, *lattice, options.shift);
    if (!shifted) return shifted.status();
    out.shift = *shifted;
    if (options.element == voxel::ElementType::kHex) {
      out.flatten = boundary::flatten_hex_split_conflicts(*grid, *lattice, unshifted,
                                                          options.max_flatten_rounds);
    }
    timer.lap("shift");
  }

  report_progress(progress, "elements", 0.5);
  auto cells =
      voxel::emit_brick_elements(*grid, *lattice, options.element, options.shift.enabled());
  if (!cells) return cells.status();
  out.mesh = std::move(*cells);
  out.bricks = out.mesh.num_cells() / voxel::elements_per_brick(options.element);
  out.mesh.points = std::move(lattice->positions);
  lattice->node_of_lattice = {};  // free the lattice before the finishing stage
  to_physical(image.geometry(), out.mesh.points);
  if (options.shift.enabled()) {
    to_physical(image.geometry(), unshifted);
    out.mesh.point_data.set(
        mesh::Attribute::float64(boundary::kUnshiftedPositionAttribute, 3, std::move(unshifted)));
  }
  timer.lap("elements");
  out.phase_seconds = timer.phases();
  return out;
}

}  // namespace voxmesh::pipeline
