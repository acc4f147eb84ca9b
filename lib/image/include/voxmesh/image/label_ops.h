// Label selection before meshing: keep a set, drop a set, merge label pairs.
#pragma once

#include <utility>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::image {

struct LabelSelection {
  std::vector<std::pair<Label, Label>> merge;  // (from, to): applied first, in order
  std::vector<Label> keep;                     // if non-empty, every other label -> background
  std::vector<Label> drop;                     // these labels -> background

  // kInvalidArgument for merging into/out of background ambiguities, a label in both
  // keep and drop, or merges that form a cycle (1->2 with 2->1, or a longer chain back
  // to its start).
  Status validate() const;
};

// Applies the selection in place. kEmptyLabels when no non-background voxel is left.
Status apply_label_selection(const LabelSelection& selection, LabelImage& image);

}  // namespace voxmesh::image
