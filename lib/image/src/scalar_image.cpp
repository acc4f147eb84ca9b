#include "voxmesh/image/scalar_image.h"

#include <string>
#include <utility>

namespace voxmesh::image {

ScalarImage::ScalarImage(ImageGeometry geometry, float fill)
    : geometry_(std::move(geometry)),
      values_(static_cast<std::size_t>(geometry_.num_voxels()), fill) {}

Result<ScalarImage> ScalarImage::create(ImageGeometry geometry, std::vector<float> values) {
  const std::int64_t need = geometry.num_voxels();
  if (static_cast<std::int64_t>(values.size()) != need) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "a scalar image of " + std::to_string(geometry.size()[0]) + " x " +
                             std::to_string(geometry.size()[1]) + " x " +
                             std::to_string(geometry.size()[2]) + " voxels needs " +
                             std::to_string(need) + " values, got " +
                             std::to_string(values.size()));
  }
  return ScalarImage(std::move(geometry), std::move(values));
}

}  // namespace voxmesh::image
