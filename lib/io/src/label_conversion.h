// Voxel values of any numeric type to 16-bit labels, shared by the ITK and Vista readers.
#pragma once

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"

namespace voxmesh::io {

template <class T>
inline std::string value_text(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  } else {
    return std::to_string(v);
  }
}

// Converts `n` values of type T at `data` into labels, refusing values a label image
// cannot hold. Float types pass only when every value is an integer; NaN and +/-Inf are
// refused with the number of each.
template <class T>
inline Status convert_to_labels(const void* data, std::int64_t n, const std::string& path,
                                std::vector<Label>* labels) {
  const T* src = static_cast<const T*>(data);
  if constexpr (std::is_floating_point_v<T>) {
    // NaN/Inf voxels are refused with their counts (a float label image that holds them
    // was damaged or is not a label image): all of them, not only the first.
    std::int64_t nan = 0, inf = 0, first = -1;
    for (std::int64_t i = 0; i < n; ++i) {
      if (std::isnan(src[i])) {
        ++nan;
      } else if (std::isinf(src[i])) {
        ++inf;
      } else {
        continue;
      }
      if (first < 0) first = i;
    }
    if (first >= 0) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": " + std::to_string(nan) + " NaN and " + std::to_string(inf) +
                               " +/-Inf voxels (the first at voxel " + std::to_string(first) +
                               "): not a label image");
    }
  }
  labels->resize(static_cast<std::size_t>(n));
  Label* dst = labels->data();
  for (std::int64_t i = 0; i < n; ++i) {
    const T v = src[i];
    bool in_range;
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v) || v != std::floor(v)) {
        return Status::error(ErrorCode::kCorruptFile,
                             path + ": voxel values are not integers (found " + value_text(v) +
                                 " at voxel " + std::to_string(i) + "): not a label image");
      }
      in_range = v >= 0 && v <= static_cast<T>(kMaxLabel);
    } else if constexpr (std::is_signed_v<T>) {
      // Compared in 64 bits: kMaxLabel does not fit a signed 8/16-bit T.
      in_range = v >= 0 && static_cast<std::int64_t>(v) <= kMaxLabel;
    } else {
      in_range = static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(kMaxLabel);
    }
    if (!in_range) {
      return Status::error(ErrorCode::kCorruptFile, path + ": voxel value " + value_text(v) +
                                                        " at voxel " + std::to_string(i) +
                                                        " is outside the label range 0..65535");
    }
    dst[i] = static_cast<Label>(v);
  }
  return Status::ok();
}

}  // namespace voxmesh::io
