#include "voxmesh/quality/report.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <limits>

#include "voxmesh/quality/metrics.h"

namespace voxmesh::quality {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Point point_of(const mesh::Mesh& m, Index id) {
  const double* p = m.point(id);
  return {p[0], p[1], p[2]};
}

struct CellQuality {
  double volume = 0;
  double min_dihedral = kInf, max_dihedral = -kInf;
  double sj_corner = kInf, sj_gauss = kInf;
  bool inverted = false;
};

// Volume as the sum of the cell's covering tets; `bad` when one of them is not positive.
double tets_volume(const mesh::Mesh& m, std::int64_t c, bool* bad) {
  const mesh::CellTets& tets = mesh::cell_tets(m.cell_type(c));
  const Index* v = m.cell_nodes(c);
  double vol = 0;
  for (int t = 0; t < tets.count; ++t) {
    const int* k = tets.nodes[t];
    const double tv = tet_volume(point_of(m, v[k[0]]), point_of(m, v[k[1]]), point_of(m, v[k[2]]),
                                 point_of(m, v[k[3]]));
    *bad |= tv <= 0;
    vol += tv;
  }
  return vol;
}

CellQuality evaluate(const mesh::Mesh& m, std::int64_t c) {
  const Index* v = m.cell_nodes(c);
  CellQuality q{};  // the member initialisers mark "no angle / no Jacobian measured"
  switch (m.cell_type(c)) {
    case mesh::CellType::kTetrahedron: {
      const Point a = point_of(m, v[0]), b = point_of(m, v[1]), cc = point_of(m, v[2]),
                  d = point_of(m, v[3]);
      q.volume = tet_volume(a, b, cc, d);
      const AngleRange r = tet_dihedral_range(a, b, cc, d);
      q.min_dihedral = r.min_deg;
      q.max_dihedral = r.max_deg;
      q.inverted = q.volume <= 0;
      break;
    }
    case mesh::CellType::kHexahedron: {
      std::array<Point, 8> p;
      for (int i = 0; i < 8; ++i) p[i] = point_of(m, v[i]);
      const HexMetrics h = hex_metrics(p);
      q.volume = h.volume;
      q.sj_corner = h.scaled_jacobian_corner;
      q.sj_gauss = h.scaled_jacobian_gauss;
      q.inverted = h.volume <= 0 || h.min_corner_jacobian <= 0 || h.min_gauss_jacobian <= 0;
      break;
    }
    case mesh::CellType::kWedge:
    case mesh::CellType::kPyramid: {
      bool bad = false;
      q.volume = tets_volume(m, c, &bad);
      q.inverted = bad;
      break;
    }
  }
  return q;
}

QualityStats empty_stats(Label label) {
  QualityStats s;
  s.label = label;
  s.min_volume = kInf;
  s.max_volume = -kInf;
  s.min_dihedral_deg = kInf;
  s.max_dihedral_deg = -kInf;
  s.min_scaled_jacobian_corner = kInf;
  s.min_scaled_jacobian_gauss = kInf;
  return s;
}

void add(QualityStats& s, mesh::CellType t, const CellQuality& q) {
  (t == mesh::CellType::kTetrahedron  ? s.tets
   : t == mesh::CellType::kHexahedron ? s.hexes
                                      : s.other_cells)++;
  s.volume += q.volume;
  s.min_volume = std::min(s.min_volume, q.volume);
  s.max_volume = std::max(s.max_volume, q.volume);
  s.min_dihedral_deg = std::min(s.min_dihedral_deg, q.min_dihedral);
  s.max_dihedral_deg = std::max(s.max_dihedral_deg, q.max_dihedral);
  s.min_scaled_jacobian_corner = std::min(s.min_scaled_jacobian_corner, q.sj_corner);
  s.min_scaled_jacobian_gauss = std::min(s.min_scaled_jacobian_gauss, q.sj_gauss);
  s.inverted += q.inverted;
}

void merge(QualityStats& a, const QualityStats& b) {
  a.tets += b.tets;
  a.hexes += b.hexes;
  a.other_cells += b.other_cells;
  a.volume += b.volume;
  a.min_volume = std::min(a.min_volume, b.min_volume);
  a.max_volume = std::max(a.max_volume, b.max_volume);
  a.min_dihedral_deg = std::min(a.min_dihedral_deg, b.min_dihedral_deg);
  a.max_dihedral_deg = std::max(a.max_dihedral_deg, b.max_dihedral_deg);
  a.min_scaled_jacobian_corner =
      std::min(a.min_scaled_jacobian_corner, b.min_scaled_jacobian_corner);
  a.min_scaled_jacobian_gauss = std::min(a.min_scaled_jacobian_gauss, b.min_scaled_jacobian_gauss);
  a.inverted += b.inverted;
}

// Replace the "no such element" sentinels by neutral values for reporting.
void finish(QualityStats& s) {
  if (s.cells() == 0) s.min_volume = s.max_volume = 0;
  if (s.tets == 0) s.min_dihedral_deg = s.max_dihedral_deg = 0;
  if (s.hexes == 0) s.min_scaled_jacobian_corner = s.min_scaled_jacobian_gauss = 1;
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
  std::vector<QualityStats> init;
  for (Label l : present) init.push_back(empty_stats(l));

  // Deterministic reduction: the same chunking and combination order on every run, so
  // floating-point volume sums are identical whatever the thread count.
  using Acc = std::vector<QualityStats>;
  Acc per = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::int64_t>(0, mesh.num_cells(), 1 << 16), init,
      [&](const tbb::blocked_range<std::int64_t>& r, Acc acc) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          add(acc[static_cast<std::size_t>(slot[mesh.labels[c]])], mesh.cell_type(c),
              evaluate(mesh, c));
        }
        return acc;
      },
      [](Acc a, const Acc& b) {
        for (std::size_t i = 0; i < a.size(); ++i) merge(a[i], b[i]);
        return a;
      });
  QualityReport report;
  report.total = empty_stats(0);
  for (auto& s : per) {
    merge(report.total, s);
    finish(s);
  }
  finish(report.total);
  report.per_label = std::move(per);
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
