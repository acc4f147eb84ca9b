#include "voxmesh/quality/element_report.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "cell_geometry.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::quality {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using detail::point_of;

struct Partial {
  // Groups keyed by (label, type); worst candidates kept as bounded lists.
  std::map<std::pair<Label, int>, ElementGroup> groups;
  std::vector<WorstElement> worst_tets, worst_hexes;
};

void keep_worst(std::vector<WorstElement>& list, const WorstElement& e, int n) {
  if (n <= 0) return;
  if (static_cast<int>(list.size()) == n && e.value >= list.back().value) return;
  auto at = std::upper_bound(list.begin(), list.end(), e, [](const auto& a, const auto& b) {
    return a.value < b.value || (a.value == b.value && a.id < b.id);
  });
  list.insert(at, e);
  if (static_cast<int>(list.size()) > n) list.pop_back();
}

ElementGroup fresh(Label label, mesh::CellType type) {
  ElementGroup g;
  g.label = label;
  g.type = type;
  g.min_volume = kInf;
  g.max_volume = -kInf;
  g.min_dihedral_deg = kInf;
  g.max_dihedral_deg = -kInf;
  g.min_radius_ratio = kInf;
  g.max_aspect_ratio = -kInf;
  g.min_scaled_jacobian_corner = kInf;
  g.min_scaled_jacobian_gauss = kInf;
  return g;
}

void merge_group(ElementGroup& a, const ElementGroup& b) {
  a.count += b.count;
  a.inverted += b.inverted;
  a.volume += b.volume;
  a.min_volume = std::min(a.min_volume, b.min_volume);
  a.max_volume = std::max(a.max_volume, b.max_volume);
  a.min_dihedral_deg = std::min(a.min_dihedral_deg, b.min_dihedral_deg);
  a.max_dihedral_deg = std::max(a.max_dihedral_deg, b.max_dihedral_deg);
  a.min_radius_ratio = std::min(a.min_radius_ratio, b.min_radius_ratio);
  a.max_aspect_ratio = std::max(a.max_aspect_ratio, b.max_aspect_ratio);
  a.min_scaled_jacobian_corner =
      std::min(a.min_scaled_jacobian_corner, b.min_scaled_jacobian_corner);
  a.min_scaled_jacobian_gauss = std::min(a.min_scaled_jacobian_gauss, b.min_scaled_jacobian_gauss);
  for (std::size_t k = 0; k < a.min_dihedral_histogram.size(); ++k) {
    a.min_dihedral_histogram[k] += b.min_dihedral_histogram[k];
  }
  for (std::size_t k = 0; k < a.scaled_jacobian_histogram.size(); ++k) {
    a.scaled_jacobian_histogram[k] += b.scaled_jacobian_histogram[k];
  }
}

// Metrics that do not apply to a group read 0 rather than an infinity.
void finish_group(ElementGroup& g) {
  for (double* x :
       {&g.min_volume, &g.max_volume, &g.min_dihedral_deg, &g.max_dihedral_deg, &g.min_radius_ratio,
        &g.max_aspect_ratio, &g.min_scaled_jacobian_corner, &g.min_scaled_jacobian_gauss}) {
    if (!std::isfinite(*x)) *x = 0;
  }
}

}  // namespace

TetShape tet_shape(const double* p0, const double* p1, const double* p2, const double* p3) {
  using V = std::array<double, 3>;
  auto sub = [](const double* x, const double* y) {
    return V{x[0] - y[0], x[1] - y[1], x[2] - y[2]};
  };
  auto cross = [](const V& x, const V& y) {
    return V{x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
  };
  auto dot = [](const V& x, const V& y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  auto norm = [&](const V& x) { return std::sqrt(dot(x, x)); };
  const V a = sub(p1, p0), b = sub(p2, p0), c = sub(p3, p0);
  const double det = dot(a, cross(b, c));  // 6 x signed volume
  const double area = 0.5 * (norm(cross(a, b)) + norm(cross(a, c)) + norm(cross(b, c)) +
                             norm(cross(sub(p2, p1), sub(p3, p1))));
  if (!(std::abs(det) > 0) || !(area > 0)) return {0, kInf};
  const double r_in = std::abs(det) / (2 * area);  // 3 V / area, V = |det| / 6
  // Circumradius: |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (2 |det|).
  const V bc = cross(b, c), ca = cross(c, a), ab = cross(a, b);
  const double la = dot(a, a), lb = dot(b, b), lc = dot(c, c);
  const V num{la * bc[0] + lb * ca[0] + lc * ab[0], la * bc[1] + lb * ca[1] + lc * ab[1],
              la * bc[2] + lb * ca[2] + lc * ab[2]};
  const double r_circ = norm(num) / (2 * std::abs(det));
  const double* v[4] = {p0, p1, p2, p3};
  double l_max = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) l_max = std::max(l_max, norm(sub(v[i], v[j])));
  }
  return {3 * r_in / r_circ, l_max / (2 * std::sqrt(6.0) * r_in)};
}

