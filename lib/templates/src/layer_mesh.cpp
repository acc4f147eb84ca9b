#include "voxmesh/templates/layer_mesh.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "voxmesh/quality/metrics.h"

namespace voxmesh::templates {

namespace {

// A quad grid of a 2-D parameter domain plus, per node, the ray it extrudes along:
// local bottom point (on the bone), unit direction, thickness.
struct LayerGrid {
  std::vector<Eigen::Vector2d> param;  // (s1, s2) or (x, y)
  std::vector<std::array<Index, 4>> quads;
  std::vector<Eigen::Vector3d> bottom;
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> thickness;
};

// Node ids by position in the parameter plane (quantised to 1e-9), so that blocks that
// compute a shared edge by the same formula share its nodes.
class NodeIndex {
 public:
  explicit NodeIndex(std::vector<Eigen::Vector2d>* nodes) : nodes_(nodes) {}
  Index id(const Eigen::Vector2d& p) {
    const auto key = std::make_pair(std::llround(p.x() * 1e9), std::llround(p.y() * 1e9));
    auto it = map_.find(key);
    if (it != map_.end()) return it->second;
    const Index i = static_cast<Index>(nodes_->size());
    nodes_->push_back(p);
    map_.emplace(key, i);
    return i;
  }

 private:
  std::vector<Eigen::Vector2d>* nodes_;
  std::map<std::pair<long long, long long>, Index> map_;
};

// Counter-clockwise in the parameter plane (the orientation the extrusion makes positive
// in the local frame, see layer_mesh.h).
void orient_ccw(const std::vector<Eigen::Vector2d>& p, std::array<Index, 4>* q) {
  double area2 = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = p[(*q)[i]];
    const Eigen::Vector2d& b = p[(*q)[(i + 1) % 4]];
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  if (area2 < 0) std::swap((*q)[1], (*q)[3]);
}

// How far the tet split of a warped quad c0 c1 c2 c3 along the diagonal (a, a + 2) stays
// inside the face: the minimum over the centroid and the points a quarter of the way to
// each corner of the distance, along `out`, by which the point lies outside the split's
// triangles (negative: a triangle bulges out past it).
double split_margin(const std::array<Eigen::Vector3d, 4>& c, int a, const Eigen::Vector3d& out) {
  const Eigen::Vector3d& p = c[a];
  const Eigen::Vector3d& r = c[(a + 2) % 4];
  const Eigen::Vector3d tris[2][3] = {{p, c[(a + 1) % 4], r}, {p, r, c[(a + 3) % 4]}};
  const Eigen::Vector3d cen = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  double margin = std::numeric_limits<double>::max();
  for (int s = 0; s < 5; ++s) {
    const Eigen::Vector3d x = s == 0 ? cen : Eigen::Vector3d(0.75 * cen + 0.25 * c[s - 1]);
    // The triangle whose projection along `out` holds x decides; distance along `out`.
    double best = std::numeric_limits<double>::max();
    double best_outside = -std::numeric_limits<double>::max();
    for (const auto& t : tris) {
      const Eigen::Vector3d e1 = t[1] - t[0], e2 = t[2] - t[0];
      Eigen::Matrix3d m;
      m << e1, e2, out;
      const Eigen::Vector3d l = m.fullPivLu().solve(x - t[0]);
      const double outside = -std::min({l[0], l[1], 1 - l[0] - l[1]});
      if (outside < best) {
        best = outside;
        best_outside = l[2];
      }
    }
    margin = std::min(margin, best_outside);
  }
  return margin;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

Result<mesh::Mesh> extrude(const LayerGrid& g, const Frame& frame, const std::string& name,
                           Label label, int n_layers) {
  mesh::Mesh m;
  const Index nn = static_cast<Index>(g.param.size());
  const int nl = n_layers;
  std::vector<double> param;
  for (int k = 0; k <= nl; ++k) {
    const double f = static_cast<double>(k) / nl;
    for (Index i = 0; i < nn; ++i) {
      const Eigen::Vector3d w = frame.to_world(g.bottom[i] + (f * g.thickness[i]) * g.dir[i]);
      m.points.insert(m.points.end(), {w.x(), w.y(), w.z()});
      param.insert(param.end(), {g.param[i].x(), g.param[i].y(), f});
    }
  }
  auto layer_point = [&](Index i, int k) -> Eigen::Vector3d {
    return g.bottom[i] + (static_cast<double>(k) / nl * g.thickness[i]) * g.dir[i];
  };
  // Local orientation positive by construction; a mirrored frame reverses it.
  const bool flip = frame.mirrored();
  m.set_uniform(mesh::CellType::kHexahedron);
  std::vector<int> cell_layer;
  for (int k = 0; k < nl; ++k) {
    for (const auto& q0 : g.quads) {
      std::array<Index, 4> q = q0;
      if (flip) std::swap(q[1], q[3]);
      // A boundary quad on the curved bone or articular surface is warped. Consumers that
      // split each hexahedron into tets (meshcheck splits the bottom face along 1-3 and the
      // top along 4-6) get triangles that bulge out of the face on one of the two
      // diagonals; number the nodes so that the split's triangles stay on the inner side.
      if (k == 0 || k == nl - 1) {
        const bool bottom = k == 0;
        const int layer = bottom ? 0 : nl;
        std::array<Eigen::Vector3d, 4> c;
        for (int i = 0; i < 4; ++i) c[i] = layer_point(q[i], layer);
        const Eigen::Vector3d d =
            (g.dir[q[0]] + g.dir[q[1]] + g.dir[q[2]] + g.dir[q[3]]).normalized();
        const Eigen::Vector3d out = bottom ? -d : d;
        // Split along 1-3 (bottom) or along the nodes above 0-2 (top).
        const double m0 = split_margin(c, bottom ? 1 : 0, out);
        const double m1 = split_margin(c, bottom ? 0 : 1, out);
        if (m1 > m0) std::rotate(q.begin(), q.begin() + 1, q.end());
      }
      Index nodes[8];
      for (int c = 0; c < 4; ++c) {
        nodes[c] = q[c] + k * nn;
        nodes[c + 4] = q[c] + (k + 1) * nn;
      }
      m.add_cell(mesh::CellType::kHexahedron, nodes, label);
      cell_layer.push_back(k);
    }
  }
  // Positive volumes, checked (a fold in the bone surface would show here).
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    std::array<quality::Point, 8> pts;
    for (int i = 0; i < 8; ++i) {
      const double* p = m.point(m.cell_nodes(c)[i]);
      pts[i] = {p[0], p[1], p[2]};
    }
    const quality::HexMetrics hm = quality::hex_metrics(pts);
    if (!(hm.min_gauss_jacobian > 0 && hm.min_corner_jacobian > 0)) {
      return Status::error(ErrorCode::kQualityFailure,
                           name + ": layer mesh element " + std::to_string(c) +
                               " is inverted (the bone surface folds at this size)");
    }
  }
  // Boundary faces: faces of one cell only.
  const auto& info = mesh::cell_info(mesh::CellType::kHexahedron);
  std::map<std::array<Index, 4>, int> count;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    for (int f = 0; f < 6; ++f) {
      std::array<Index, 4> key;
      for (int i = 0; i < 4; ++i) key[i] = m.cell_nodes(c)[info.faces[f].nodes[i]];
      std::sort(key.begin(), key.end());
      ++count[key];
    }
  }
  const std::string up = upper(name);
  mesh::FaceSet sets[3] = {
      {up + "_ARTICULAR", {}}, {up + "_BONE_INTERFACE", {}}, {up + "_REST", {}}};
  const int bits[3] = {kCartilageArticular, kCartilageBoneInterface, kCartilageRest};
  std::vector<std::int32_t> tags(m.num_points(), 0);
  std::vector<std::vector<Index>> set_nodes(3);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    for (int f = 0; f < 6; ++f) {
      std::array<Index, 4> key;
      for (int i = 0; i < 4; ++i) key[i] = m.cell_nodes(c)[info.faces[f].nodes[i]];
      std::array<Index, 4> sorted = key;
      std::sort(sorted.begin(), sorted.end());
      if (count[sorted] != 1) continue;
      const int s = f == 1 ? 0 : (f == 0 ? 1 : 2);
      sets[s].faces.push_back({static_cast<Index>(c), static_cast<std::int8_t>(f)});
      for (Index n : key) {
        tags[n] |= bits[s];
        set_nodes[s].push_back(n);
      }
    }
  }
  for (int s = 0; s < 3; ++s) {
    std::sort(set_nodes[s].begin(), set_nodes[s].end());
    set_nodes[s].erase(std::unique(set_nodes[s].begin(), set_nodes[s].end()), set_nodes[s].end());
    m.node_sets.push_back({sets[s].name, std::move(set_nodes[s])});
    m.face_sets.push_back(std::move(sets[s]));
  }
  m.point_data.set(mesh::Attribute::float64("param", 3, std::move(param)));
  m.point_data.set(mesh::Attribute::int32("surface_tags", 1, std::move(tags)));
  m.label_names[label] = name;
  VOXMESH_RETURN_IF_ERROR(m.check_invariants());
  return m;
}

