// Helpers shared by the quality passes (report.cpp, element_report.cpp).
#pragma once

#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::quality::detail {

inline Point point_of(const mesh::Mesh& m, Index id) {
  const double* p = m.point(id);
  return {p[0], p[1], p[2]};
}

// Volume of a cell as the sum of its covering tets (cell_info(type).tets); `bad` is set
// when one of them is not positive.
inline double covering_tets_volume(const mesh::Mesh& m, const mesh::CellTypeInfo& info,
                                   const Index* v, bool* bad) {
  double vol = 0;
  for (int t = 0; t < info.num_tets; ++t) {
    const int* k = info.tets[t];
    const double tv = tet_volume(point_of(m, v[k[0]]), point_of(m, v[k[1]]), point_of(m, v[k[2]]),
                                 point_of(m, v[k[3]]));
    *bad |= tv <= 0;
    vol += tv;
  }
  return vol;
}

}  // namespace voxmesh::quality::detail
