#include "voxmesh/optimize/label_surfaces.h"

#include <itkAntiAliasBinaryImageFilter.h>
#include <itkSmoothingRecursiveGaussianImageFilter.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <new>
#include <string>
#include <utility>

#include "voxmesh/image/trilinear.h"
#include "voxmesh/itk/bridge.h"
#include "voxmesh/itk/distance_map.h"
#include "voxmesh/itk/exception.h"

namespace voxmesh::optimize {

namespace {

using Box = std::array<std::array<std::int64_t, 2>, 3>;  // per axis [lo, hi], inclusive

struct LabelBoxes {
  std::map<Label, Box> box;  // labels present (0: outside the mesh)
};

// One pass over the image: the index box of every label of `wanted`; label 0 collects the
// voxels holding none of `mesh_labels`.
LabelBoxes find_boxes(const image::LabelImage& image, const std::vector<Label>& mesh_labels,
                      const std::vector<Label>& wanted) {
  std::vector<std::int32_t> slot(65536, -1);  // image label -> index into `wanted`
  std::vector<bool> in_mesh(65536, false);
  for (const Label l : mesh_labels) in_mesh[l] = true;
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    if (wanted[w] != 0) slot[wanted[w]] = static_cast<std::int32_t>(w);
  }
  std::int32_t outside = -1;
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    if (wanted[w] == 0) outside = static_cast<std::int32_t>(w);
  }
  std::vector<Box> boxes(wanted.size());
  std::vector<bool> seen(wanted.size(), false);
  const auto& n = image.size();
  const auto& labels = image.labels();
  std::int64_t flat = 0;
  for (std::int64_t k = 0; k < n[2]; ++k) {
    for (std::int64_t j = 0; j < n[1]; ++j) {
      for (std::int64_t i = 0; i < n[0]; ++i, ++flat) {
        const Label l = labels[flat];
        const std::int32_t targets[2] = {slot[l], in_mesh[l] ? -1 : outside};
        for (const std::int32_t w : targets) {
          if (w < 0) continue;
          const std::int64_t ijk[3] = {i, j, k};
          if (!seen[w]) {
            seen[w] = true;
            for (int a = 0; a < 3; ++a) boxes[w][a] = {ijk[a], ijk[a]};
          } else {
            for (int a = 0; a < 3; ++a) {
              boxes[w][a][0] = std::min(boxes[w][a][0], ijk[a]);
              boxes[w][a][1] = std::max(boxes[w][a][1], ijk[a]);
            }
          }
        }
      }
    }
  }
  LabelBoxes out;
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    if (seen[w]) out.box[wanted[w]] = boxes[w];
  }
  return out;
}

Status itk_failure(const std::string& what, const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory for " + what);
  }
  if (const auto* itk_error = dynamic_cast<const itk::ExceptionObject*>(&e)) {
    return Status::error(ErrorCode::kInternal,
                         what + " failed: " + itk_bridge::exception_reason(*itk_error));
  }
  return Status::error(ErrorCode::kInternal, what + " failed: " + e.what());
}

// ITK's anti-aliased level set of the non-zero voxels of `mask` (positive inside, in
// voxels, meaningful within its narrow band), negated and scaled to mm, replacing the
// Maurer distance `distance` (mm, negative inside) within the band.
Status anti_alias_into(const image::LabelImage& mask, std::vector<float>* distance) {
  auto input = itk_bridge::to_itk(mask);
  if (!input) return input.status();
  using Filter =
      itk::AntiAliasBinaryImageFilter<itk_bridge::ItkLabelImage, itk_bridge::ItkScalarImage>;
  auto filter = Filter::New();
  filter->SetInput(input.value());
  filter->SetMaximumRMSError(0.01);
  filter->SetNumberOfIterations(50);
  filter->SetNumberOfWorkUnits(1);
  try {
    filter->Update();
  } catch (const std::exception& e) {
    return itk_failure("an anti-aliased level set", e);
  }
  auto level = itk_bridge::from_itk(*filter->GetOutput());
  if (!level) return level.status();
  const auto& sp = mask.geometry().spacing();
  const double h = std::min({sp[0], sp[1], sp[2]});
  const auto& v = level->values();
  // The band: the active layer and the next layer on each side (|level| < 1.5 voxels).
  for (std::size_t q = 0; q < v.size(); ++q) {
    if (std::abs(v[q]) < 1.5f) (*distance)[q] = static_cast<float>(-v[q] * h);
  }
  return Status::ok();
}

