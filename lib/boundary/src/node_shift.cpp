#include "voxmesh/boundary/node_shift.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <cmath>
#include <sstream>

namespace voxmesh::boundary {

Status NodeShiftOptions::validate() const {
  if (!(max_factor >= kMaxFactor && max_factor <= kMaxImprovedFactor)) {
    std::ostringstream os;
    os << "shift factor limit " << max_factor << " is outside [0.3, 0.49]";
    return Status::error(ErrorCode::kInvalidArgument, os.str());
  }
  for (double s : {surface_factor, interface_factor}) {
    if (!(s >= 0 && s <= max_factor)) {
      std::ostringstream os;
      os << "shift factor " << s << " is outside [0, " << max_factor << "]";
      if (max_factor <= kMaxFactor) os << " (larger factors can invert elements)";
      return Status::error(ErrorCode::kInvalidArgument, os.str());
    }
  }
  return Status::ok();
}

namespace {

// Centre of brick b along axis a in voxel-corner coordinates; bricks just outside the
// grid are mirror images of the border bricks (matching label_clamped).
double brick_centre(const voxel::BrickGrid& g, int a, std::int64_t b) {
  const std::int64_t n = g.size()[a];
  if (b < 0) {
    double c0 = g.corner_coordinate(a, 0), c1 = g.corner_coordinate(a, 1);
    return c0 - 0.5 * (c1 - c0);
  }
  if (b >= n) {
    double c0 = g.corner_coordinate(a, n - 1), c1 = g.corner_coordinate(a, n);
    return c1 + 0.5 * (c1 - c0);
  }
  return 0.5 * (g.corner_coordinate(a, b) + g.corner_coordinate(a, b + 1));
}

struct Tally {
  std::int64_t surface = 0, interface = 0;
  double max_move = 0;
};

}  // namespace

Result<NodeShiftReport> shift_nodes(const voxel::BrickGrid& grid, voxel::LatticeNodes& lattice,
                                    const NodeShiftOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  NodeShiftReport report;
  if (!options.enabled()) return report;
  const std::int64_t lx = grid.lattice_size(0), ly = grid.lattice_size(1),
                     lz = grid.lattice_size(2);
  // Every node reads only brick labels and writes only its own position, so planes can
  // run in parallel with a deterministic result.
  Tally total = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, lz), Tally{},
      [&](const tbb::blocked_range<std::int64_t>& r, Tally t) {
        for (std::int64_t lk = r.begin(); lk != r.end(); ++lk) {
          for (std::int64_t lj = 0; lj < ly; ++lj) {
            for (std::int64_t li = 0; li < lx; ++li) {
              const Index id = lattice.node_of_lattice[li + lx * (lj + ly * lk)];
              if (id < 0) continue;
              Label labels[8];
              voxel::labels_around_node(grid, li, lj, lk, labels);
              bool touches_background = false;
              int count[8];
              for (int b = 0; b < 8; ++b) {
                touches_background |= labels[b] == kBackground;
                count[b] = 0;
                for (int o = 0; o < 8; ++o) count[b] += labels[o] == labels[b];
              }
              const double s =
                  touches_background ? options.surface_factor : options.interface_factor;
              if (s == 0) continue;
              double c[3] = {0, 0, 0};
              int minority = 0;
              for (int b = 0; b < 8; ++b) {
                if (count[b] > 3) continue;
                const auto& off = voxel::kHexCorner[b];
                c[0] += brick_centre(grid, 0, li + off[0] - 1);
                c[1] += brick_centre(grid, 1, lj + off[1] - 1);
                c[2] += brick_centre(grid, 2, lk + off[2] - 1);
                ++minority;
              }
              // No minority (one label, or 4+4) or every brick a minority (no majority
              // to smooth against): the node stays.
              if (minority == 0 || minority == 8) continue;
              double* p = lattice.positions.data() + 3 * static_cast<std::int64_t>(id);
              double move2 = 0;
              for (int d = 0; d < 3; ++d) {
                const double np = (1 - s) * p[d] + s * (c[d] / minority);
                move2 += (np - p[d]) * (np - p[d]);
                p[d] = np;
              }
              if (move2 == 0) continue;
              t.max_move = std::max(t.max_move, std::sqrt(move2));
              (touches_background ? t.surface : t.interface)++;
            }
          }
        }
        return t;
      },
      [](Tally a, const Tally& b) {
        a.surface += b.surface;
        a.interface += b.interface;
        a.max_move = std::max(a.max_move, b.max_move);
        return a;
      });
  report.surface_nodes_shifted = total.surface;
  report.interface_nodes_shifted = total.interface;
  report.max_displacement = total.max_move;
  return report;
}

}  // namespace voxmesh::boundary
