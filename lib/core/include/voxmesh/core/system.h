// Machine facts the library checks before large allocations.
#pragma once

#include <cstdint>
#include <string>

namespace voxmesh {

// MemAvailable from /proc/meminfo in bytes, or -1 when unknown.
std::int64_t available_memory_bytes();
// Peak resident set size of this process (VmHWM) in bytes, or -1 when unknown.
std::int64_t peak_memory_bytes();
// "1.23 GiB" style.
std::string format_bytes(double bytes);

}  // namespace voxmesh
