#include "voxmesh/image/label_ops.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <string>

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
  // A cycle (1:2 with 2:1, or 1:2, 2:3, 3:1) contradicts itself: which label survives
  // would depend only on the order of the pairs, so it is refused rather than guessed.
  // Merging a label into itself is a no-op, not a cycle.
  for (std::size_t start = 0; start < merge.size(); ++start) {
    const Label origin = merge[start].first;
    std::string path = std::to_string(origin);
    Label at = origin;
    std::vector<bool> seen(merge.size(), false);
    for (bool moved = true; moved;) {
      moved = false;
      for (std::size_t i = 0; i < merge.size(); ++i) {
        if (seen[i] || merge[i].first != at || merge[i].first == merge[i].second) continue;
        seen[i] = true;
        at = merge[i].second;
        path += ":" + std::to_string(at);
        if (at == origin) {
          return Status::error(ErrorCode::kInvalidArgument,
                               "label merges form a cycle (" + path +
                                   "): which label would be left depends only on their order");
        }
        moved = true;
        break;
      }
    }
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