std::int64_t ElementReport::inverted() const {
  std::int64_t n = 0;
  for (const auto& t : totals) n += t.inverted;
  return n;
}

ElementReport analyse_elements(const mesh::Mesh& m, int worst) {
  const std::int64_t n = m.num_cells();
  Partial all = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, n, 1 << 14), Partial{},
      [&](const tbb::blocked_range<std::int64_t>& r, Partial p) {
        for (std::int64_t c = r.begin(); c != r.end(); ++c) {
          const mesh::CellType type = m.cell_type(c);
          const mesh::CellTypeInfo& info = mesh::cell_info(type);
          if (info.dimension != 3) continue;
          const Label label = m.labels[c];
          auto [it, added] = p.groups.try_emplace({label, static_cast<int>(type)});
          if (added) it->second = fresh(label, type);
          ElementGroup& g = it->second;
          const Index* v = m.cell_nodes(c);
          double volume = 0;
          bool inverted = false;
          WorstElement w;
          w.id = c;
          w.label = label;
          w.type = type;
          for (int k = 0; k < info.num_nodes; ++k) {
            for (int a = 0; a < 3; ++a) w.centroid[a] += m.point(v[k])[a] / info.num_nodes;
          }
          if (info.num_nodes == 4) {
            const AngleRange ang = tet_dihedral_range(point_of(m, v[0]), point_of(m, v[1]),
                                                      point_of(m, v[2]), point_of(m, v[3]));
            volume = tet_volume(point_of(m, v[0]), point_of(m, v[1]), point_of(m, v[2]),
                                point_of(m, v[3]));
            inverted = volume <= 0;
            const TetShape s =
                tet_shape(m.point(v[0]), m.point(v[1]), m.point(v[2]), m.point(v[3]));
            g.min_dihedral_deg = std::min(g.min_dihedral_deg, ang.min_deg);
            g.max_dihedral_deg = std::max(g.max_dihedral_deg, ang.max_deg);
            g.min_radius_ratio = std::min(g.min_radius_ratio, s.radius_ratio);
            g.max_aspect_ratio = std::max(g.max_aspect_ratio, s.aspect_ratio);
            const int bin = inverted ? 0 : std::clamp(static_cast<int>(ang.min_deg / 10), 0, 8);
            ++g.min_dihedral_histogram[static_cast<std::size_t>(bin)];
            w.value = inverted ? -1 : ang.min_deg;
            keep_worst(p.worst_tets, w, worst);
          } else if (info.trilinear) {
            std::array<Point, 8> q;
            for (int i = 0; i < 8; ++i) q[i] = point_of(m, v[i]);
            const HexMetrics h = hex_metrics(q);
            volume = h.volume;
            inverted = h.volume <= 0 || h.min_corner_jacobian <= 0 || h.min_gauss_jacobian <= 0;
            g.min_scaled_jacobian_corner =
                std::min(g.min_scaled_jacobian_corner, h.scaled_jacobian_corner);
            g.min_scaled_jacobian_gauss =
                std::min(g.min_scaled_jacobian_gauss, h.scaled_jacobian_gauss);
            const int bin = std::clamp(static_cast<int>(h.scaled_jacobian_corner * 10), 0, 9);
            ++g.scaled_jacobian_histogram[static_cast<std::size_t>(bin)];
            w.value = h.scaled_jacobian_corner;
            keep_worst(p.worst_hexes, w, worst);
          } else {
            volume = detail::covering_tets_volume(m, info, v, &inverted);
          }
          ++g.count;
          g.inverted += inverted;
          g.volume += volume;
          g.min_volume = std::min(g.min_volume, volume);
          g.max_volume = std::max(g.max_volume, volume);
        }
        return p;
      },
      [&](Partial a, const Partial& b) {
        for (const auto& [key, g] : b.groups) {
          auto [it, added] = a.groups.try_emplace(key, g);
          if (!added) merge_group(it->second, g);
        }
        for (const auto& w : b.worst_tets) keep_worst(a.worst_tets, w, worst);
        for (const auto& w : b.worst_hexes) keep_worst(a.worst_hexes, w, worst);
        return a;
      });

  ElementReport out;
  std::map<int, ElementGroup> totals;
  for (auto& [key, g] : all.groups) {
    auto [it, added] = totals.try_emplace(key.second, fresh(0, g.type));
    merge_group(it->second, g);
    out.groups.push_back(g);
  }
  for (auto& [type, g] : totals) out.totals.push_back(g);
  for (auto& g : out.groups) finish_group(g);
  for (auto& g : out.totals) finish_group(g);
  out.worst_tets = std::move(all.worst_tets);
  out.worst_hexes = std::move(all.worst_hexes);
  return out;
}

}  // namespace voxmesh::quality
