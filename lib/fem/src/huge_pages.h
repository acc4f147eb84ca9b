// Internal: transparent huge pages for the solver's large arrays (matrices of 100s of MB,
// vectors of 10s of MB). Under a hypervisor every 4 KB page fault is costly: on this
// project's 2-core VM the first touch of a 2.6 GB matrix took longer than filling it.
// With THP in "madvise" mode (Debian's default) the kernel maps such ranges in 2 MB pages
// only when asked. Call before the first write; a no-op elsewhere.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace voxmesh::fem::detail {

inline void advise_huge_pages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  if (bytes < 4 * kHuge) return;
  const auto p = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t begin = (p + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (p + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace voxmesh::fem::detail
