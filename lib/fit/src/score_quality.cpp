// Element quality summary of a fitted mesh (score.h).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "score_geometry.h"
#include "voxmesh/fit/score.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::fit {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

quality::Point score_point(const mesh::Mesh& mesh, Index id) {
  const double* p = mesh.point(id);
  return {p[0], p[1], p[2]};
}

// Verdict's tet scaled Jacobian (v_tet_scaled_jacobian): with the edges L0 = p1 - p0,
// L1 = p2 - p1, L2 = p0 - p2, L3 = p3 - p0, L4 = p3 - p1, L5 = p3 - p2 and the Jacobian
// J = L3 . (L2 x L0) (= 6 V), sqrt(2) J / max(|L0||L2||L3|, |L0||L1||L4|, |L1||L2||L5|,
// |L3||L4||L5|), the products of the three edges at each corner. 0 for a tet with a
// zero-length edge.
double tet_scaled_jacobian(const double* p0, const double* p1, const double* p2, const double* p3) {
  const Eigen::Vector3d a(p0[0], p0[1], p0[2]), b(p1[0], p1[1], p1[2]), c(p2[0], p2[1], p2[2]),
      d(p3[0], p3[1], p3[2]);
  const Eigen::Vector3d l0 = b - a, l1 = c - b, l2 = a - c, l3 = d - a, l4 = d - b, l5 = d - c;
  const double j = l3.dot(l2.cross(l0));
  const double n0 = l0.norm(), n1 = l1.norm(), n2 = l2.norm(), n3 = l3.norm(), n4 = l4.norm(),
               n5 = l5.norm();
  const double lambda = std::max({n0 * n2 * n3, n0 * n1 * n4, n1 * n2 * n5, n3 * n4 * n5});
  if (!(lambda > 0)) return 0;
  return std::sqrt(2.0) * j / lambda;
}

}  // namespace

score_detail::CellQuality score_detail::cell_quality(const mesh::Mesh& mesh, std::int64_t c) {
  const mesh::CellTypeInfo& info = mesh::cell_info(mesh.cell_type(c));
  const Index* v = mesh.cell_nodes(c);
  CellQuality q;
  if (info.dimension != 3) return q;
  if (info.num_nodes == 4) {
    q.kind = 1;
    const quality::TetKeys k =
        quality::tet_keys(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]));
    q.inverted = k.volume6 <= 0;
    q.max_dihedral_key = k.max_key;
    q.sj =
        tet_scaled_jacobian(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]), mesh.point(v[3]));
  } else if (info.trilinear) {
    q.kind = 2;
    std::array<quality::Point, 8> p;
    for (int i = 0; i < 8; ++i) p[i] = score_point(mesh, v[i]);
    const quality::HexMetrics h = quality::hex_metrics(p);
    q.inverted = h.volume <= 0 || h.min_corner_jacobian <= 0 || h.min_gauss_jacobian <= 0;
    q.sj = std::min(h.scaled_jacobian_corner, h.scaled_jacobian_gauss);
  } else {
    q.kind = 3;
    for (int t = 0; t < info.num_tets; ++t) {
      const int* k = info.tets[t];
      q.inverted |=
          quality::tet_volume(score_point(mesh, v[k[0]]), score_point(mesh, v[k[1]]),
                              score_point(mesh, v[k[2]]), score_point(mesh, v[k[3]])) <= 0;
    }
  }
  return q;
}

namespace {

// Nearest rank: the smallest value with at least fraction p of the sorted values <= it.
double nearest_rank(const std::vector<double>& sorted, double p) {
  const double n = static_cast<double>(sorted.size());
  const std::int64_t rank = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(p * n)));
  return sorted[static_cast<std::size_t>(std::min<std::int64_t>(rank, sorted.size()) - 1)];
}

}  // namespace

nlohmann::json QualitySummary::to_json() const {
  return {{"cells", cells},
          {"hexes", hexes},
          {"tets", tets},
          {"inverted", inverted},
          {"hex_min_sj", hex_min_sj},
          {"hex_p1_sj", hex_p1_sj},
          {"hex_p5_sj", hex_p5_sj},
          {"hex_fraction_sj_05", hex_fraction_sj_05},
          {"tet_min_sj", tet_min_sj},
          {"tet_min_dihedral_deg", tet_min_dihedral_deg}};
}

QualitySummary summarize_quality(const mesh::Mesh& mesh, const std::vector<Label>& labels) {
  const std::set<Label> wanted(labels.begin(), labels.end());
  const std::int64_t n = mesh.num_cells();
  std::vector<score_detail::CellQuality> per_cell(static_cast<std::size_t>(n));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, 1024), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      if (wanted.empty() || wanted.count(mesh.labels[c]))
        per_cell[c] = score_detail::cell_quality(mesh, c);
    }
  });
  QualitySummary s;
  std::vector<double> hex_sj;
  double max_key = -kInf;
  for (const score_detail::CellQuality& q : per_cell) {
    if (q.kind == 0) continue;
    ++s.cells;
    s.inverted += q.inverted;
    if (q.kind == 1) {
      ++s.tets;
      s.tet_min_sj = std::min(s.tet_min_sj, q.sj);
      max_key = std::max(max_key, q.max_dihedral_key);
    } else if (q.kind == 2) {
      ++s.hexes;
      hex_sj.push_back(q.sj);
    }
  }
  if (s.tets > 0) s.tet_min_dihedral_deg = quality::dihedral_deg_from_key(max_key);
  if (!hex_sj.empty()) {
    std::sort(hex_sj.begin(), hex_sj.end());
    s.hex_min_sj = hex_sj.front();
    s.hex_p1_sj = nearest_rank(hex_sj, 0.01);
    s.hex_p5_sj = nearest_rank(hex_sj, 0.05);
    const auto good = hex_sj.end() - std::lower_bound(hex_sj.begin(), hex_sj.end(), 0.5);
    s.hex_fraction_sj_05 = static_cast<double>(good) / static_cast<double>(hex_sj.size());
  }
  return s;
}

}  // namespace voxmesh::fit
