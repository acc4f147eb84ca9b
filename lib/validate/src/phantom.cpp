#include "voxmesh/validate/phantom.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

namespace voxmesh::validate {

Status SpherePhantomOptions::validate() const {
  if (radii.empty())
    return Status::error(ErrorCode::kInvalidArgument,
                         "phantom radii: at least one radius is needed");
  if (radii.size() > 1000)
    return Status::error(ErrorCode::kInvalidArgument, "phantom radii: at most 1000 shells");
  for (std::size_t k = 0; k < radii.size(); ++k) {
    if (!(radii[k] > 0) || !std::isfinite(radii[k]) || (k > 0 && radii[k] <= radii[k - 1])) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "phantom radii must be positive and strictly increasing");
    }
  }
  if (!(voxel_mm > 0) || !std::isfinite(voxel_mm)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "phantom voxel edge must be a positive size in mm");
  }
  if (!(extent_mm > 0) || !std::isfinite(extent_mm)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "phantom extent must be a positive size in mm");
  }
  return Status::ok();
}

Result<image::LabelImage> make_sphere_phantom(const SpherePhantomOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const double nd = std::ceil(options.extent_mm / options.voxel_mm - 1e-9);
  if (nd > 1290) {  // 1290^3 > 2^31 voxels
    std::ostringstream os;
    os << "phantom of " << nd << "^3 voxels is too large (at most 1290 per axis)";
    return Status::error(ErrorCode::kTooLarge, os.str());
  }
  const std::int64_t n = static_cast<std::int64_t>(nd);
  const double s = options.voxel_mm;
  // Voxel centres symmetric about 0: centre of voxel i at (i - (n-1)/2) * s.
  const double o = -0.5 * static_cast<double>(n - 1) * s;
  auto geometry = image::ImageGeometry::axis_aligned({n, n, n}, Eigen::Vector3d::Constant(s),
                                                     Eigen::Vector3d::Constant(o));
  if (!geometry) return geometry.status();
  image::LabelImage image(*geometry);
  const auto& radii = options.radii;
  tbb::parallel_for(std::int64_t{0}, n, [&](std::int64_t k) {
    const double z = o + k * s;
    for (std::int64_t j = 0; j < n; ++j) {
      const double y = o + j * s;
      for (std::int64_t i = 0; i < n; ++i) {
        const double x = o + i * s;
        const double r = std::sqrt(x * x + y * y + z * z);
        Label l = kBackground;
        for (std::size_t shell = 0; shell < radii.size(); ++shell) {
          if (r < radii[shell]) {
            l = static_cast<Label>(shell + 1);
            break;
          }
        }
        image.at(i, j, k) = l;
      }
    }
  });
  return image;
}

}  // namespace voxmesh::validate
