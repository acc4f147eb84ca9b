// Private geometry of the scoring (score.h): the conforming tet split of volume cells,
// boundary triangles of a structure, exact point-triangle distances with a uniform bucket
// grid, and point location in a set of tets.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::fit::score_detail {

using Vec3 = Eigen::Vector3d;
using Triangle = std::array<Vec3, 3>;
using Tet = std::array<Vec3, 4>;

// Appends the tets of 3-D cell `c` (score.h): every face joined to the cell centre, quad
// faces first cut into 4 triangles through their centre. Orientation follows the cell's.
void split_cell(const mesh::Mesh& mesh, std::int64_t c, std::vector<Tet>* out);

// The triangles of a quad (a, b, c, d) through its centre, or the triangle itself, in the
// face's winding, appended to `out`.
void split_face(const Vec3* nodes, int size, std::vector<Triangle>* out);

// Ids of the 3-D cells of `label`, ascending.
std::vector<std::int64_t> cells_of_label(const mesh::Mesh& mesh, Label label);

// Boundary triangles of the structure made of `cells` (faces of one of those cells only),
// quads split by split_face; in the order of build_faces (deterministic). `nodes`, when
// given, receives the ids of the mesh nodes on that boundary, ascending; `triangle_faces`,
// when given, the node ids of each triangle's face (a triangle face: 4th id -1).
std::vector<Triangle> boundary_triangles(
    const mesh::Mesh& mesh, const std::vector<std::int64_t>& cells,
    std::vector<Index>* nodes = nullptr,
    std::vector<std::array<Index, 4>>* triangle_faces = nullptr);

// Exact Euclidean distance from p to the closed triangle (a, b, c) (Ericson, Real-Time
// Collision Detection, 5.1.5: the Voronoi regions of vertices, edges and the face).
double point_triangle_distance(const Vec3& p, const Triangle& t);
// The point of the closed triangle nearest to p (the same Voronoi regions).
Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t);

// Barycentric coordinates of a tet, prepared once for many points: l = inverse (p - v0),
// inside when l >= -kBarycentricTolerance componentwise and sum(l) <= 1 + tolerance, so a
// point on a face, within rounding, is inside (either orientation). `valid` is false for
// a degenerate tet (|det| below 1e-12 of its longest edge cubed), which contains nothing.
constexpr double kBarycentricTolerance = 1e-9;
struct TetFrame {
  Vec3 v0 = Vec3::Zero();
  Eigen::Matrix3d inverse = Eigen::Matrix3d::Zero();
  bool valid = false;
  explicit TetFrame(const Tet& t);
  bool contains(const Vec3& p) const {
    if (!valid) return false;
    const Vec3 l = inverse * (p - v0);
    const double e = kBarycentricTolerance;
    return l[0] >= -e && l[1] >= -e && l[2] >= -e && l.sum() <= 1 + e;
  }
};

// A uniform grid of buckets over the bounding box of a set of boxes (triangles or tets);
// each bucket lists the items whose box overlaps it (CSR).
class BucketGrid {
 public:
  // lo/hi: the box of each item. About 2 buckets per item, at most ~8 per item + 1000.
  void build(const std::vector<Vec3>& lo, const std::vector<Vec3>& hi);
  bool empty() const { return start_.empty(); }
  // Bucket coordinates of p, clamped to the grid.
  std::array<std::int64_t, 3> cell_of(const Vec3& p) const;
  std::int64_t flat(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + dims_[0] * (j + dims_[1] * k);
  }
  const std::int32_t* begin(std::int64_t b) const { return items_.data() + start_[b]; }
  const std::int32_t* end(std::int64_t b) const { return items_.data() + start_[b + 1]; }
  const std::array<std::int64_t, 3>& dims() const { return dims_; }
  double cell_size() const { return h_; }

 private:
  Vec3 origin_ = Vec3::Zero();
  double h_ = 1;
  std::array<std::int64_t, 3> dims_{0, 0, 0};
  std::vector<std::int64_t> start_;
  std::vector<std::int32_t> items_;
};

// Distances to a triangle set: a bounding-volume hierarchy (median splits of the
// triangles' centroids along the longest axis, leaves of <= 4 triangles) searched
// branch-and-bound, nearer child first, skipping boxes farther than the nearest triangle
// found. Exact, and cheap also for points far from the set. Thread safe (const).
class TriangleDistance {
 public:
  explicit TriangleDistance(std::vector<Triangle> triangles);
  // +infinity when there are no triangles.
  double distance(const Vec3& p) const;
  // The same, and the nearest point of the set in `point` and its triangle's index in
  // triangles() in `triangle` (each when not null and the set is not empty).
  double closest(const Vec3& p, Vec3* point, std::int32_t* triangle = nullptr) const;
  const std::vector<Triangle>& triangles() const { return triangles_; }

 private:
  struct Node {
    Vec3 lo, hi;
    std::int32_t first = 0, count = 0;   // leaf: triangles order_[first, first + count)
    std::int32_t left = -1, right = -1;  // inner node: children
  };
  std::int32_t build(std::int32_t first, std::int32_t count, const std::vector<Vec3>& centroid);
  std::vector<Triangle> triangles_;
  std::vector<std::int32_t> order_;
  std::vector<Node> nodes_;
};

// One cell's quality measures as summarize_quality (score.h) takes them.
struct CellQuality {
  int kind = 0;  // 0 not a volume cell, 1 tet, 2 hex, 3 other volume cell
  bool inverted = false;
  double sj = std::numeric_limits<double>::infinity();                 // hex or tet scaled Jacobian
  double max_dihedral_key = -std::numeric_limits<double>::infinity();  // tets
};
CellQuality cell_quality(const mesh::Mesh& mesh, std::int64_t c);

// Point location in a set of volume cells of a mesh (the split above): a bucket grid over
// the cells' boxes; a query splits only the cells whose box holds the point. Thread safe
// (const). `mesh` must outlive the locator.
class CellLocator {
 public:
  CellLocator(const mesh::Mesh& mesh, std::vector<std::int64_t> cells);
  bool contains(const Vec3& p) const;

 private:
  const mesh::Mesh* mesh_;
  std::vector<std::int64_t> cells_;
  std::vector<Vec3> lo_, hi_;  // per cell, grown by the rounding the inside test tolerates
  BucketGrid grid_;
  Vec3 box_lo_ = Vec3::Zero(), box_hi_ = Vec3::Zero();  // of all cells
};

}  // namespace voxmesh::fit::score_detail