int cells_for(double length, double size) {
  return std::max(1, static_cast<int>(std::lround(length / size)));
}

}  // namespace

Status LayerMeshOptions::validate() const {
  if (!(size_mm > 0 && std::isfinite(size_mm))) {
    return Status::error(ErrorCode::kInvalidArgument, "size_mm must be > 0");
  }
  if (n_layers < 2 || n_layers > 64) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "n_layers must be in [2, 64], got " + std::to_string(n_layers));
  }
  return Status::ok();
}

Result<mesh::Mesh> femoral_cartilage_layer_mesh(const FemoralCartilageParams& p,
                                                const std::string& name, Label label,
                                                const LayerMeshOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const double b1[4] = {p.s1[0], p.notch_s1[0], p.notch_s1[1], p.s1[1]};
  const double b2[3] = {p.s2_deg[0], p.notch_s2_deg, p.s2_deg[1]};
  // s1 nodes: uniform in each segment.
  std::vector<double> s1;
  std::vector<int> s1_seg;
  for (int i = 0; i < 3; ++i) {
    const int n = cells_for(b1[i + 1] - b1[i], options.size_mm);
    for (int a = 0; a < n; ++a) {
      s1.push_back(b1[i] + (b1[i + 1] - b1[i]) * a / n);
      s1_seg.push_back(i);
    }
  }
  s1.push_back(b1[3]);
  // s2 nodes: equal arc length on the bone surface averaged over s1 (rho_b varies with
  // s2 from the condyles to the trochlea), in each segment.
  const int kSamples = 9;
  std::vector<double> s2;
  std::vector<int> s2_seg;
  for (int j = 0; j < 2; ++j) {
    const int m = 400;
    std::vector<double> arc(m + 1, 0.0);
    for (int k = 1; k <= m; ++k) {
      const double b = b2[j] + (b2[j + 1] - b2[j]) * (k - 0.5) / m;
      double rsum = 0;
      int rn = 0;
      for (int a = 0; a < kSamples; ++a) {
        const double x = p.s1[0] + (p.s1[1] - p.s1[0]) * (a + 0.5) / kSamples;
        if (!p.in_domain(x, b)) continue;
        auto rb = p.bone_distance(x, b);
        if (!rb) return rb.status();
        rsum += *rb;
        ++rn;
      }
      const double rho = rn ? rsum / rn : 20.0;
      arc[k] = arc[k - 1] + rho * (b2[j + 1] - b2[j]) / m * M_PI / 180.0;
    }
    const int n = cells_for(arc[m], options.size_mm);
    int k = 0;
    for (int c = 0; c < n; ++c) {
      const double target = arc[m] * c / n;
      while (k < m && arc[k + 1] < target) ++k;
      const double f = arc[k + 1] > arc[k] ? (target - arc[k]) / (arc[k + 1] - arc[k]) : 0.0;
      s2.push_back(b2[j] + (b2[j + 1] - b2[j]) * (k + f) / m);
      s2_seg.push_back(j);
    }
  }
  s2.push_back(b2[2]);
  const int n1 = static_cast<int>(s1.size()), n2 = static_cast<int>(s2.size());
  LayerGrid g;
  NodeIndex index(&g.param);
  std::vector<Index> id(static_cast<std::size_t>(n1) * n2, -1);
  for (int i = 0; i + 1 < n1; ++i) {
    for (int j = 0; j + 1 < n2; ++j) {
      if (s1_seg[i] == 1 && s2_seg[j] == 1) continue;  // the notch
      std::array<Index, 4> q;
      const int ci[4] = {i, i + 1, i + 1, i};
      const int cj[4] = {j, j, j + 1, j + 1};
      for (int c = 0; c < 4; ++c) q[c] = index.id({s1[ci[c]], s2[cj[c]]});
      orient_ccw(g.param, &q);
      g.quads.push_back(q);
    }
  }
  for (const Eigen::Vector2d& st : g.param) {
    auto rb = p.bone_distance(st.x(), st.y());
    if (!rb) return rb.status();
    const Eigen::Vector3d d = FemoralCartilageParams::direction(st.y() * M_PI / 180.0);
    g.bottom.push_back(Eigen::Vector3d(st.x(), 0, 0) + *rb * d);
    g.dir.push_back(d);
    g.thickness.push_back(p.thickness(st.x(), st.y()));
  }
  return extrude(g, p.bone.frame, name, label, options.n_layers);
}

