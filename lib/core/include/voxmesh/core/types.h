// Index and label types shared by every module.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh {

// Node and element ids: 32-bit signed (VTK's 32-bit storage, Gmsh, Abaqus all take
// them). Flat-array offsets and voxel counts are 64-bit.
using Index = std::int32_t;
constexpr std::int64_t kMaxIndex = std::numeric_limits<Index>::max();

// Tissue labels: 16-bit, 0 is background and never meshed.
using Label = std::uint16_t;
constexpr Label kBackground = 0;
constexpr std::int64_t kMaxLabel = std::numeric_limits<Label>::max();

// Narrow a 64-bit count to an Index, or say which limit was exceeded.
inline Result<Index> checked_index(std::int64_t n, const std::string& what) {
  if (n < 0 || n > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge, what + " (" + std::to_string(n) +
                                                   ") exceeds the 32-bit index limit " +
                                                   std::to_string(kMaxIndex));
  }
  return static_cast<Index>(n);
}

}  // namespace voxmesh
