#include "voxmesh/image/label_image.h"

#include <array>

namespace voxmesh::image {

LabelImage::LabelImage(ImageGeometry geometry)
    : geometry_(std::move(geometry)),
      labels_(static_cast<std::size_t>(geometry_.num_voxels()), kBackground) {}

LabelImage::LabelImage(ImageGeometry geometry, std::vector<Label> labels)
    : geometry_(std::move(geometry)), labels_(std::move(labels)) {
  labels_.resize(static_cast<std::size_t>(geometry_.num_voxels()), kBackground);
}

std::map<Label, std::int64_t> label_counts(const LabelImage& image) {
  // A dense histogram is faster than a map per voxel.
  std::vector<std::int64_t> histogram(static_cast<std::size_t>(kMaxLabel) + 1, 0);
  for (Label l : image.labels()) ++histogram[l];
  std::map<Label, std::int64_t> counts;
  for (std::size_t l = 0; l < histogram.size(); ++l) {
    if (histogram[l] > 0) counts[static_cast<Label>(l)] = histogram[l];
  }
  return counts;
}

}  // namespace voxmesh::image