namespace {

// Laplacian smoothing of the O-grid's interior nodes (the rim nodes stay on the
// ellipse). The blocks as built meet at the central block's corners with angles of 90,
// 135 and 135 deg; smoothing evens them towards 120 deg, which the tet6 split needs
// (measured on the default medial plate at 0.75 mm: min dihedral 12.9 deg unsmoothed).
// Jacobi sweeps on a convex domain keep every quad valid.
void smooth_interior(double a, double b, const Eigen::Vector2d& c, LayerGrid* g) {
  const std::size_t n = g->param.size();
  std::vector<std::vector<Index>> nbr(n);
  for (const auto& q : g->quads) {
    for (int k = 0; k < 4; ++k) {
      const Index u = q[k], v = q[(k + 1) % 4];
      nbr[u].push_back(v);
      nbr[v].push_back(u);
    }
  }
  std::vector<bool> on_rim(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d d = g->param[i] - c;
    on_rim[i] = std::fabs((d.x() / a) * (d.x() / a) + (d.y() / b) * (d.y() / b) - 1) < 1e-9;
  }
  std::vector<Eigen::Vector2d> next = g->param;
  for (int sweep = 0; sweep < 100; ++sweep) {
    for (std::size_t i = 0; i < n; ++i) {
      if (on_rim[i] || nbr[i].empty()) continue;
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (Index j : nbr[i]) sum += g->param[j];
      next[i] = sum / static_cast<double>(nbr[i].size());
    }
    g->param.swap(next);
    next = g->param;
  }
}

}  // namespace

