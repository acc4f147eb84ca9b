// Vista (.v) label images, and the guarded access to libvistaio shared with the Vista FE
// mesh reader/writer (vista_mesh.cpp). Private to the io module.
//
// Vista image layout: nbands x nrows x ncolumns, column fastest, so x = column, y = row,
// z = band and the flat index is that of LabelImage (x fastest). Spacing is the "voxel"
// attribute "sx sy sz". Vista has no standard origin or orientation: we read origin 0
// and identity direction unless the file carries our own attributes
//   voxmesh_origin:    "ox oy oz"                 (mm, ITK LPS)
//   voxmesh_direction: "d00 d01 d02 d10 ... d22"  (row-major; column j = axis j)
// which write_vista_image always writes, so our own files round-trip their geometry.
// Other attributes (MIA's origin3d/rotation3d, vgrid's position) are not interpreted:
// their conventions are not documented well enough to trust.
#pragma once

#include <vistaio.h>

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/image/label_image.h"

namespace voxmesh::io {

// Repn ubyte, short (signed, or unsigned when MIA's "repn-unsigned: 1" is present), also
// bit, sbyte, long; float/double only when every value is integral. Errors as
// read_label_image.
Result<image::LabelImage> read_vista_image(const std::string& path);

// ubyte when every label <= 255, short when <= 32767, else long (Vista's short is signed
// 16-bit, so labels above 32767 need the 32-bit repn). Atomic.
Status write_vista_image(const image::LabelImage& image, const std::string& path);

namespace vista {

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
  // fatal_message() then says why. `body` is left by longjmp in that case, so it must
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

// The attribute `name` of `list` as a string (nullptr when absent or not a string).
const char* get_string_attr(VistaIOAttrList list, const char* name);

// Formats doubles so that strtod gives back exactly the same value: "%.6f" (the form
// vgrid and MIA write, e.g. "1.000000") when that is exact, else the shortest "%.*g".
std::string format_exact(double value);
std::string format_exact3(const double (&values)[3]);

}  // namespace vista
}  // namespace voxmesh::io
