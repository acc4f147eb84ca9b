// Write-to-temporary-then-rename, so a failed or interrupted write never leaves a
// half-written file under the final name.
#pragma once

#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io {

class AtomicFile {
 public:
  // Chooses a temporary name "<path>.tmp<pid>" in the same directory.
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return path_; }
  // Renames the temporary file to the final path.
  Status commit();

 private:
  std::string path_;
  std::string temp_path_;
  bool committed_ = false;
};

}  // namespace voxmesh::io
