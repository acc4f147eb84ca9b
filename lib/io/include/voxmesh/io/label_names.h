// Tissue names for labels (mesh::LabelNames), from the command line or a label table:
//   list    "1=scalp,2=skull,3=csf"                      label=name, comma separated
//   ITK-SNAP label description file (.txt, as ITK-SNAP saves it):
//           # comment lines
//           IDX  R G B  A  VIS MSH  "LABEL"               e.g.  1 255 0 0 1 1 1 "scalp"
//   JSON    {"1": "scalp", "2": "skull"}                  an object of label -> name
// Label 0 (background, ITK-SNAP's "Clear Label") is ignored in files and refused in lists.
// Names must satisfy mesh::validate_label_name (1-64 printable characters, no '"').
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/sets.h"

namespace voxmesh::io {

// kInvalidArgument naming the bad entry (not label=name, label outside 1..65535, a label
// twice, a bad name).
Result<mesh::LabelNames> parse_label_name_list(const std::string& list);

// The file's format by content: JSON when its first non-blank character is '{', else
// ITK-SNAP. kFileNotFound, kCorruptFile naming the line (or the JSON error), the entry
// errors above as kCorruptFile.
Result<mesh::LabelNames> read_label_names(const std::string& path);

// `--names VALUE`: a file when one exists at VALUE, else a list when VALUE holds '=',
// else kFileNotFound.
Result<mesh::LabelNames> label_names_from_argument(const std::string& value);

}  // namespace voxmesh::io
