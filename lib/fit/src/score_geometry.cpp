#include "score_geometry.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "voxmesh/mesh/topology.h"

namespace voxmesh::fit::score_detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 point_vec(const mesh::Mesh& mesh, Index id) {
  const double* p = mesh.point(id);
  return Vec3(p[0], p[1], p[2]);
}

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

}  // namespace

void split_face(const Vec3* nodes, int size, std::vector<Triangle>* out) {
  if (size == 3) {
    out->push_back({nodes[0], nodes[1], nodes[2]});
    return;
  }
  const Vec3 centre = 0.25 * (nodes[0] + nodes[1] + nodes[2] + nodes[3]);
  for (int e = 0; e < 4; ++e) out->push_back({nodes[e], nodes[(e + 1) % 4], centre});
}

void split_cell(const mesh::Mesh& mesh, std::int64_t c, std::vector<Tet>* out) {
  const mesh::CellTypeInfo& info = mesh::cell_info(mesh.cell_type(c));
  const Index* v = mesh.cell_nodes(c);
  Vec3 centre = Vec3::Zero();
  for (int i = 0; i < info.num_nodes; ++i) centre += point_vec(mesh, v[i]);
  centre /= info.num_nodes;
  std::vector<Triangle> tris;
  tris.reserve(4);
  for (int f = 0; f < info.num_faces; ++f) {
    const mesh::LocalFace& lf = info.faces[f];
    Vec3 nodes[4];
    for (int i = 0; i < lf.size; ++i) nodes[i] = point_vec(mesh, v[lf.nodes[i]]);
    tris.clear();
    split_face(nodes, lf.size, &tris);
    // The face is counter-clockwise seen from outside, the centre inside: (t0, t2, t1, c)
    // is positive for a positive cell.
    for (const Triangle& t : tris) out->push_back({t[0], t[2], t[1], centre});
  }
}

std::vector<std::int64_t> cells_of_label(const mesh::Mesh& mesh, Label label) {
  std::vector<std::int64_t> cells;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    if (mesh.labels[c] == label && mesh::cell_dimension(mesh.cell_type(c)) == 3) cells.push_back(c);
  }
  return cells;
}

std::vector<Triangle> boundary_triangles(const mesh::Mesh& mesh,
                                         const std::vector<std::int64_t>& cells,
                                         std::vector<Index>* nodes,
                                         std::vector<std::array<Index, 4>>* triangle_faces) {
  // The structure alone (same points), so that its faces shared with other structures
  // are boundary faces.
  mesh::Mesh sub;
  sub.points = mesh.points;
  for (const std::int64_t c : cells) sub.add_cell(mesh.cell_type(c), mesh.cell_nodes(c), 1);
  const mesh::NodeCells incidence = mesh::node_cells(sub);
  const mesh::FaceTable table = mesh::build_faces(sub, incidence, mesh::FaceSelection::kBoundary);
  std::vector<Triangle> tris;
  tris.reserve(table.faces.size() * 4);
  for (const mesh::Face& f : table.faces) {
    if (!f.boundary()) continue;
    const std::array<Index, 4> ids = mesh::face_nodes(sub, f, 0);
    const int size = mesh::face_size(sub, f);
    Vec3 corners[4];
    for (int i = 0; i < size; ++i) corners[i] = point_vec(sub, ids[i]);
    const std::size_t first = tris.size();
    split_face(corners, size, &tris);
    if (triangle_faces) {
      std::array<Index, 4> face = ids;
      if (size == 3) face[3] = -1;
      triangle_faces->insert(triangle_faces->end(), tris.size() - first, face);
    }
    if (nodes) nodes->insert(nodes->end(), ids.begin(), ids.begin() + size);
  }
  if (nodes) {
    std::sort(nodes->begin(), nodes->end());
    nodes->erase(std::unique(nodes->begin(), nodes->end()), nodes->end());
  }
  return tris;
}

Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t) {
  const Vec3& a = t[0];
  const Vec3& b = t[1];
  const Vec3& c = t[2];
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;  // vertex a
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;  // vertex b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return closest_on_segment(p, a, b);  // edge ab
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;  // vertex c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return closest_on_segment(p, a, c);  // edge ac
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return closest_on_segment(p, b, c);  // bc
  const double sum = va + vb + vc;
  if (!(std::abs(sum) > 0)) {
    // A degenerate (flat) triangle: its closest point is on an edge.
    Vec3 best = closest_on_segment(p, a, b);
    for (const Vec3& q : {closest_on_segment(p, a, c), closest_on_segment(p, b, c)}) {
      if ((p - q).squaredNorm() < (p - best).squaredNorm()) best = q;
    }
    return best;
  }
  const double v = vb / sum, w = vc / sum;
  return a + v * ab + w * ac;
}

