#include "vista_attributes.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace voxmesh::io::vista {

const char* get_string_attr(VistaIOAttrList list, const char* name) {
  // Walks the list by hand: VistaIOGetAttr may convert or report through the (fatal)
  // error handler, and this is also used from inside the read filter.
  if (list == nullptr) return nullptr;
  VistaIOAttrListPosn posn;
  for (VistaIOFirstAttr(list, &posn); VistaIOAttrExists(&posn); VistaIONextAttr(&posn)) {
    if (std::strcmp(VistaIOGetAttrName(&posn), name) == 0) {
      if (VistaIOGetAttrRepn(&posn) != VistaIOStringRepn) return nullptr;
      return static_cast<const char*>(posn.ptr->value);
    }
  }
  return nullptr;
}

std::string format_exact(double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", value);
  if (std::strtod(buf, nullptr) == value) return buf;
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

std::string format_exact3(const double (&values)[3]) {
  return format_exact(values[0]) + " " + format_exact(values[1]) + " " + format_exact(values[2]);
}

}  // namespace voxmesh::io::vista