// The surface function of the voxels of `mask` by `method` (mm, negative inside).
Result<std::vector<float>> label_function(const image::LabelImage& mask,
                                          LabelSurfaceMethod method) {
  auto d = itk_bridge::face_signed_distance(mask);
  if (!d) return d.status();
  if (method == LabelSurfaceMethod::kAntiAlias) {
    VOXMESH_RETURN_IF_ERROR(anti_alias_into(mask, &d.value()));
  }
  return d;
}

// Gaussian smoothing of `values` on `geometry` with sigma = voxels x spacing per axis.
Status smooth(const image::ImageGeometry& geometry, double voxels, std::vector<float>* values) {
  if (voxels <= 0) return Status::ok();
  auto field = image::ScalarImage::create(geometry, std::move(*values));
  if (!field) return field.status();
  auto input = itk_bridge::to_itk(field.value());
  if (!input) return input.status();
  using Filter = itk::SmoothingRecursiveGaussianImageFilter<itk_bridge::ItkScalarImage,
                                                            itk_bridge::ItkScalarImage>;
  auto filter = Filter::New();
  filter->SetInput(input.value());
  Filter::SigmaArrayType sigma;
  for (int a = 0; a < 3; ++a) sigma[a] = voxels * geometry.spacing()[a];
  filter->SetSigmaArray(sigma);
  filter->SetNumberOfWorkUnits(1);
  try {
    filter->Update();
  } catch (const std::exception& e) {
    return itk_failure("the smoothing of a distance map", e);
  }
  auto out = itk_bridge::from_itk(*filter->GetOutput());
  if (!out) return out.status();
  *values = out->values();
  return Status::ok();
}

// A crop of the image's grid: index box [lo, lo + size) (may leave the image).
struct Crop {
  std::array<std::int64_t, 3> lo{}, size{};
};

Crop grow(const Box& box, const image::ImageGeometry& geometry, double margin_mm,
          double smoothing_voxels) {
  Crop c;
  for (int a = 0; a < 3; ++a) {
    // The margin, one voxel so the contour is inside, and 3 sigma for the smoothing.
    const auto pad = static_cast<std::int64_t>(std::ceil(margin_mm / geometry.spacing()[a])) + 1 +
                     static_cast<std::int64_t>(std::ceil(3 * smoothing_voxels));
    c.lo[a] = box[a][0] - pad;
    c.size[a] = box[a][1] - box[a][0] + 1 + 2 * pad;
  }
  return c;
}

// A field stored in bricks of 8^3 samples: bricks within `band` (mm) of the zero set
// keep their samples, the others one constant (their mean; they hold no zero, so one
// sign). Trilinear interpolation between the samples as image::TrilinearField (same
// clamping outside the grid), the gradient exact per cell (through image::Dual3). What
// stays of a pair is then proportional to its surface's area, not its box's volume.
class BandField final : public SurfaceField {
 public:
  static constexpr std::int64_t kBrick = 8;

