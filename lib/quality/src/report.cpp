#include "voxmesh/quality/report.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <limits>

#include "cell_geometry.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::quality {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using detail::point_of;

// Per cell, before reduction. Dihedral extremes are kept as keys (see tet_keys) and
// converted to degrees once per label.
struct CellQuality {
  double volume = 0;
  double max_dihedral_key = -kInf, min_dihedral_key = kInf;
  double sj_corner = kInf, sj_gauss = kInf;
  bool inverted = false;
};

// What is measured follows the cell type's table entry: simplices get dihedral angles,
// trilinear cells Jacobians at corners and Gauss points, other volume cells the volume
// of their covering tets. Surface cells carry no volume and cannot be inverted.
CellQuality evaluate(const mesh::Mesh& m, std::int64_t c) {
  const mesh::CellTypeInfo& info = mesh::cell_info(m.cell_type(c));
  const Index* v = m.cell_nodes(c);
  CellQuality q{};  // the member initialisers mark "no angle / no Jacobian measured"
  if (info.dimension != 3) return q;
  if (info.num_nodes == 4) {
    const TetKeys k = tet_keys(m.point(v[0]), m.point(v[1]), m.point(v[2]), m.point(v[3]));
    q.volume = k.volume6 / 6.0;
    q.max_dihedral_key = k.max_key;
    q.min_dihedral_key = k.min_key;
    q.inverted = q.volume <= 0;
  } else if (info.trilinear) {
    std::array<Point, 8> p;
    for (int i = 0; i < 8; ++i) p[i] = point_of(m, v[i]);
    const HexMetrics h = hex_metrics(p);
    q.volume = h.volume;
    q.sj_corner = h.scaled_jacobian_corner;
    q.sj_gauss = h.scaled_jacobian_gauss;
    q.inverted = h.volume <= 0 || h.min_corner_jacobian <= 0 || h.min_gauss_jacobian <= 0;
  } else {
    bool bad = false;
    q.volume = detail::covering_tets_volume(m, info, v, &bad);
    q.inverted = bad;
  }
  return q;
}

// Running statistics of one label: the public stats plus the dihedral keys, which
// become degrees only when the reduction is done.
struct Accum {
  QualityStats s;
  double max_dihedral_key = -kInf, min_dihedral_key = kInf;
};

Accum empty_accum(Label label) {
  Accum a;
  QualityStats& s = a.s;
  s.label = label;
  s.min_volume = kInf;
  s.max_volume = -kInf;
  s.min_scaled_jacobian_corner = kInf;
  s.min_scaled_jacobian_gauss = kInf;
  return a;
}

void add(Accum& a, const mesh::CellTypeInfo& info, const CellQuality& q) {
  QualityStats& s = a.s;
  (info.dimension == 3 && info.num_nodes == 4 ? s.tets
   : info.trilinear                           ? s.hexes
                                              : s.other_cells)++;
  s.volume += q.volume;
  s.min_volume = std::min(s.min_volume, q.volume);
  s.max_volume = std::max(s.max_volume, q.volume);
  a.max_dihedral_key = std::max(a.max_dihedral_key, q.max_dihedral_key);
  a.min_dihedral_key = std::min(a.min_dihedral_key, q.min_dihedral_key);
  s.min_scaled_jacobian_corner = std::min(s.min_scaled_jacobian_corner, q.sj_corner);
  s.min_scaled_jacobian_gauss = std::min(s.min_scaled_jacobian_gauss, q.sj_gauss);
  s.inverted += q.inverted;
  if (info.dimension == 3 && info.num_nodes == 4) {
    const double deg = q.inverted ? 0.0 : dihedral_deg_from_key(q.max_dihedral_key);
    const int bin = std::clamp(static_cast<int>(deg / 10), 0, QualityStats::kDihedralBins - 1);
    ++s.min_dihedral_histogram[static_cast<std::size_t>(bin)];
  }
}

void merge(Accum& x, const Accum& y) {
  QualityStats& a = x.s;
  const QualityStats& b = y.s;
  a.tets += b.tets;
  a.hexes += b.hexes;
  a.other_cells += b.other_cells;
  a.volume += b.volume;
  a.min_volume = std::min(a.min_volume, b.min_volume);
  a.max_volume = std::max(a.max_volume, b.max_volume);
  x.max_dihedral_key = std::max(x.max_dihedral_key, y.max_dihedral_key);
  x.min_dihedral_key = std::min(x.min_dihedral_key, y.min_dihedral_key);
  a.min_scaled_jacobian_corner =
      std::min(a.min_scaled_jacobian_corner, b.min_scaled_jacobian_corner);
  a.min_scaled_jacobian_gauss = std::min(a.min_scaled_jacobian_gauss, b.min_scaled_jacobian_gauss);
  a.inverted += b.inverted;
  for (int i = 0; i < QualityStats::kDihedralBins; ++i)
    a.min_dihedral_histogram[static_cast<std::size_t>(i)] +=
        b.min_dihedral_histogram[static_cast<std::size_t>(i)];
}

// Degrees from the keys; the "no such element" sentinels become neutral values.
QualityStats finish(const Accum& a) {
  QualityStats s = a.s;
  if (s.cells() == 0) s.min_volume = s.max_volume = 0;
  if (s.tets == 0) {
    s.min_dihedral_deg = s.max_dihedral_deg = 0;
  } else {
    s.min_dihedral_deg = dihedral_deg_from_key(a.max_dihedral_key);
    s.max_dihedral_deg = dihedral_deg_from_key(a.min_dihedral_key);
  }
  if (s.hexes == 0) s.min_scaled_jacobian_corner = s.min_scaled_jacobian_gauss = 1;
  return s;
}

}  // namespace

QualityReport measure_quality(const mesh::Mesh& mesh) {
  // Dense slots for the labels present.
  std::vector<int> slot(static_cast<std::size_t>(kMaxLabel) + 1, -1);
  std::vector<Label> present;
  for (Label l : mesh.labels) {
    if (slot[l] < 0) {
      slot[l] = 0;
      present.push_back(l);
    }
  }
  std::sort(present.begin(), present.end());
  for (std::size_t i = 0; i < present.size(); ++i) slot[present[i]] = static_cast<int>(i);
  std::vector<Accum> init;
  for (Label l : present) init.push_back(empty_accum(l));

  // Deterministic reduction: the same chunking and combination order on every run, so
  // floating-point volume sums are identical whatever the thread count.
  using Acc = std::vector<Accum>;
  Acc per = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::int64_t>(0, mesh.num_cells(), 1 << 16), init,
      [&](const tbb::blocked_range<std::int64_t>& r, Acc acc) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          add(acc[static_cast<std::size_t>(slot[mesh.labels[c]])],
              mesh::cell_info(mesh.cell_type(c)), evaluate(mesh, c));
        }
        return acc;
      },
      [](Acc a, const Acc& b) {
        for (std::size_t i = 0; i < a.size(); ++i) merge(a[i], b[i]);
        return a;
      });
  QualityReport report;
  Accum total = empty_accum(0);
  for (const Accum& a : per) {
    merge(total, a);
    report.per_label.push_back(finish(a));
  }
  report.total = finish(total);
  return report;
}

std::vector<std::int64_t> find_invalid_cells(const mesh::Mesh& mesh) {
  std::vector<std::int64_t> bad;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (evaluate(mesh, c).inverted) bad.push_back(c);
  }
  return bad;
}

}  // namespace voxmesh::quality