double point_triangle_distance(const Vec3& p, const Triangle& t) {
  return (p - closest_point_on_triangle(p, t)).norm();
}

TetFrame::TetFrame(const Tet& t) : v0(t[0]) {
  Eigen::Matrix3d m;
  m.col(0) = t[1] - t[0];
  m.col(1) = t[2] - t[0];
  m.col(2) = t[3] - t[0];
  double longest = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) longest = std::max(longest, (t[i] - t[j]).norm());
  const double det = m.determinant();
  valid = std::isfinite(det) && std::abs(det) > 1e-12 * longest * longest * longest;
  if (valid) inverse = m.inverse();
}

void BucketGrid::build(const std::vector<Vec3>& lo, const std::vector<Vec3>& hi) {
  const std::int64_t n = static_cast<std::int64_t>(lo.size());
  start_.clear();
  items_.clear();
  if (n == 0) return;
  Vec3 box_lo = lo[0], box_hi = hi[0];
  double mean_size = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    box_lo = box_lo.cwiseMin(lo[i]);
    box_hi = box_hi.cwiseMax(hi[i]);
    mean_size += (hi[i] - lo[i]).maxCoeff();
  }
  mean_size /= static_cast<double>(n);
  const Vec3 extent = box_hi - box_lo;
  const double largest = std::max(extent.maxCoeff(), 1e-12);
  // About 2 buckets per item (flat sets of items: the thin axes count as 1e-3 of the
  // largest), never much smaller than an item so that an item spans few buckets.
  const Vec3 e = extent.cwiseMax(1e-3 * largest);
  h_ = std::max(std::cbrt(e.prod() / (2.0 * static_cast<double>(n))), mean_size);
  h_ = std::max(h_, 1e-9 * largest);
  const auto count_dims = [&] {
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent[a] / h_)));
    }
    return static_cast<double>(dims_[0]) * static_cast<double>(dims_[1]) *
           static_cast<double>(dims_[2]);
  };
  while (count_dims() > 8.0 * static_cast<double>(n) + 1000.0) h_ *= 1.25;
  origin_ = box_lo;
  const std::int64_t buckets = dims_[0] * dims_[1] * dims_[2];
  std::vector<std::int64_t> counts(buckets + 1, 0);
  const auto for_buckets = [&](std::int64_t item, const auto& visit) {
    const std::array<std::int64_t, 3> a = cell_of(lo[item]);
    const std::array<std::int64_t, 3> b = cell_of(hi[item]);
    for (std::int64_t k = a[2]; k <= b[2]; ++k)
      for (std::int64_t j = a[1]; j <= b[1]; ++j)
        for (std::int64_t i = a[0]; i <= b[0]; ++i) visit(flat(i, j, k));
  };
  for (std::int64_t t = 0; t < n; ++t) for_buckets(t, [&](std::int64_t b) { ++counts[b + 1]; });
  for (std::int64_t b = 0; b < buckets; ++b) counts[b + 1] += counts[b];
  start_ = counts;
  items_.resize(static_cast<std::size_t>(counts[buckets]));
  for (std::int64_t t = 0; t < n; ++t) {
    for_buckets(t, [&](std::int64_t b) { items_[counts[b]++] = static_cast<std::int32_t>(t); });
  }
}

std::array<std::int64_t, 3> BucketGrid::cell_of(const Vec3& p) const {
  std::array<std::int64_t, 3> c{};
  for (int a = 0; a < 3; ++a) {
    // Compared before the conversion: a far-away or non-finite coordinate is clamped.
    const double x = std::floor((p[a] - origin_[a]) / h_);
    const double top = static_cast<double>(dims_[a] - 1);
    c[a] = !(x > 0) ? 0 : x >= top ? dims_[a] - 1 : static_cast<std::int64_t>(x);
  }
  return c;
}

TriangleDistance::TriangleDistance(std::vector<Triangle> triangles)
    : triangles_(std::move(triangles)) {
  const std::int32_t n = static_cast<std::int32_t>(triangles_.size());
  if (n == 0) return;
  std::vector<Vec3> centroid(triangles_.size());
  order_.resize(triangles_.size());
  for (std::int32_t t = 0; t < n; ++t) {
    centroid[t] = (triangles_[t][0] + triangles_[t][1] + triangles_[t][2]) / 3.0;
    order_[t] = t;
  }
  nodes_.reserve(triangles_.size() / 2 + 1);  // about 2 N / 4 nodes
  build(0, n, centroid);
}