  BandField(const image::ImageGeometry& geometry, const std::vector<float>& values, double band,
            std::string description)
      : geometry_(geometry),
        physical_to_index_(geometry.index_to_physical_matrix().inverse()),
        description_(std::move(description)) {
    const auto& n = geometry.size();
    for (int a = 0; a < 3; ++a) bricks_[a] = (n[a] + kBrick - 1) / kBrick;
    constant_.assign(static_cast<std::size_t>(bricks_[0] * bricks_[1] * bricks_[2]), 0.0f);
    dense_.assign(constant_.size(), -1);
    for (std::int64_t bk = 0; bk < bricks_[2]; ++bk) {
      for (std::int64_t bj = 0; bj < bricks_[1]; ++bj) {
        for (std::int64_t bi = 0; bi < bricks_[0]; ++bi) {
          const std::int64_t b = bi + bricks_[0] * (bj + bricks_[1] * bk);
          double sum = 0, min_abs = std::numeric_limits<double>::infinity();
          std::int64_t count = 0;
          for_each_voxel(bi, bj, bk, [&](std::int64_t flat, int) {
            sum += values[flat];
            min_abs = std::min(min_abs, std::abs(static_cast<double>(values[flat])));
            ++count;
          });
          if (min_abs <= band) {
            dense_[b] = static_cast<std::int64_t>(samples_.size());
            samples_.resize(samples_.size() + kBrick * kBrick * kBrick, 0.0f);
            for_each_voxel(bi, bj, bk, [&](std::int64_t flat, int local) {
              samples_[dense_[b] + local] = values[flat];
            });
          } else {
            constant_[b] = static_cast<float>(sum / static_cast<double>(count));
          }
        }
      }
    }
    samples_.shrink_to_fit();
  }

  double value(const double* x, double* gradient) const override {
    if (gradient == nullptr) return interpolate<double>(x);
    const image::Dual3 d[3] = {image::Dual3(x[0], 0), image::Dual3(x[1], 1), image::Dual3(x[2], 2)};
    const image::Dual3 v = interpolate<image::Dual3>(d);
    for (int a = 0; a < 3; ++a) gradient[a] = v.v[a];
    return v.a;
  }
  std::string description() const override { return description_; }
  std::size_t stored_samples() const { return samples_.size(); }

 private:
  template <typename F>
  void for_each_voxel(std::int64_t bi, std::int64_t bj, std::int64_t bk, F f) const {
    const auto& n = geometry_.size();
    for (std::int64_t k = bk * kBrick; k < std::min(n[2], (bk + 1) * kBrick); ++k) {
      for (std::int64_t j = bj * kBrick; j < std::min(n[1], (bj + 1) * kBrick); ++j) {
        for (std::int64_t i = bi * kBrick; i < std::min(n[0], (bi + 1) * kBrick); ++i) {
          const int local = static_cast<int>(
              (i - bi * kBrick) + kBrick * ((j - bj * kBrick) + kBrick * (k - bk * kBrick)));
          f(i + n[0] * (j + n[1] * k), local);
        }
      }
    }
  }

  double sample(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::int64_t b = i / kBrick + bricks_[0] * (j / kBrick + bricks_[1] * (k / kBrick));
    if (dense_[b] < 0) return constant_[b];
    const std::int64_t local = i % kBrick + kBrick * (j % kBrick + kBrick * (k % kBrick));
    return samples_[dense_[b] + local];
  }

  // image::TrilinearField::operator() on the bricks.
  template <typename T>
  T interpolate(const T* world) const {
    const Eigen::Vector3d& origin = geometry_.origin();
    const auto& n = geometry_.size();
    T c[3];
    std::int64_t cell[3];
    T f[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = T(physical_to_index_(a, 0)) * (world[0] - T(origin[0])) +
             T(physical_to_index_(a, 1)) * (world[1] - T(origin[1])) +
             T(physical_to_index_(a, 2)) * (world[2] - T(origin[2]));
      const double hi = static_cast<double>(n[a] - 1);
      if (image::scalar_part(c[a]) <= 0.0) {
        c[a] = T(0.0);
      } else if (image::scalar_part(c[a]) >= hi) {
        c[a] = T(hi);
      }
      cell[a] =
          std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(image::scalar_part(c[a]))),
                                 std::max<std::int64_t>(n[a] - 2, 0));
      f[a] = c[a] - T(static_cast<double>(cell[a]));
    }
    const auto at = [&](int di, int dj, int dk) {
      return sample(std::min<std::int64_t>(cell[0] + di, n[0] - 1),
                    std::min<std::int64_t>(cell[1] + dj, n[1] - 1),
                    std::min<std::int64_t>(cell[2] + dk, n[2] - 1));
    };
    return image::trilinear_blend(f, at);
  }

  image::ImageGeometry geometry_;
  Eigen::Matrix3d physical_to_index_;
  std::array<std::int64_t, 3> bricks_{};
  std::vector<float> constant_;      // per brick: its value when not dense
  std::vector<std::int64_t> dense_;  // per brick: offset into samples_, -1 when constant
  std::vector<float> samples_;
  std::string description_;
};

