#include "voxmesh/templates/voxelise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace voxmesh::templates {

Status VoxeliseOptions::validate() const {
  if (!std::isfinite(voxel_mm) || !(voxel_mm > 0)) {
    return Status::error(ErrorCode::kInvalidArgument, "voxelise: voxel size must be > 0 mm");
  }
  if (supersample < 1 || supersample > 8) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "voxelise: supersample must be in 1..8, got " + std::to_string(supersample));
  }
  if (!std::isfinite(margin_mm) || margin_mm < 0) {
    return Status::error(ErrorCode::kInvalidArgument, "voxelise: margin must be >= 0 mm");
  }
  if (max_voxels < 1) {
    return Status::error(ErrorCode::kInvalidArgument, "voxelise: max_voxels must be >= 1");
  }
  return Status::ok();
}

namespace {

Status size_guard(const std::array<double, 3>& n, std::int64_t max_voxels) {
  const double total = n[0] * n[1] * n[2];
  if (!(total <= static_cast<double>(max_voxels))) {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "voxelise: the grid would be %.0f x %.0f x %.0f = %.3g voxels, over the limit "
                  "of %lld; use a larger voxel size",
                  n[0], n[1], n[2], total, static_cast<long long>(max_voxels));
    return Status::error(ErrorCode::kTooLarge, buf);
  }
  return Status::ok();
}

bool in_box(const Box& b, const Eigen::Vector3d& p) {
  return (p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all();
}

}  // namespace

Result<image::ImageGeometry> voxelise_grid(const std::vector<Box>& boxes,
                                           const VoxeliseOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  if (boxes.empty()) {
    return Status::error(ErrorCode::kInvalidArgument, "voxelise: no templates");
  }
  Eigen::Vector3d lo = boxes[0].lo, hi = boxes[0].hi;
  for (const Box& b : boxes) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  lo.array() -= options.margin_mm;
  hi.array() += options.margin_mm;
  const double v = options.voxel_mm;
  std::array<double, 3> nd{};
  for (int k = 0; k < 3; ++k) nd[k] = std::max(1.0, std::ceil((hi[k] - lo[k]) / v));
  VOXMESH_RETURN_IF_ERROR(size_guard(nd, options.max_voxels));
  const std::array<std::int64_t, 3> size = {static_cast<std::int64_t>(nd[0]),
                                            static_cast<std::int64_t>(nd[1]),
                                            static_cast<std::int64_t>(nd[2])};
  // Centre the grid on the box: voxel centres at origin + i v.
  Eigen::Vector3d origin;
  for (int k = 0; k < 3; ++k) {
    const double extent = nd[k] * v;
    origin[k] = 0.5 * (lo[k] + hi[k]) - 0.5 * extent + 0.5 * v;
  }
  return image::ImageGeometry::axis_aligned(size, Eigen::Vector3d::Constant(v), origin);
}

