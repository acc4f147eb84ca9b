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

// Refuses (kCorruptFile, "truncated") a NRRD whose raw voxel data (attached, or in the
// detached "data file") is shorter than `data_bytes`, and a gzip/hex-encoded one whose
// data could not decode to `data_bytes` (deflate expands at most 1032:1; hex is 2
// characters a byte). Other encodings and multi-file data pass (teem checks them).
Status check_nrrd_data(const std::string& path, std::int64_t data_bytes);

}  // namespace voxmesh::io::detail
