#include "voxmesh/templates/measure.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace voxmesh::templates {

// Surface area from the rays (the "three-axis" formula). A ray grid of spacing h along
// axis k puts one ray per h^2 of the plane normal to k; a surface element dA with unit
// normal n projects onto that plane with area |n_k| dA, so it is crossed by |n_k| dA / h^2
// rays of axis k on average. Over the three axes the element is crossed
// (|n_x| + |n_y| + |n_z|) dA / h^2 times; weighting every crossing by
// h^2 / (|n_x| + |n_y| + |n_z|) (n at that crossing) therefore sums to the integral of dA,
// the area. The weight is bounded (the denominator is >= 1 for a unit n), so grazing rays
// cannot blow it up, unlike the single-axis h^2 / |n_k|.

Status MeasureOptions::validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (!positive(grid_step_mm)) {
    return Status::error(ErrorCode::kInvalidArgument, "measure: grid step must be > 0 mm");
  }
  if (!std::isfinite(march_step_mm) || march_step_mm < 0) {
    return Status::error(ErrorCode::kInvalidArgument, "measure: march step must be >= 0 mm");
  }
  if (!positive(tolerance_mm) || !positive(normal_step_mm)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "measure: tolerance and normal step must be > 0 mm");
  }
  return Status::ok();
}

namespace {

struct RowResult {
  double chord = 0;  // sum of chord lengths
  double area = 0;   // sum of area weights / h^2
  std::int64_t crossings = 0;
  bool started_inside = false;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
};

Eigen::Vector3d unit_normal(const Shape& shape, const Eigen::Vector3d& p, double e) {
  Eigen::Vector3d g;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d a = p, b = p;
    a[k] += e;
    b[k] -= e;
    g[k] = shape.level(a) - shape.level(b);
  }
  const double n = g.norm();
  if (!(n > 0) || !std::isfinite(n)) return Eigen::Vector3d::UnitX();
  return g / n;
}

}  // namespace