std::int32_t TriangleDistance::build(std::int32_t first, std::int32_t count,
                                     const std::vector<Vec3>& centroid) {
  const std::int32_t id = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  Vec3 lo = triangles_[order_[first]][0], hi = lo;
  Vec3 clo = centroid[order_[first]], chi = clo;
  for (std::int32_t i = first; i < first + count; ++i) {
    const Triangle& t = triangles_[order_[i]];
    for (const Vec3& v : t) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    clo = clo.cwiseMin(centroid[order_[i]]);
    chi = chi.cwiseMax(centroid[order_[i]]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  if (count <= 4) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const std::int32_t half = count / 2;
  // Ties broken by triangle id, so the tree (and nothing else) does not depend on the
  // standard library's nth_element.
  std::nth_element(order_.begin() + first, order_.begin() + first + half,
                   order_.begin() + first + count, [&](std::int32_t x, std::int32_t y) {
                     const double cx = centroid[x][axis], cy = centroid[y][axis];
                     return cx < cy || (cx == cy && x < y);
                   });
  const std::int32_t left = build(first, half, centroid);
  const std::int32_t right = build(first + half, count - half, centroid);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

double TriangleDistance::distance(const Vec3& p) const { return closest(p, nullptr); }

double TriangleDistance::closest(const Vec3& p, Vec3* point, std::int32_t* triangle) const {
  if (nodes_.empty()) return kInf;
  const auto box_distance = [&](const Node& n) {
    return (p.cwiseMax(n.lo).cwiseMin(n.hi) - p).norm();
  };
  double best = kInf;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance(n) >= best) continue;
    if (n.left < 0) {
      for (std::int32_t i = n.first; i < n.first + n.count; ++i) {
        const Vec3 q = closest_point_on_triangle(p, triangles_[order_[i]]);
        const double d = (p - q).norm();
        if (d < best) {
          best = d;
          if (point != nullptr) *point = q;
          if (triangle != nullptr) *triangle = order_[i];
        }
      }
      continue;
    }
    const double dl = box_distance(nodes_[n.left]), dr = box_distance(nodes_[n.right]);
    // The nearer child on top of the stack (searched first).
    if (dl <= dr) {
      if (dr < best) stack[top++] = n.right;
      if (dl < best) stack[top++] = n.left;
    } else {
      if (dl < best) stack[top++] = n.left;
      if (dr < best) stack[top++] = n.right;
    }
  }
  return best;
}

CellLocator::CellLocator(const mesh::Mesh& mesh, std::vector<std::int64_t> cells)
    : mesh_(&mesh), cells_(std::move(cells)) {
  lo_.resize(cells_.size());
  hi_.resize(cells_.size());
  for (std::size_t i = 0; i < cells_.size(); ++i) {
    const Index* v = mesh.cell_nodes(cells_[i]);
    Vec3 a = point_vec(mesh, v[0]), b = a;
    for (int k = 1; k < mesh.cell_size(cells_[i]); ++k) {
      a = a.cwiseMin(point_vec(mesh, v[k]));
      b = b.cwiseMax(point_vec(mesh, v[k]));
    }
    const Vec3 pad = Vec3::Constant(1e-9 * std::max(1.0, (b - a).maxCoeff()));
    lo_[i] = a - pad;
    hi_[i] = b + pad;
    box_lo_ = i == 0 ? lo_[i] : box_lo_.cwiseMin(lo_[i]);
    box_hi_ = i == 0 ? hi_[i] : box_hi_.cwiseMax(hi_[i]);
  }
  grid_.build(lo_, hi_);
}

bool CellLocator::contains(const Vec3& p) const {
  if (grid_.empty()) return false;
  if ((p.array() < box_lo_.array()).any() || (p.array() > box_hi_.array()).any()) return false;
  const std::array<std::int64_t, 3> c = grid_.cell_of(p);
  const std::int64_t b = grid_.flat(c[0], c[1], c[2]);
  std::vector<Tet> tets;
  for (const std::int32_t* i = grid_.begin(b); i != grid_.end(b); ++i) {
    if ((p.array() < lo_[*i].array()).any() || (p.array() > hi_[*i].array()).any()) continue;
    tets.clear();
    split_cell(*mesh_, cells_[*i], &tets);
    for (const Tet& t : tets) {
      if (TetFrame(t).contains(p)) return true;
    }
  }
  return false;
}

}  // namespace voxmesh::fit::score_detail
