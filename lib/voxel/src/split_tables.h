// The local splits of a cube into tetrahedra (tet5 even/odd, tet6) and the two hex
// numberings, shared by the brick mesher and the graded mesher's plain cells.
#pragma once

#include <array>
#include <utility>

#include "voxmesh/voxel/lattice.h"

namespace voxmesh::voxel::detail {

using Tet = std::array<int, 4>;

// Signed volume sign of a tet on hex corners, in unit-cube coordinates.
inline int orientation(const Tet& t) {
  double a[3], b[3], c[3];
  for (int d = 0; d < 3; ++d) {
    a[d] = kHexCorner[t[1]][d] - kHexCorner[t[0]][d];
    b[d] = kHexCorner[t[2]][d] - kHexCorner[t[0]][d];
    c[d] = kHexCorner[t[3]][d] - kHexCorner[t[0]][d];
  }
  double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
               a[2] * (b[0] * c[1] - b[1] * c[0]);
  return det > 0 ? 1 : det < 0 ? -1 : 0;
}

// Local splits; made positive below (and flipped for mirrored frames) once.
struct SplitTables {
  std::array<Tet, 5> tet5_even, tet5_odd;
  std::array<Tet, 6> tet6;
  // Two equivalent numberings of the hexahedron (a 90-degree turn apart), indexed by
  // the parity class of the brick corners that the common 5-tet decomposition of a
  // hex (central tet on local corners 1, 3, 4, 6) joins by its face diagonals.
  std::array<std::array<int, 8>, 2> hex_by_class;
};

template <std::size_t N>
std::array<Tet, N> oriented(std::array<Tet, N> tets, bool mirrored) {
  for (auto& t : tets) {
    int want = mirrored ? -1 : 1;
    if (orientation(t) != want) std::swap(t[1], t[2]);
  }
  return tets;
}

inline SplitTables make_tables(bool mirrored) {
  SplitTables s;
  // Even bricks: central tet on the odd-parity corners c1 c3 c4 c6; corner tets cut off
  // c0 c2 c5 c7 (each with its three edge neighbours).
  s.tet5_even = oriented<5>(
      {Tet{1, 3, 4, 6}, Tet{0, 1, 3, 4}, Tet{2, 1, 3, 6}, Tet{5, 1, 4, 6}, Tet{7, 3, 4, 6}},
      mirrored);
  // Odd bricks: the mirror split, central tet on c0 c2 c5 c7.
  s.tet5_odd = oriented<5>(
      {Tet{0, 2, 5, 7}, Tet{1, 0, 2, 5}, Tet{3, 0, 2, 7}, Tet{4, 0, 5, 7}, Tet{6, 2, 5, 7}},
      mirrored);
  // Kuhn: paths c0 -> c6 along the axes in each of the 6 orders.
  s.tet6 = oriented<6>({Tet{0, 1, 2, 6}, Tet{0, 1, 5, 6}, Tet{0, 3, 2, 6}, Tet{0, 3, 7, 6},
                        Tet{0, 4, 5, 6}, Tet{0, 4, 7, 6}},
                       mirrored);
  // A mirrored frame turns the hex inside out; swapping bottom and top restores it.
  const std::array<int, 8> identity{0, 1, 2, 3, 4, 5, 6, 7};
  const std::array<int, 8> turned{1, 2, 3, 0, 5, 6, 7, 4};  // 90 degrees about z
  const std::array<int, 8> swap{4, 5, 6, 7, 0, 1, 2, 3};
  for (const auto& r : {identity, turned}) {
    std::array<int, 8> order;
    for (int k = 0; k < 8; ++k) order[k] = mirrored ? r[swap[k]] : r[k];
    const int corner = order[1];  // local corner 1 is one of the central tet's corners
    const int parity = (kHexCorner[corner][0] + kHexCorner[corner][1] + kHexCorner[corner][2]) & 1;
    s.hex_by_class[parity] = order;
  }
  return s;
}

// The class of the identity numbering (central tet on brick corners 1, 3, 4, 6).
constexpr int kDefaultHexClass = 1;

}  // namespace voxmesh::voxel::detail
