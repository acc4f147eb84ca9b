// Which files a command reads and which it would replace, so that an output can never
// destroy an input or a file the user could not write. Used by the CLI before any work
// and by AtomicFile before it replaces anything.
#pragma once

#include <string>
#include <vector>

#include "voxmesh/core/status.h"

namespace voxmesh::io {

// The files reading `path` touches: `path` itself and its companions, as far as the
// header names them: .hdr <-> .img (and .img.gz), a .mhd's ElementDataFile, a .nhdr's
// "data file". Lists and printf-style patterns of slice files are not followed. Paths
// that do not exist are still returned (they cannot collide with anything but other
// outputs); never fails.
std::vector<std::string> input_files(const std::string& path);

// A path with the option that named it, for messages ("-o", "--json", "input").
struct NamedPath {
  std::string option;
  std::string path;
};

// kInvalidArgument naming both paths when an output is the same file as an input or as
// another output: the same inode when both exist (so symlinks, hard links and relative
// vs absolute spellings are all seen), else the same absolute, symlink-resolved path.
// Empty paths are skipped. Inputs are expanded with input_files().
Status check_outputs_distinct(const std::vector<NamedPath>& inputs,
                              const std::vector<NamedPath>& outputs);

// Whether an existing `path` may be replaced by a writer (the policy, see README
// "Outputs"): nothing there, or a regular file the user can write, is fine; a symlink is
// written through (the file it points to is checked). kIoError when `path` is a
// directory or another non-regular file, a symlink to nothing, or a read-only file: one
// with no write permission bit at all (refused even for root, for whom access(W_OK)
// always succeeds) or one the calling user may not write.
Status check_replaceable(const std::string& path);

// The file a writer should replace: `path`, or, when `path` is a symlink, the absolute
// path of the file it finally points to (the link itself is kept). Does not fail: a
// path that cannot be resolved is returned unchanged and check_replaceable() says why.
std::string resolve_output_path(const std::string& path);

}  // namespace voxmesh::io