// The field of the voxels `inside` against the voxels `outside` (predicates on an image
// label, or on "beyond the image" as label 0 of the outside) on `crop`:
// (f_in - f_out) / 2, smoothed.
template <typename In, typename Out>
Result<std::shared_ptr<const SurfaceField>> pair_field(const image::LabelImage& image,
                                                       const Crop& crop, In inside, Out outside,
                                                       const LabelSurfaceOptions& options,
                                                       const std::string& description) {
  const auto& geometry = image.geometry();
  const double count = static_cast<double>(crop.size[0]) * static_cast<double>(crop.size[1]) *
                       static_cast<double>(crop.size[2]);
  if (count > 2147483647.0) {
    return Status::error(ErrorCode::kTooLarge, "surface field grid too large for " + description);
  }
  const Eigen::Vector3d origin = geometry.index_to_physical(
      Eigen::Vector3d(static_cast<double>(crop.lo[0]), static_cast<double>(crop.lo[1]),
                      static_cast<double>(crop.lo[2])));
  auto crop_geometry =
      image::ImageGeometry::create(crop.size, geometry.spacing(), origin, geometry.direction());
  if (!crop_geometry) return crop_geometry.status();
  std::vector<float> phi;
  try {
    image::LabelImage mask_in(crop_geometry.value()), mask_out(crop_geometry.value());
    const auto& n = image.size();
    std::int64_t flat = 0;
    for (std::int64_t k = 0; k < crop.size[2]; ++k) {
      for (std::int64_t j = 0; j < crop.size[1]; ++j) {
        for (std::int64_t i = 0; i < crop.size[0]; ++i, ++flat) {
          const std::int64_t si = crop.lo[0] + i, sj = crop.lo[1] + j, sk = crop.lo[2] + k;
          const bool in_image =
              si >= 0 && sj >= 0 && sk >= 0 && si < n[0] && sj < n[1] && sk < n[2];
          // Beyond the image: outside the mesh (label 0 of a pair).
          const Label l = in_image ? image.at(si, sj, sk) : Label{0};
          mask_in.labels()[flat] = inside(l, in_image) ? 1 : 0;
          mask_out.labels()[flat] = outside(l, in_image) ? 1 : 0;
        }
      }
    }
    auto f_in = label_function(mask_in, options.method);
    if (!f_in) return f_in.status();
    mask_in = image::LabelImage();
    auto f_out = label_function(mask_out, options.method);
    if (!f_out) return f_out.status();
    phi = std::move(f_in).value();
    for (std::size_t q = 0; q < phi.size(); ++q) phi[q] = 0.5f * (phi[q] - (*f_out)[q]);
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory for " + description);
  }
  VOXMESH_RETURN_IF_ERROR(smooth(crop_geometry.value(), options.smoothing_voxels, &phi));
  // Exact within the margin of the surface (and a voxel's diagonal, so that every cell
  // there interpolates stored samples), brick means beyond.
  const auto& sp = geometry.spacing();
  const double band = options.margin_mm + std::sqrt(sp.squaredNorm());
  try {
    return std::shared_ptr<const SurfaceField>(
        std::make_shared<const BandField>(crop_geometry.value(), phi, band, description));
  } catch (const std::bad_alloc&) {
    return Status::error(ErrorCode::kTooLarge, "not enough memory for " + description);
  }
}

}  // namespace