Result<ShapeMeasures> measure_shape(const Shape& shape, const MeasureOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const double h = options.grid_step_mm;
  const double step = options.march_step_mm > 0 ? options.march_step_mm : h;
  // The rays run along the axes of a fixed oblique frame Q rather than the world axes: a
  // midpoint rule over the ray grid is biased by O(h) at a flat face parallel to the rays
  // (the bias depends on where the face falls between two grid lines: +0.6 % for a
  // meniscus with an axis-aligned frame at h = 0.1 mm), and template faces are often
  // parallel to world axes (axis-aligned frames) but not to Q. q = Q^T x: ray coordinates.
  const Eigen::Matrix3d qf =
      Eigen::AngleAxisd(0.6154797087, Eigen::Vector3d(1, -1, 0).normalized()).toRotationMatrix() *
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Box box = shape.bounds();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d x((corner & 1) ? box.hi.x() : box.lo.x(),
                            (corner & 2) ? box.hi.y() : box.lo.y(),
                            (corner & 4) ? box.hi.z() : box.lo.z());
    const Eigen::Vector3d q = qf.transpose() * x;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  // Pad so that rays start and end outside, and the grid covers the solid.
  lo.array() -= h;
  hi.array() += h;
  const Eigen::Vector3d wlo = box.lo.array() - h;
  const Eigen::Vector3d whi = box.hi.array() + h;
  std::array<std::int64_t, 3> n{};
  for (int k = 0; k < 3; ++k) {
    const double cells = std::ceil((hi[k] - lo[k]) / h);
    if (!(cells < 2e9)) {
      return Status::error(ErrorCode::kTooLarge, "measure: the ray grid would have " +
                                                     std::to_string(cells) + " rays along axis " +
                                                     std::to_string(k));
    }
    n[k] = std::max<std::int64_t>(1, static_cast<std::int64_t>(cells));
  }
  ShapeMeasures out;
  out.grid_step_mm = h;
  Eigen::Vector3d blo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d bhi = Eigen::Vector3d::Constant(-1e300);
  double area = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    const double ds = step;
    // One row per grid line of axis c; rows summed in order afterwards (deterministic).
    std::vector<RowResult> rows(static_cast<std::size_t>(n[c]));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n[c]), [&](const auto& range) {
      for (std::int64_t jc = range.begin(); jc != range.end(); ++jc) {
        RowResult& row = rows[static_cast<std::size_t>(jc)];
        for (std::int64_t jb = 0; jb < n[b]; ++jb) {
          Eigen::Vector3d p;
          p[b] = lo[b] + (static_cast<double>(jb) + 0.5) * h;
          p[c] = lo[c] + (static_cast<double>(jc) + 0.5) * h;
          // Clip the ray to the world box (padded): outside it nothing is inside.
          p[axis] = 0;
          const Eigen::Vector3d base = qf * p;
          const Eigen::Vector3d dir = qf.col(axis);
          double s0 = lo[axis], s1 = hi[axis];
          for (int k = 0; k < 3 && s0 < s1; ++k) {
            if (std::fabs(dir[k]) < 1e-300) {
              if (base[k] < wlo[k] || base[k] > whi[k]) s1 = s0;
              continue;
            }
            double ta = (wlo[k] - base[k]) / dir[k], tb = (whi[k] - base[k]) / dir[k];
            if (ta > tb) std::swap(ta, tb);
            s0 = std::max(s0, ta);
            s1 = std::min(s1, tb);
          }
          if (!(s0 < s1)) continue;
          p[axis] = s0;
          bool in = shape.inside(qf * p);
          if (in) row.started_inside = true;
          double enter = s0;
          double pos = s0;
          // A lower bound of |level| at pos (level is taken as 1.5-Lipschitz): level is
          // evaluated only where it may decide the step.
          double bound = 0;
          while (pos < s1) {
            // Steps of half the level (a lower bound of the distance to the boundary for
            // the templates' level functions), between step / 16 and step: a piece of the
            // solid is missed only when thinner than step / 16 along the ray. A fixed step
            // misses the short chords near every edge: -0.7 % of the area of a meniscus.
            Eigen::Vector3d q = p;
            double adv = ds;
            if (bound < 2 * ds) {
              q[axis] = pos;
              bound = std::fabs(shape.level(qf * q));
              adv = std::clamp(0.5 * bound, ds / 16.0, ds);
            }
            bound -= 1.5 * adv;
            const double next = std::min(pos + adv, s1);
            q[axis] = next;
            const bool in_q = shape.inside(qf * q);
            const double prev = pos;
            pos = next;
            if (in_q == in) continue;
            // Bisect [a, b] with inside(a) == in, inside(b) == in_q.
            double a = prev, bb = next;
            Eigen::Vector3d m = q;
            while (bb - a > options.tolerance_mm) {
              m[axis] = 0.5 * (a + bb);
              if (shape.inside(qf * m) == in) {
                a = m[axis];
              } else {
                bb = m[axis];
              }
            }
            m[axis] = 0.5 * (a + bb);
            const Eigen::Vector3d mw = qf * m;
            const Eigen::Vector3d nrm = unit_normal(shape, mw, options.normal_step_mm);
            row.area += 1.0 / (qf.transpose() * nrm).cwiseAbs().sum();
            ++row.crossings;
            row.lo = row.lo.cwiseMin(mw);
            row.hi = row.hi.cwiseMax(mw);
            if (in_q) {
              enter = m[axis];
            } else {
              row.chord += m[axis] - enter;
            }
            in = in_q;
          }
          if (in) row.started_inside = true;  // ends inside: the box did not contain it
        }
      }
    });
    double chord = 0;
    for (const RowResult& row : rows) {
      if (row.started_inside) {
        return Status::error(ErrorCode::kInvalidGeometry,
                             "measure: the shape's bounds() do not contain the solid (a ray "
                             "starts or ends inside)");
      }
      chord += row.chord;
      area += row.area * h * h;
      out.crossings += row.crossings;
      blo = blo.cwiseMin(row.lo);
      bhi = bhi.cwiseMax(row.hi);
    }
    out.axis_volume[axis] = chord * h * h;
    out.rays += n[b] * n[c];
  }
  out.volume_mm3 = (out.axis_volume[0] + out.axis_volume[1] + out.axis_volume[2]) / 3.0;
  out.area_mm2 = area;
  if (out.crossings == 0) {
    out.bounding_box = Box{};
  } else {
    out.bounding_box.lo = blo;
    out.bounding_box.hi = bhi;
  }
  return out;
}

}  // namespace voxmesh::templates
