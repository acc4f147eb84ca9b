#include "voxmesh/fem/source.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "voxmesh/fem/element.h"

namespace voxmesh::fem {

// Buckets of a uniform grid over the mesh's bounding box; each cell is listed in every
// bucket its bounding box overlaps (CSR: bucket_start, cells). The bucket edge is twice
// the mean cell extent, so a cell lands in 1-8 buckets and a bucket holds a few dozen.
struct CellLocator::Grid {
  const mesh::Mesh* mesh = nullptr;
  std::array<double, 3> lo{}, hi{};
  double bucket = 1;
  std::array<std::int64_t, 3> dims{};
  std::vector<std::int64_t> bucket_start;
  std::vector<Index> cells;
  std::vector<float> boxes;  // #cells x 6: lo xyz, hi xyz (float: enough for candidates)

  std::int64_t coord(double v, int axis) const {
    const double t = std::floor((v - lo[axis]) / bucket);
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(t), 0, dims[axis] - 1);
  }
};

CellLocator::CellLocator(std::unique_ptr<Grid> grid) : grid_(std::move(grid)) {}
CellLocator::CellLocator(CellLocator&&) noexcept = default;
CellLocator& CellLocator::operator=(CellLocator&&) noexcept = default;
CellLocator::~CellLocator() = default;

Result<CellLocator> CellLocator::build(const mesh::Mesh& mesh) {
  const std::int64_t num_cells = mesh.num_cells();
  auto grid = std::make_unique<Grid>();
  grid->mesh = &mesh;
  grid->boxes.assign(static_cast<std::size_t>(num_cells) * 6, 0.0f);
  grid->lo = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
              std::numeric_limits<double>::max()};
  grid->hi = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
              std::numeric_limits<double>::lowest()};
  double extent_sum = 0;
  std::int64_t volume_cells = 0;
  for (std::int64_t c = 0; c < num_cells; ++c) {
    const CellType type = mesh.cell_type(c);
    if (!is_supported_element(type)) continue;
    std::array<double, 3> lo = {std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::max()};
    std::array<double, 3> hi = {std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::lowest()};
    const Index* nodes = mesh.cell_nodes(c);
    for (int i = 0; i < mesh.cell_size(c); ++i) {
      const double* p = mesh.point(nodes[i]);
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
    }
    for (int a = 0; a < 3; ++a) {
      // Widened by a float ulp or so: the candidate test must never miss a containing cell.
      const double pad = 1e-6 * (hi[a] - lo[a]) + 1e-9;
      grid->boxes[6 * c + a] = static_cast<float>(lo[a] - pad);
      grid->boxes[6 * c + 3 + a] = static_cast<float>(hi[a] + pad);
      grid->lo[a] = std::min(grid->lo[a], lo[a]);
      grid->hi[a] = std::max(grid->hi[a], hi[a]);
      extent_sum += hi[a] - lo[a];
    }
    ++volume_cells;
  }
  if (volume_cells == 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "point location: the mesh has no supported volume cells");
  }
  const double mean_extent = extent_sum / (3.0 * static_cast<double>(volume_cells));
  grid->bucket = std::max(2 * mean_extent, 1e-9);
  // At most ~4 buckets per cell, whatever the extent says (a few huge cells).
  const double box_volume = std::max(
      (grid->hi[0] - grid->lo[0]) * (grid->hi[1] - grid->lo[1]) * (grid->hi[2] - grid->lo[2]),
      1e-27);
  grid->bucket = std::max(grid->bucket, std::cbrt(box_volume / (4.0 * volume_cells)));
  for (int a = 0; a < 3; ++a) {
    grid->dims[a] = std::max<std::int64_t>(
        1, static_cast<std::int64_t>(std::ceil((grid->hi[a] - grid->lo[a]) / grid->bucket)));
  }
  const std::int64_t num_buckets = grid->dims[0] * grid->dims[1] * grid->dims[2];
  grid->bucket_start.assign(static_cast<std::size_t>(num_buckets) + 1, 0);
  // Two passes: count, then fill.
  auto for_buckets = [&](std::int64_t c, auto&& visit) {
    std::array<std::int64_t, 3> b0, b1;
    for (int a = 0; a < 3; ++a) {
      b0[a] = grid->coord(grid->boxes[6 * c + a], a);
      b1[a] = grid->coord(grid->boxes[6 * c + 3 + a], a);
    }
    for (std::int64_t z = b0[2]; z <= b1[2]; ++z)
      for (std::int64_t y = b0[1]; y <= b1[1]; ++y)
        for (std::int64_t x = b0[0]; x <= b1[0]; ++x)
          visit((z * grid->dims[1] + y) * grid->dims[0] + x);
  };
  for (std::int64_t c = 0; c < num_cells; ++c) {
    if (!is_supported_element(mesh.cell_type(c))) continue;
    for_buckets(c, [&](std::int64_t b) { ++grid->bucket_start[b + 1]; });
  }
  for (std::int64_t b = 0; b < num_buckets; ++b) {
    grid->bucket_start[b + 1] += grid->bucket_start[b];
  }
  grid->cells.resize(static_cast<std::size_t>(grid->bucket_start[num_buckets]));
  std::vector<std::int64_t> fill(grid->bucket_start.begin(), grid->bucket_start.end() - 1);
  for (std::int64_t c = 0; c < num_cells; ++c) {
    if (!is_supported_element(mesh.cell_type(c))) continue;
    // Cells ascend within each bucket: the first hit is the lowest id.
    for_buckets(c, [&](std::int64_t b) { grid->cells[fill[b]++] = static_cast<Index>(c); });
  }
  return CellLocator(std::move(grid));
}

