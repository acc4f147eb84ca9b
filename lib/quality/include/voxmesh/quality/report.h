// Quality of every element, summarised per label and overall.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::quality {

struct QualityStats {
  Label label = 0;  // 0 in the overall summary
  std::int64_t tets = 0;
  std::int64_t hexes = 0;
  std::int64_t other_cells = 0;  // wedges, pyramids
  double volume = 0;             // sum of element volumes (mm^3)
  double min_volume = 0, max_volume = 0;
  double min_dihedral_deg = 0, max_dihedral_deg = 0;  // tets only (0 when none)
  double min_scaled_jacobian_corner = 0;              // hexes only (1 when none)
  double min_scaled_jacobian_gauss = 0;
  std::int64_t inverted = 0;  // volume <= 0, or a hex Jacobian <= 0 at a corner or Gauss point
  // Tets by their smallest dihedral angle in 10-degree bins: [0, 10), [10, 20), ...,
  // [80, 90] (inverted tets count in the first bin).
  static constexpr int kDihedralBins = 9;
  std::array<std::int64_t, kDihedralBins> min_dihedral_histogram{};

  std::int64_t cells() const { return tets + hexes + other_cells; }
};

struct QualityReport {
  QualityStats total;
  std::vector<QualityStats> per_label;  // ascending label
  bool all_valid() const { return total.inverted == 0; }
};

QualityReport measure_quality(const mesh::Mesh& mesh);

// Ids of cells with a non-positive volume or (hexes) a non-positive Jacobian at a
// corner or Gauss point, ascending.
std::vector<std::int64_t> find_invalid_cells(const mesh::Mesh& mesh);

}  // namespace voxmesh::quality
