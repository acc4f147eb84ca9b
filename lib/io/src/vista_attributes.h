// Attribute text of libvistaio objects, read and written alike by the Vista image codec,
// the Vista FE mesh reader/writer and the session's read checks. Private to the io module.
#pragma once

#include <vistaio.h>

#include <string>

namespace voxmesh::io::vista {

// The attribute `name` of `list` as a string (nullptr when absent or not a string).
const char* get_string_attr(VistaIOAttrList list, const char* name);

// Formats doubles so that strtod gives back exactly the same value: "%.6f" (the form
// vgrid and MIA write, e.g. "1.000000") when that is exact, else the shortest "%.*g".
std::string format_exact(double value);
std::string format_exact3(const double (&values)[3]);

}  // namespace voxmesh::io::vista