std::int64_t CellLocator::locate(const double x_mm[3], double xi[3]) const {
  const Grid& g = *grid_;
  for (int a = 0; a < 3; ++a) {
    if (!(x_mm[a] >= g.lo[a] - 1e-9 && x_mm[a] <= g.hi[a] + 1e-9)) return -1;
  }
  const std::int64_t b =
      (g.coord(x_mm[2], 2) * g.dims[1] + g.coord(x_mm[1], 1)) * g.dims[0] + g.coord(x_mm[0], 0);
  double coords[kMaxCellNodes * 3];
  for (std::int64_t k = g.bucket_start[b]; k < g.bucket_start[b + 1]; ++k) {
    const Index c = g.cells[k];
    const float* box = &g.boxes[6 * static_cast<std::size_t>(c)];
    if (x_mm[0] < box[0] || x_mm[1] < box[1] || x_mm[2] < box[2] || x_mm[0] > box[3] ||
        x_mm[1] > box[4] || x_mm[2] > box[5]) {
      continue;
    }
    const Index* nodes = g.mesh->cell_nodes(c);
    const int n = g.mesh->cell_size(c);
    for (int i = 0; i < n; ++i) {
      const double* p = g.mesh->point(nodes[i]);
      coords[3 * i] = p[0];
      coords[3 * i + 1] = p[1];
      coords[3 * i + 2] = p[2];
    }
    if (inverse_map(g.mesh->cell_type(c), coords, x_mm, xi)) return c;
  }
  return -1;
}

Status add_dipole_partial_integration(const mesh::Mesh& mesh, const CellLocator& locator,
                                      const Dipole& dipole, const AssemblyOptions& options,
                                      Eigen::VectorXd& load) {
  if (Status s = options.validate(); !s) return s;
  if (load.size() != mesh.num_points()) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "dipole source: the load vector has " + std::to_string(load.size()) +
                             " rows for " + std::to_string(mesh.num_points()) + " nodes");
  }
  double xi[3];
  const std::int64_t c = locator.locate(dipole.position_mm.data(), xi);
  if (c < 0) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "dipole source: no cell contains the dipole at (" +
                             std::to_string(dipole.position_mm[0]) + ", " +
                             std::to_string(dipole.position_mm[1]) + ", " +
                             std::to_string(dipole.position_mm[2]) + ") mm");
  }
  const CellType type = mesh.cell_type(c);
  const Index* nodes = mesh.cell_nodes(c);
  const int n = mesh.cell_size(c);
  double coords[kMaxCellNodes * 3];
  for (int i = 0; i < n; ++i) {
    const double* p = mesh.point(nodes[i]);
    for (int a = 0; a < 3; ++a) coords[3 * i + a] = p[a];
  }
  double shape[kMaxCellNodes];
  double grad[kMaxCellNodes][3];
  if (physical_gradients(type, coords, xi, shape, grad) <= 0) {
    return Status::error(
        ErrorCode::kQualityFailure,
        "dipole source: cell " + std::to_string(c) + " containing the dipole is degenerate there");
  }
  // grad phi in 1/mm -> 1/m.
  const double per_metre = 1.0 / options.length_unit_m;
  for (int i = 0; i < n; ++i) {
    double v = 0;
    for (int a = 0; a < 3; ++a) v += dipole.moment_am[a] * grad[i][a] * per_metre;
    load[nodes[i]] += v;
  }
  return Status::ok();
}

}  // namespace voxmesh::fem