Result<mesh::Mesh> tibial_cartilage_layer_mesh(const TibialCartilageParams& p,
                                               const std::string& name, Label label,
                                               const LayerMeshOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const double a = p.radii[0], b = p.radii[1];
  const double q = 0.5;
  const double alpha = q * a, beta = q * b;
  // The rim point the central block's corner connects to: along (1, 1) from (alpha, beta).
  const double A = 1 / (a * a) + 1 / (b * b);
  const double B = 2 * (alpha / (a * a) + beta / (b * b));
  const double C = alpha * alpha / (a * a) + beta * beta / (b * b) - 1;
  const double s = (-B + std::sqrt(B * B - 4 * A * C)) / (2 * A);
  const double phi_c = std::atan2((beta + s) / b, (alpha + s) / a);
  // Along-counts from the rim arcs (longer than the central block's edges), so that the
  // rim polygon and the thickness profile are resolved at the target size.
  auto arc = [&](double from, double to) {
    double len = 0;
    const int m = 256;
    for (int i = 0; i < m; ++i) {
      const double t0 = from + (to - from) * i / m, t1 = from + (to - from) * (i + 1) / m;
      len += std::hypot(a * (std::cos(t1) - std::cos(t0)), b * (std::sin(t1) - std::sin(t0)));
    }
    return len;
  };
  const int nx = cells_for(arc(phi_c, M_PI - phi_c), options.size_mm);
  const int ny = cells_for(arc(-phi_c, phi_c), options.size_mm);
  const int nr = cells_for(std::hypot(s, s), options.size_mm);
  LayerGrid g;
  NodeIndex index(&g.param);
  auto quad_grid = [&](int na, int nb, auto&& point) {
    for (int i = 0; i < na; ++i) {
      for (int j = 0; j < nb; ++j) {
        std::array<Index, 4> qd = {index.id(point(i, j)), index.id(point(i + 1, j)),
                                   index.id(point(i + 1, j + 1)), index.id(point(i, j + 1))};
        orient_ccw(g.param, &qd);
        g.quads.push_back(qd);
      }
    }
  };
  const Eigen::Vector2d c(p.center[0], p.center[1]);
  // Central block.
  quad_grid(nx, ny, [&](int i, int j) {
    return Eigen::Vector2d(c.x() - alpha + 2 * alpha * i / nx, c.y() - beta + 2 * beta * j / ny);
  });
  // Rim blocks: inner edge on the central block, outer on the ellipse, straight between.
  auto rim_block = [&](int n_along, auto&& inner, auto&& angle) {
    quad_grid(n_along, nr, [&](int i, int j) {
      const double f = static_cast<double>(j) / nr;
      const Eigen::Vector2d pin = inner(i);
      const double phi = angle(i);
      const Eigen::Vector2d pout(c.x() + a * std::cos(phi), c.y() + b * std::sin(phi));
      if (j == 0) return pin;
      if (j == nr) return pout;
      return Eigen::Vector2d((1 - f) * pin + f * pout);
    });
  };
  rim_block(
      ny, [&](int i) { return Eigen::Vector2d(c.x() + alpha, c.y() - beta + 2 * beta * i / ny); },
      [&](int i) { return -phi_c + 2 * phi_c * i / ny; });
  rim_block(
      ny, [&](int i) { return Eigen::Vector2d(c.x() - alpha, c.y() - beta + 2 * beta * i / ny); },
      [&](int i) { return M_PI + phi_c - 2 * phi_c * i / ny; });
  rim_block(
      nx, [&](int i) { return Eigen::Vector2d(c.x() - alpha + 2 * alpha * i / nx, c.y() + beta); },
      [&](int i) { return M_PI - phi_c - (M_PI - 2 * phi_c) * i / nx; });
  rim_block(
      nx, [&](int i) { return Eigen::Vector2d(c.x() - alpha + 2 * alpha * i / nx, c.y() - beta); },
      [&](int i) { return -M_PI + phi_c + (M_PI - 2 * phi_c) * i / nx; });
  smooth_interior(a, b, c, &g);
  for (const Eigen::Vector2d& xy : g.param) {
    auto zb = p.bone_height(xy.x(), xy.y());
    if (!zb) return zb.status();
    g.bottom.push_back(Eigen::Vector3d(xy.x(), xy.y(), *zb));
    g.dir.push_back(Eigen::Vector3d::UnitZ());
    g.thickness.push_back(p.thickness(xy.x(), xy.y()));
  }
  return extrude(g, p.bone.frame, name, label, options.n_layers);
}

Result<mesh::Mesh> cartilage_layer_mesh(const Template& t, const LayerMeshOptions& options) {
  if (const auto* f = std::get_if<FemoralCartilageParams>(&t.params)) {
    return femoral_cartilage_layer_mesh(*f, t.name, t.label, options);
  }
  if (const auto* b = std::get_if<TibialCartilageParams>(&t.params)) {
    return tibial_cartilage_layer_mesh(*b, t.name, t.label, options);
  }
  return Status::error(ErrorCode::kInvalidArgument,
                       "'" + t.name + "' is a " + template_type_name(t.params) +
                           " template, not a cartilage (no layer mesh)");
}

}  // namespace voxmesh::templates
