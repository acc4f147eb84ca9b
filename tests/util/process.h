// Runs an external program (our CLI, meshcheck, gmsh, ccx) without a shell and
// captures its exit status, stdout and stderr.
#pragma once

#include <string>
#include <vector>

namespace voxmesh::testutil {

struct ProcessResult {
  int exit_code = -1;  // -1 when it could not start or died from a signal
  std::string out;
  std::string err;
};

// argv[0] is the program (searched in PATH when it has no '/'). Timeout in seconds,
// after which the child is killed (exit_code -1).
ProcessResult run_process(const std::vector<std::string>& argv, int timeout_seconds = 600);

// Runs the voxmesh CLI under test (VOXMESH_CLI) with `args`.
ProcessResult run_voxmesh(std::vector<std::string> args, int timeout_seconds = 600);

// A whole file as bytes ("" when it cannot be read); writes `text` as the whole file.
std::string read_file(const std::string& path);
void write_file(const std::string& path, const std::string& text);

// True when `program` exists in PATH (or as a path).
bool program_available(const std::string& program);

// A fresh empty directory under the system temp dir, removed by the destructor (kept
// when VOXMESH_KEEP_TEST_FILES is set, for debugging).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  // Names of everything in the directory, sorted (to catch leftover temporaries).
  std::vector<std::string> listing() const;

 private:
  std::string path_;
};

// Runs the shared referee on `mesh` (extra args appended); skips are the caller's job.
ProcessResult run_meshcheck(const std::string& mesh, const std::vector<std::string>& extra = {});
bool meshcheck_available();

}  // namespace voxmesh::testutil