Status LabelSurfaceOptions::validate() const {
  if (!std::isfinite(smoothing_voxels) || smoothing_voxels < 0 || smoothing_voxels > 10) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "surface smoothing must be in [0, 10] voxels, got " + std::to_string(smoothing_voxels));
  }
  if (!std::isfinite(margin_mm) || margin_mm < 0 || margin_mm > 100) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "surface field margin must be in [0, 100] mm, got " + std::to_string(margin_mm));
  }
  if (method != LabelSurfaceMethod::kDistance && method != LabelSurfaceMethod::kAntiAlias) {
    return Status::error(ErrorCode::kInvalidArgument, "unknown label surface method");
  }
  return Status::ok();
}

Result<std::vector<std::shared_ptr<const SurfaceField>>> label_pair_fields(
    const image::LabelImage& image, const std::vector<Label>& mesh_labels,
    const std::vector<LabelPair>& pairs, const LabelSurfaceOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  std::vector<Label> wanted;
  for (const LabelPair& p : pairs) {
    if (p[0] >= p[1]) {
      return Status::error(
          ErrorCode::kInvalidArgument,
          "label pair " + std::to_string(p[0]) + "|" + std::to_string(p[1]) + " is not ascending");
    }
    wanted.push_back(p[0]);
    wanted.push_back(p[1]);
  }
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  const LabelBoxes boxes = find_boxes(image, mesh_labels, wanted);
  for (const Label l : wanted) {
    if (boxes.box.count(l) == 0) {
      return Status::error(ErrorCode::kEmptyLabels,
                           l == 0 ? std::string("no voxel lies outside the mesh labels")
                                  : "label " + std::to_string(l) + " is not in the image");
    }
  }
  std::vector<bool> in_mesh(65536, false);
  for (const Label l : mesh_labels) in_mesh[l] = true;
  std::vector<std::shared_ptr<const SurfaceField>> fields;
  for (const LabelPair& p : pairs) {
    const auto& geometry = image.geometry();
    // Where a and b can meet: the intersection of their grown boxes (nonempty for a
    // pair that touches; otherwise the box of b).
    const Crop ca = grow(boxes.box.at(p[0]), geometry, options.margin_mm, options.smoothing_voxels);
    const Crop cb = grow(boxes.box.at(p[1]), geometry, options.margin_mm, options.smoothing_voxels);
    Crop crop = cb;
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t lo = std::max(ca.lo[a], cb.lo[a]);
      const std::int64_t hi = std::min(ca.lo[a] + ca.size[a], cb.lo[a] + cb.size[a]);
      if (hi <= lo) empty = true;
      crop.lo[a] = lo;
      crop.size[a] = hi - lo;
    }
    if (empty) crop = cb;
    const Label a = p[0], b = p[1];
    const auto is_label = [&in_mesh](Label want) {
      return [&in_mesh, want](Label l, bool in_image) {
        if (want == 0) return !in_image || !in_mesh[l];
        return in_image && l == want;
      };
    };
    auto field = pair_field(image, crop, is_label(a), is_label(b), options,
                            "labels " + std::to_string(a) + "|" + std::to_string(b));
    if (!field) return field.status();
    // pair_field gives (f_a - f_b) / 2: negative on a's side, as phi_ab is defined.
    fields.push_back(std::move(field).value());
  }
  return fields;
}

Result<std::shared_ptr<const SurfaceField>> label_boundary_field(
    const image::LabelImage& image, Label label, const LabelSurfaceOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const LabelBoxes boxes = find_boxes(image, {label}, {label});
  if (boxes.box.count(label) == 0) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "label " + std::to_string(label) + " is not in the image");
  }
  const Crop crop =
      grow(boxes.box.at(label), image.geometry(), options.margin_mm, options.smoothing_voxels);
  // (f_label - f_rest) / 2 is d_label itself: the face-centred distance is antisymmetric.
  return pair_field(
      image, crop, [label](Label l, bool in_image) { return in_image && l == label; },
      [label](Label l, bool in_image) { return !in_image || l != label; }, options,
      "label " + std::to_string(label));
}

}  // namespace voxmesh::optimize
