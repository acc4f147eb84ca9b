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

// One "voxmesh: warning: ..." line on stderr for each label the selection names that
// `image` (before the selection) does not hold: a --labels or --drop entry, a --merge
// source; and for a merge whose target an earlier merge already moved away (merges apply
// in order, so its voxels stop there). Returns the number of warnings.
int warn_about_label_selection(const image::LabelSelection& selection,
                               const image::LabelImage& image);

}  // namespace voxmesh::cli
