#include "voxmesh/image/label_ops.h"

#include <algorithm>
#include <array>
#include <numeric>

namespace voxmesh::image {

Status LabelSelection::validate() const {
  for (Label k : keep) {
    if (k == kBackground)
      return Status::error(ErrorCode::kInvalidArgument,
                           "the label selection cannot keep background label 0");
    if (std::find(drop.begin(), drop.end(), k) != drop.end()) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "label " + std::to_string(k) + " is both kept and dropped");
    }
  }
  for (auto [from, to] : merge) {
    if (from == kBackground) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "cannot merge background label 0 into a tissue");
    }
    (void)to;
  }
  return Status::ok();
}

Status apply_label_selection(const LabelSelection& selection, LabelImage& image) {
  VOXMESH_RETURN_IF_ERROR(selection.validate());
  // Build one lookup table so the image is traversed once.
  std::vector<Label> table(static_cast<std::size_t>(kMaxLabel) + 1);
  std::iota(table.begin(), table.end(), Label{0});
  for (auto [from, to] : selection.merge) {
    for (auto& t : table) {
      if (t == from) t = to;
    }
  }
  if (!selection.keep.empty()) {
    std::vector<bool> kept(table.size(), false);
    for (Label k : selection.keep) kept[k] = true;
    for (auto& t : table) {
      if (!kept[t]) t = kBackground;
    }
  }
  for (Label d : selection.drop) {
    for (auto& t : table) {
      if (t == d) t = kBackground;
    }
  }
  bool any = false;
  for (auto& l : image.labels()) {
    l = table[l];
    any |= (l != kBackground);
  }
  if (!any) {
    return Status::error(ErrorCode::kEmptyLabels,
                         "no non-background voxel left after label selection");
  }
  return Status::ok();
}

}  // namespace voxmesh::image
