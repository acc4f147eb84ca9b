// Guarded access to libvistaio, shared by the Vista image codec (vista_image.cpp) and the
// Vista FE mesh reader/writer (vista_mesh.cpp). Private to the io module.
#pragma once

#include <vistaio.h>

#include <memory>
#include <mutex>
#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io::vista {

// Owning handles for libvistaio objects.
struct AttrListDeleter {
  void operator()(VistaIOAttrRec* list) const {
    if (list != nullptr) VistaIODestroyAttrList(list);
  }
};
using AttrListPtr = std::unique_ptr<VistaIOAttrRec, AttrListDeleter>;

// libvistaio keeps process-wide state (the current data offset, the queue of blocks to
// write, the error handlers) and reports fatal errors (an allocation failure, an
// inconsistency it cannot recover from) by calling exit(). A Session serialises all use
// of the library and redirects its handlers for its lifetime: warnings (which carry the
// reason of every recoverable read/write failure) are collected instead of printed, and
// fatal errors inside call() jump back to call() instead of ending the process.
class Session {
 public:
  Session();
  ~Session();  // restores libvistaio's default handlers
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Runs body(context). Returns false when libvistaio reported a fatal error inside it;
  // take_messages() then says why. `body` is left by longjmp in that case, so it must
  // not own objects with destructors (plain C-style code over raw pointers only); the
  // objects it was building are leaked, which is the price of not exiting.
  bool call(void (*body)(void*), void* context);

  // The warnings and the fatal message collected so far, joined into one line ("" if
  // none), and cleared.
  std::string take_messages();

  // Reads a whole Vista file. Before libvistaio allocates or decodes any object, each
  // object's declared data block is checked against the file (kCorruptFile when it lies
  // beyond the end: a truncated file), images against their declared size (kTooLarge
  // before allocating, kCorruptFile on inconsistency) and graphs node by node (indices
  // 1..size in order, adjacency counts within the block), because libvistaio's graph
  // decoder trusts the indices it reads.
  Result<AttrListPtr> read_file(const std::string& path);

  // Writes `list` through an AtomicFile. kIoError with libvistaio's reason on failure.
  Status write_file(VistaIOAttrList list, const std::string& path);

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace voxmesh::io::vista
