// Write-to-temporary-then-rename, so a failed or interrupted write never leaves a
// half-written file under the final name, and never replaces a file it must not.
//
// What is replaced (the policy the README's "Outputs" section documents):
// - an existing read-only file is refused (see check_replaceable in output_paths.h);
// - a symlink is written through: the file it points to is replaced, the link is kept;
// - the replacement keeps the mode of the file it replaces and, when the process may
//   (root, or a group it belongs to), its owner and group;
// - SIGINT, SIGTERM and SIGHUP remove the temporaries of every AtomicFile in flight
//   before the process dies of the signal (temp_registry.h).
#pragma once

#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io {

class AtomicFile {
 public:
  // Where the temporary file goes. Temporary names are ".<name>.tmp<pid>.<n>" (n counts
  // within the process, so two threads writing one path do not collide); a name too long
  // for the file system (NAME_MAX 255 bytes, PATH_MAX for the whole path) is shortened
  // and made unique with a hash of the full name.
  enum class TempLayout {
    // A temporary file beside the final file: for writers that do not care about the
    // file name.
    kSuffix,
    // A private directory of that name beside the final file, holding a file with the
    // final name (the extension of <name> is lower-cased, see temp_path()). Writers that
    // choose the format by extension (ITK) and formats with companion files (.hdr + .img,
    // .mhd + .raw, .nhdr + .raw) need this: the companion is written under its final
    // name, and a detached header names it correctly. commit() moves every file of the
    // directory beside `path` (companions first, `path` last, so a header never appears
    // before its data) and removes the directory.
    kDirectory,
  };

  // kSuffix.
  explicit AtomicFile(std::string path);
  // kDirectory creates the private directory here; ready() says whether that worked.
  AtomicFile(std::string path, TempLayout layout);
  ~AtomicFile();  // removes the temporary file (and directory) unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // kDirectory: the extension is lower-cased here ("x.NII.GZ" -> ".../x.nii.gz") because
  // ITK tests extensions case-sensitively; commit() restores the exact final name.
  const std::string& temp_path() const { return temp_path_; }
  // The file that will be replaced: the path given, or the target of a symlink there.
  const std::string& final_path() const { return path_; }
  // kIoError when the final path must not be replaced (read-only, directory, dangling
  // symlink) or the temporary location could not be prepared; check before writing for
  // a message naming the cause.
  const Status& ready() const { return ready_; }
  // Renames the temporary file (kDirectory: every file written beside it) to the final
  // path, after giving it the mode (and owner/group, when permitted) of the file it
  // replaces. ready()'s error, or kIoError when the temporary file is missing, a file
  // to be replaced is read-only or a rename fails.
  //
  // Test hook: when the environment variable VOXMESH_TEST_STOP_BEFORE_COMMIT is set, the
  // process stops itself (SIGSTOP) here, with every temporary written, so a test can
  // deliver a signal during the write phase deterministically.
  Status commit();

 private:
  void prepare_suffix();
  void prepare_directory();

  std::string path_;
  std::string temp_path_;
  std::string temp_dir_;  // kDirectory only
  TempLayout layout_ = TempLayout::kSuffix;
  Status ready_;
  int registry_slot_ = -1;
  bool committed_ = false;
};

}  // namespace voxmesh::io
