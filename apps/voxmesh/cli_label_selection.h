// --labels / --drop / --merge: one parser for every subcommand that selects labels of an
// image (`mesh` before meshing, `check --image` before comparing), and the warnings a
// selection earns against the image it is applied to.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/image/label_ops.h"

namespace voxmesh::cli {

// The options as typed, before validation.
struct LabelSelectionArgs {
  std::vector<int> keep;           // --labels L,L,...
  std::vector<int> drop;           // --drop L,L,...
  std::vector<std::string> merge;  // --merge FROM:TO,... (repeatable)
};

// Registers the three options on `app`; `what` ends the help texts ("mesh", "compare").
void add_label_selection_options(CLI::App* app, LabelSelectionArgs& args, const std::string& what);

// The validated selection; kInvalidArgument naming the flag (--labels, --drop, --merge)
// for a label outside 0..65535, a malformed FROM:TO, keeping background, a label both
// kept and dropped, or merges forming a cycle.
Result<image::LabelSelection> parse_label_selection(const LabelSelectionArgs& args);

// What a selection earns against `image` (before the selection), one line each without
// a prefix: a label of --labels or --drop, or a --merge source, that the image does not
// hold; a merge whose target an earlier merge already moved away (merges apply in order,
// so its voxels stop there).
std::vector<std::string> label_selection_warnings(const image::LabelSelection& selection,
                                                  const image::LabelImage& image);

// Applies `selection` to `image` and prints its warnings ("voxmesh: warning: ...") on
// stderr. When nothing is left (kEmptyLabels) nothing is printed: the error names the
// absent labels instead, so that the failure stays one line.
Status apply_label_selection_with_warnings(const image::LabelSelection& selection,
                                           image::LabelImage& image);

}  // namespace voxmesh::cli
