// Write-to-temporary-then-rename, so a failed or interrupted write never leaves a
// half-written file under the final name.
#pragma once

#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io {

class AtomicFile {
 public:
  // Where the temporary file goes.
  enum class TempLayout {
    // "<path>.tmp<pid>" beside the final file: for writers that do not care about the
    // file name.
    kSuffix,
    // "<dir>/.<name>.tmp<pid>.<n>/<name>": a private directory beside the final file that
    // holds a file with the final name (n counts within the process, so two threads
    // writing one path do not collide; the extension of <name> is lower-cased, see
    // temp_path()). Writers that choose the format by extension (ITK) and formats with
    // companion files (.hdr + .img, .mhd + .raw, .nhdr + .raw) need this: the companion
    // is written under its final name, and a detached header names it correctly.
    // commit() moves every file of the directory beside `path` (companions first, `path`
    // last, so a header never appears before its data) and removes the directory.
    kDirectory,
  };

  // Chooses a temporary name "<path>.tmp<pid>" in the same directory (kSuffix).
  explicit AtomicFile(std::string path);
  // kDirectory creates the private directory here; ready() says whether that worked.
  AtomicFile(std::string path, TempLayout layout);
  ~AtomicFile();  // removes the temporary file (and directory) unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // kDirectory: the extension is lower-cased here ("x.NII.GZ" -> ".../x.nii.gz") because
  // ITK tests extensions case-sensitively; commit() restores the exact final name.
  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return path_; }
  // kIoError when the temporary location could not be prepared (kDirectory: the private
  // directory could not be created); check before writing for a message naming the cause.
  const Status& ready() const { return ready_; }
  // Renames the temporary file (kDirectory: every file written beside it) to the final
  // path. kIoError when the temporary file is missing or a rename fails.
  Status commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::string temp_dir_;  // kDirectory only
  TempLayout layout_ = TempLayout::kSuffix;
  Status ready_;
  bool committed_ = false;
};

}  // namespace voxmesh::io
