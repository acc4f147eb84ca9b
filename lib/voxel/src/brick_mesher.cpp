#include "voxmesh/voxel/brick_mesher.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "split_tables.h"

namespace voxmesh::voxel {

namespace {

using detail::SplitTables;
using detail::Tet;

using detail::kDefaultHexClass;

// Boundary faces of a shifted brick are warped quads. Tools that cut hexahedra into
// the common 5 tets (meshio users, our referee) see each warped face as two triangles
// along one diagonal; along the outward-bulging diagonal the triangles stand outside
// the trilinear face, and the hex looks as if it overlapped the outside. Each warped
// boundary face votes (weighted by warp) for the parity class of its inward diagonal;
// votes[c] is the weight for class c.
struct HexVotes {
  double votes[2] = {0, 0};
  int face_class[6] = {-1, -1, -1, -1, -1, -1};  // -1: not a warped boundary face
  int preferred() const {                        // ties keep the default
    return votes[1 - kDefaultHexClass] > votes[kDefaultHexClass] ? 1 - kDefaultHexClass
                                                                 : kDefaultHexClass;
  }
};

HexVotes hex_votes(const BrickGrid& grid, const LatticeNodes& lattice, std::int64_t i,
                   std::int64_t j, std::int64_t k, const Index v[8]) {
  static constexpr int kNeighbour[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0},
                                           {1, 0, 0},  {0, 1, 0}, {-1, 0, 0}};
  const auto& faces = mesh::cell_info(mesh::CellType::kHexahedron).faces;
  const auto& nb = grid.size();
  const double tolerance = 1e-12 * grid.e_min() * grid.e_min() * grid.e_min();
  HexVotes h;
  for (int f = 0; f < 6; ++f) {
    const std::int64_t ni = i + kNeighbour[f][0], nj = j + kNeighbour[f][1],
                       nk = k + kNeighbour[f][2];
    const bool outside = ni < 0 || nj < 0 || nk < 0 || ni >= nb[0] || nj >= nb[1] || nk >= nb[2];
    if (!outside && grid.label(ni, nj, nk) != kBackground) continue;
    const int* q = faces[f].nodes;
    const double* p[4];
    for (int c = 0; c < 4; ++c)
      p[c] = lattice.positions.data() + 3 * static_cast<std::int64_t>(v[q[c]]);
    double a[3], b[3], c[3];
    for (int d = 0; d < 3; ++d) {
      a[d] = p[1][d] - p[0][d];
      b[d] = p[2][d] - p[0][d];
      c[d] = p[3][d] - p[0][d];
    }
    // > 0: corner q3 (and so diagonal q1-q3) stands outward of plane q0 q1 q2.
    const double warp = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                        a[2] * (b[0] * c[1] - b[1] * c[0]);
    if (std::abs(warp) <= tolerance) continue;
    const int inward = warp > 0 ? q[0] : q[1];
    const int parity = (kHexCorner[inward][0] + kHexCorner[inward][1] + kHexCorner[inward][2]) & 1;
    h.votes[parity] += std::abs(warp);
    h.face_class[f] = parity;
  }
  return h;
}

void brick_corner_nodes(const BrickGrid& grid, const LatticeNodes& lattice, std::int64_t i,
                        std::int64_t j, std::int64_t k, Index v[8]) {
  const std::int64_t lx = grid.lattice_size(0), ly = grid.lattice_size(1);
  const Index* base = lattice.node_of_lattice.data() + i + lx * (j + ly * k);
  for (int c = 0; c < 8; ++c) {
    v[c] = base[kHexCorner[c][0] + lx * (kHexCorner[c][1] + ly * kHexCorner[c][2])];
  }
}

}  // namespace

Result<ElementType> parse_element_type(const std::string& name) {
  for (const ElementTypeInfo& e : kElementTypes)
    if (name == e.name) return e.type;
  return Status::error(ErrorCode::kInvalidArgument,
                       "unknown element type '" + name + "' (expected hex, tet5 or tet6)");
}

