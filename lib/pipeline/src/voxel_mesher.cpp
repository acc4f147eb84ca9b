#include "voxmesh/pipeline/voxel_mesher.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "voxmesh/core/system.h"
#include "voxmesh/core/timer.h"
#include "voxmesh/order/bandwidth.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::pipeline {

Status VoxelMeshOptions::validate() const {
  VOXMESH_RETURN_IF_ERROR(bricks.validate());
  VOXMESH_RETURN_IF_ERROR(shift.validate());
  return Status::ok();
}

namespace {

// Non-background voxels of the image (an upper bound of meshed bricks * e_min^3).
std::int64_t count_tissue_voxels(const image::LabelImage& image) {
  std::int64_t n = 0;
  for (Label l : image.labels()) n += (l != kBackground);
  return n;
}

std::int64_t estimate(const image::LabelImage& image, const VoxelMeshOptions& options,
                      std::int64_t tissue_voxels) {
  const std::int64_t e = options.bricks.e_min;
  std::int64_t lattice = 1;
  for (int a = 0; a < 3; ++a) lattice *= (image.size()[a] + e - 1) / e + 1;
  // Bricks: at most one per tissue voxel; partial majorities can add a few, so bound by
  // all bricks when e > 1.
  const std::int64_t bricks = e == 1 ? tissue_voxels : std::min(lattice, tissue_voxels);
  const int per_brick = voxel::elements_per_brick(options.element);
  const int nodes_per_cell = options.element == voxel::ElementType::kHex ? 8 : 4;
  const std::int64_t cells = bricks * per_brick;
  const std::int64_t nodes = std::min(lattice, bricks * 8);
  std::int64_t bytes = 0;
  bytes += e == 1 ? 0 : lattice * 2;                        // brick labels
  bytes += lattice * 4;                                     // lattice -> node id
  bytes += nodes * 24 * (options.shift.enabled() ? 2 : 1);  // positions (+ unshifted copy)
  bytes += cells * (nodes_per_cell * 4 + 2);                // connectivity + labels
  return bytes;
}

void to_physical(const image::ImageGeometry& g, Convention convention, std::vector<double>& pts) {
  const Eigen::Matrix3d m = g.index_to_physical_matrix();
  const Eigen::Vector3d o = g.origin();
  const double flip = convention == Convention::kRas ? -1.0 : 1.0;
  const std::int64_t n = static_cast<std::int64_t>(pts.size() / 3);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, 1 << 14), [&](const auto& r) {
    for (std::int64_t i = r.begin(); i != r.end(); ++i) {
      double* p = pts.data() + 3 * i;
      // Voxel-corner coordinate c is continuous index c - 1/2.
      const Eigen::Vector3d x = o + m * Eigen::Vector3d(p[0] - 0.5, p[1] - 0.5, p[2] - 0.5);
      p[0] = flip * x[0];
      p[1] = flip * x[1];
      p[2] = x[2];
    }
  });
}

// Puts node n back to its unshifted position; true when it had moved.
bool put_back(std::vector<double>& positions, const std::vector<double>& unshifted, Index n) {
  double* p = positions.data() + 3 * static_cast<std::int64_t>(n);
  const double* q = unshifted.data() + 3 * static_cast<std::int64_t>(n);
  const bool moved = p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
  p[0] = q[0], p[1] = q[1], p[2] = q[2];
  return moved;
}

}  // namespace

Result<VoxelMeshResult> mesh_label_image(const image::LabelImage& image,
                                         const VoxelMeshOptions& options,
                                         const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  PhaseTimer timer;
  const std::int64_t tissue = count_tissue_voxels(image);
  if (tissue == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "the image has no non-background voxel to mesh");
  }
  const std::int64_t need = estimate(image, options, tissue);
  const std::int64_t have = available_memory_bytes();
  if (have > 0 && need > have) {
    return Status::error(ErrorCode::kTooLarge,
                         "meshing needs about " + format_bytes(static_cast<double>(need)) +
                             " but only " + format_bytes(static_cast<double>(have)) +
                             " of memory is available (use a larger --emin)");
  }
  report_progress(progress, "bricks", 0.0);
  auto grid = voxel::BrickGrid::create(image, options.bricks);
  if (!grid) return grid.status();
  timer.lap("bricks");

  report_progress(progress, "nodes", 0.2);
  auto lattice = voxel::number_lattice_nodes(*grid);
  if (!lattice) return lattice.status();
  timer.lap("nodes");

  VoxelMeshResult out;
  std::vector<double> unshifted;
  if (options.shift.enabled()) {
    report_progress(progress, "shift", 0.35);
    unshifted = lattice->positions;
    auto shifted = boundary::shift_nodes(*grid, *lattice, options.shift);
    if (!shifted) return shifted.status();
    out.report.shift = *shifted;
    if (options.element == voxel::ElementType::kHex) {
      // Warped boundary faces that no hex numbering can split inward are flattened by
      // putting their nodes back (see hex_split_conflict_nodes); a few rounds suffice.
      for (int round = 0; round < 100; ++round) {
        const auto conflicts = voxel::hex_split_conflict_nodes(*grid, *lattice);
        if (conflicts.empty()) break;
        for (Index n : conflicts) {
          out.report.nodes_unshifted_for_split += put_back(lattice->positions, unshifted, n);
        }
      }
    }
    timer.lap("shift");
  }

  report_progress(progress, "elements", 0.5);
  auto cells =
      voxel::emit_brick_elements(*grid, *lattice, options.element, options.shift.enabled());
  if (!cells) return cells.status();
  out.mesh = std::move(*cells);
  out.report.bricks = out.mesh.num_cells() / voxel::elements_per_brick(options.element);
  out.mesh.points = std::move(lattice->positions);
  lattice->node_of_lattice = {};  // free the lattice before the quality pass
  to_physical(image.geometry(), options.convention, out.mesh.points);
  timer.lap("elements");

  report_progress(progress, "quality", 0.8);
  out.report.quality = quality::measure_quality(out.mesh);
  // Node shifting with S <= 0.3 keeps every element valid in theory; verify, and put
  // back the nodes of any element that is not (never expected, but never shipped).
  if (!out.report.quality.all_valid() && options.shift.enabled()) {
    // Unshifted positions are needed in physical space only here, which is never reached
    // in practice, so they are converted only now.
    to_physical(image.geometry(), options.convention, unshifted);
    for (int round = 0; round < 8 && !out.report.quality.all_valid(); ++round) {
      for (std::int64_t c : quality::find_invalid_cells(out.mesh)) {
        const Index* v = out.mesh.cell_nodes(c);
        for (int i = 0; i < out.mesh.cell_size(c); ++i) {
          out.report.nodes_unshifted_for_validity += put_back(out.mesh.points, unshifted, v[i]);
        }
      }
      out.report.quality = quality::measure_quality(out.mesh);
    }
  }
  if (!out.report.quality.all_valid()) {
    return Status::error(ErrorCode::kQualityFailure,
                         std::to_string(out.report.quality.total.inverted) +
                             " elements have a non-positive volume or Jacobian");
  }
  out.report.bandwidth = order::bandwidth(out.mesh);
  out.report.nodes = out.mesh.num_points();
  out.report.cells = out.mesh.num_cells();
  timer.lap("quality");
  report_progress(progress, "done", 1.0);
  out.report.phase_seconds = timer.phases();
  return out;
}

}  // namespace voxmesh::pipeline
