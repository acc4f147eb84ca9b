// Pre-checks of the text headers of NRRD and MetaImage files, run before ITK parses them.
// ITK and VNL compute with whatever numbers a header holds: a NaN or Inf in a spacing,
// direction or origin field leads to NaN geometry, a failed VNL assertion (abort) or a
// mesh in the wrong place. Each geometry field is therefore read here as text and must
// hold finite numbers only. Private to the io module.
#pragma once

#include <cstdint>
#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io::detail {

// NRRD ("space directions", "space origin", "spacings", "thicknesses", "axis mins",
// "axis maxs", "measurement frame") and MetaImage ("ElementSpacing", "ElementSize",
// "Offset", "Origin", "Position", "TransformMatrix", "Rotation", "Orientation",
// "CenterOfRotation"): kInvalidGeometry naming the field and the value when a number in
// it is NaN or infinite. Headers this cannot parse pass (ITK reports them).
Status check_nrrd_header_numbers(const std::string& path);
Status check_meta_header_numbers(const std::string& path);

}  // namespace voxmesh::io::detail