Result<mesh::Mesh> emit_brick_elements(const BrickGrid& grid, const LatticeNodes& lattice,
                                       ElementType type, bool nodes_moved) {
  const auto& nb = grid.size();
  // Meshed bricks per slab, prefix-summed, so slabs fill their own ranges in parallel
  // and the output is the same whatever the number of threads.
  std::vector<std::int64_t> per_slab(static_cast<std::size_t>(nb[2]) + 1, 0);
  tbb::parallel_for(std::int64_t{0}, nb[2], [&](std::int64_t k) {
    const Label* slab = grid.labels().data() + k * nb[0] * nb[1];
    std::int64_t c = 0;
    for (std::int64_t b = 0; b < nb[0] * nb[1]; ++b) c += (slab[b] != kBackground);
    per_slab[static_cast<std::size_t>(k) + 1] = c;
  });
  std::partial_sum(per_slab.begin(), per_slab.end(), per_slab.begin());
  const std::int64_t bricks = per_slab.back();
  const int per_brick = elements_per_brick(type);
  const mesh::CellType cell = element_cell_type(type);
  const int nodes_per_cell = mesh::num_cell_nodes(cell);
  auto cells_ok = checked_index(bricks * per_brick, "number of elements");
  if (!cells_ok) return cells_ok.status();

  mesh::Mesh out;
  out.set_uniform(cell);
  out.connectivity.resize(static_cast<std::size_t>(bricks * per_brick * nodes_per_cell));
  out.labels.resize(static_cast<std::size_t>(bricks * per_brick));
  const SplitTables tables = detail::make_tables(grid.geometry().is_mirrored());

  tbb::parallel_for(std::int64_t{0}, nb[2], [&](std::int64_t k) {
    std::int64_t cell_id = per_slab[static_cast<std::size_t>(k)] * per_brick;
    Index* conn = out.connectivity.data() + cell_id * nodes_per_cell;
    Label* lab = out.labels.data() + cell_id;
    Index v[8];
    for (std::int64_t j = 0; j < nb[1]; ++j) {
      for (std::int64_t i = 0; i < nb[0]; ++i) {
        const Label label = grid.label(i, j, k);
        if (label == kBackground) continue;
        brick_corner_nodes(grid, lattice, i, j, k, v);
        switch (type) {
          case ElementType::kHex: {
            const auto& order =
                tables.hex_by_class[nodes_moved ? hex_votes(grid, lattice, i, j, k, v).preferred()
                                                : kDefaultHexClass];
            for (int c = 0; c < 8; ++c) *conn++ = v[order[c]];
            break;
          }
          case ElementType::kTet5: {
            const auto& split = ((i + j + k) & 1) ? tables.tet5_odd : tables.tet5_even;
            for (const auto& t : split)
              for (int c : t) *conn++ = v[c];
            break;
          }
          case ElementType::kTet6:
            for (const auto& t : tables.tet6)
              for (int c : t) *conn++ = v[c];
            break;
        }
        for (int e = 0; e < per_brick; ++e) *lab++ = label;
      }
    }
  });
  return out;
}

std::vector<Index> hex_split_conflict_nodes(const BrickGrid& grid, const LatticeNodes& lattice) {
  const auto& nb = grid.size();
  const auto& faces = mesh::cell_info(mesh::CellType::kHexahedron).faces;
  std::vector<std::vector<Index>> per_slab(static_cast<std::size_t>(nb[2]));
  tbb::parallel_for(std::int64_t{0}, nb[2], [&](std::int64_t k) {
    Index v[8];
    for (std::int64_t j = 0; j < nb[1]; ++j) {
      for (std::int64_t i = 0; i < nb[0]; ++i) {
        if (grid.label(i, j, k) == kBackground) continue;
        brick_corner_nodes(grid, lattice, i, j, k, v);
        const HexVotes h = hex_votes(grid, lattice, i, j, k, v);
        const int chosen = h.preferred();
        for (int f = 0; f < 6; ++f) {
          if (h.face_class[f] < 0 || h.face_class[f] == chosen) continue;
          for (int c = 0; c < 4; ++c)
            per_slab[static_cast<std::size_t>(k)].push_back(v[faces[f].nodes[c]]);
        }
      }
    }
  });
  std::vector<Index> nodes;
  for (const auto& s : per_slab) nodes.insert(nodes.end(), s.begin(), s.end());
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

}  // namespace voxmesh::voxel
