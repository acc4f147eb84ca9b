#include "voxmesh/core/system.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace voxmesh {

namespace {

std::int64_t read_kib_field(const char* file, const std::string& field) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, field.size(), field) == 0) {
      std::istringstream is(line.substr(field.size()));
      std::int64_t kib = -1;
      is >> kib;
      return kib < 0 ? -1 : kib * 1024;
    }
  }
  return -1;
}

}  // namespace

std::int64_t available_memory_bytes() { return read_kib_field("/proc/meminfo", "MemAvailable:"); }

std::int64_t peak_memory_bytes() { return read_kib_field("/proc/self/status", "VmHWM:"); }

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (bytes >= 1024 && u < 4) {
    bytes /= 1024;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f %s", bytes, units[u]);
  return buf;
}

}  // namespace voxmesh