Result<VoxeliseResult> voxelise_shapes(const std::vector<LabelledShape>& shapes,
                                       const image::ImageGeometry& geometry,
                                       const VoxeliseOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  if (shapes.empty()) return Status::error(ErrorCode::kInvalidArgument, "voxelise: no templates");
  const auto& sz = geometry.size();
  VOXMESH_RETURN_IF_ERROR(size_guard(
      {static_cast<double>(sz[0]), static_cast<double>(sz[1]), static_cast<double>(sz[2])},
      options.max_voxels));
  const int k = options.supersample;
  const int ns = static_cast<int>(shapes.size());
  std::vector<Box> boxes;
  for (const auto& s : shapes) boxes.push_back(s.shape->bounds());
  // Sub-sample offsets in index units, symmetric about the centre.
  std::vector<double> offsets;
  for (int i = 0; i < k; ++i) offsets.push_back((i + 0.5) / k - 0.5);

  VoxeliseResult out;
  out.supersample = k;
  out.image = image::LabelImage(geometry);
  std::vector<Label>& labels = out.image.labels();
  // Overlaps per slice (summed in order afterwards: deterministic).
  const int pairs = ns * ns;
  // Per slice: [i * ns + j] samples in shapes i < j; [0] (i = j = 0, otherwise unused)
  // samples in two or more shapes.
  std::vector<std::vector<std::int64_t>> slice_overlaps(static_cast<std::size_t>(sz[2]));
  std::vector<Box> grown = boxes;
  const double pad = geometry.spacing().maxCoeff();
  for (Box& g : grown) {
    g.lo.array() -= pad;
    g.hi.array() += pad;
  }
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, sz[2]), [&](const auto& range) {
    std::vector<int> count(static_cast<std::size_t>(ns + 1));
    std::vector<int> hits;
    for (std::int64_t kz = range.begin(); kz != range.end(); ++kz) {
      std::vector<std::int64_t>& ov = slice_overlaps[static_cast<std::size_t>(kz)];
      ov.assign(static_cast<std::size_t>(pairs), 0);
      for (std::int64_t jy = 0; jy < sz[1]; ++jy) {
        for (std::int64_t ix = 0; ix < sz[0]; ++ix) {
          // Which shapes can touch this voxel at all (its centre's box grown by a voxel).
          const Eigen::Vector3d centre = geometry.index_to_physical(Eigen::Vector3d(
              static_cast<double>(ix), static_cast<double>(jy), static_cast<double>(kz)));
          std::fill(count.begin(), count.end(), 0);
          int centre_owner = 0;  // 0 background, 1 + shape index
          bool any = false;
          for (int s = 0; s < ns && !any; ++s) {
            any = in_box(grown[static_cast<std::size_t>(s)], centre);
          }
          if (!any) continue;  // background
          for (int a = 0; a < k; ++a) {
            for (int b = 0; b < k; ++b) {
              for (int c = 0; c < k; ++c) {
                const Eigen::Vector3d p = geometry.index_to_physical(Eigen::Vector3d(
                    static_cast<double>(ix) + offsets[c], static_cast<double>(jy) + offsets[b],
                    static_cast<double>(kz) + offsets[a]));
                hits.clear();
                for (int s = 0; s < ns; ++s) {
                  if (in_box(boxes[static_cast<std::size_t>(s)], p) &&
                      shapes[static_cast<std::size_t>(s)].shape->inside(p)) {
                    hits.push_back(s);
                  }
                }
                if (hits.empty()) {
                  ++count[0];
                } else {
                  ++count[static_cast<std::size_t>(hits[0] + 1)];
                  for (std::size_t i = 0; i < hits.size(); ++i) {
                    for (std::size_t j = i + 1; j < hits.size(); ++j) {
                      ++ov[static_cast<std::size_t>(hits[i] * ns + hits[j])];
                    }
                  }
                  if (hits.size() > 1) ++ov[0];
                }
              }
            }
          }
          int best = 0;
          if (k == 1) {
            for (int s = 0; s <= ns; ++s) {
              if (count[static_cast<std::size_t>(s)] > 0) best = s;
            }
          } else {
            for (int s = 0; s < ns; ++s) {
              if (in_box(boxes[static_cast<std::size_t>(s)], centre) &&
                  shapes[static_cast<std::size_t>(s)].shape->inside(centre)) {
                centre_owner = s + 1;
                break;
              }
            }
            int best_count = -1;
            for (int s = 0; s <= ns; ++s) {
              const int cnt = count[static_cast<std::size_t>(s)];
              if (cnt > best_count || (cnt == best_count && s == centre_owner)) {
                best = s;
                best_count = cnt;
              }
            }
          }
          if (best > 0) {
            labels[static_cast<std::size_t>(out.image.flat_index(ix, jy, kz))] =
                shapes[static_cast<std::size_t>(best - 1)].label;
          }
        }
      }
    }
  });
  for (const auto& s : shapes) out.voxel_counts[s.label] += 0;
  for (Label l : labels) {
    if (l != kBackground) ++out.voxel_counts[l];
  }
  // Samples in two or more shapes: count each overlapping sample once, and per pair.
  for (const auto& ov : slice_overlaps) {
    out.overlap_samples += ov[0];
    for (int i = 0; i < ns; ++i) {
      for (int j = i + 1; j < ns; ++j) {
        const std::int64_t c = ov[static_cast<std::size_t>(i * ns + j)];
        if (c == 0) continue;
        Label a = shapes[static_cast<std::size_t>(i)].label;
        Label b = shapes[static_cast<std::size_t>(j)].label;
        if (a > b) std::swap(a, b);
        out.overlap_pairs[{a, b}] += c;
      }
    }
  }
  return out;
}

}  // namespace voxmesh::templates

namespace voxmesh::templates {

namespace {

struct OwnedShapes {
  std::vector<std::unique_ptr<Shape>> owned;
  std::vector<LabelledShape> shapes;
  std::vector<Box> boxes;
};

OwnedShapes shapes_of(const std::vector<Template>& templates) {
  OwnedShapes o;
  for (const Template& t : templates) {
    o.owned.push_back(make_shape(t));
    o.shapes.push_back({o.owned.back().get(), t.label});
    o.boxes.push_back(o.owned.back()->bounds());
  }
  return o;
}

}  // namespace

Result<VoxeliseResult> voxelise(const std::vector<Template>& templates,
                                const VoxeliseOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const OwnedShapes o = shapes_of(templates);
  auto grid = voxelise_grid(o.boxes, options);
  if (!grid) return grid.status();
  return voxelise_shapes(o.shapes, *grid, options);
}

Result<VoxeliseResult> voxelise(const std::vector<Template>& templates,
                                const image::ImageGeometry& geometry,
                                const VoxeliseOptions& options) {
  const OwnedShapes o = shapes_of(templates);
  return voxelise_shapes(o.shapes, geometry, options);
}

}  // namespace voxmesh::templates
