// Checks a label image file must pass before its voxels are read, shared by the ITK and
// Vista readers: the size checks (before anything is allocated) and the truncation checks
// for the formats whose libraries do not notice short data themselves. Private to the io
// module.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "voxmesh/core/status.h"

namespace voxmesh::io::detail {

// Refuses, before anything is allocated, an image whose voxel count overflows, exceeds
// kMaxVoxels, or whose label array (2 bytes/voxel) plus `buffer_bytes_per_voxel` of read
// buffer exceeds the memory available (MemAvailable in /proc/meminfo). kTooLarge naming
// the numbers.
constexpr std::int64_t kMaxVoxels = std::int64_t{1} << 34;
Status check_image_size(const std::array<std::int64_t, 3>& size,
                        std::int64_t buffer_bytes_per_voxel, const std::string& path);
// Bytes of memory available to this process, or -1 when unknown.
std::int64_t available_memory_bytes();

// nifticlib and MetaImage (MetaIO) do not reliably refuse short voxel data, and every
// reader would first try to allocate what the header claims: a header claiming far more
// data than the file holds must be reported as truncated, not as out of memory. Before
// reading we therefore count the voxel bytes the file really holds (decompressing .gz and
// zlib streams) and compare with what the header needs. kCorruptFile ("truncated") when
// the data (or a companion data file) is short, damaged or missing.

// `nvox` voxels of `bytes_per_voxel` at `vox_offset` of the .nii (or of the .img beside a
// .hdr).
Status check_nifti_data(const std::string& path, std::int64_t nvox, std::int64_t vox_offset,
                        std::int64_t bytes_per_voxel);
// `data_bytes` of voxel data, inline (LOCAL) or in the named data file, maybe compressed.
Status check_meta_data(const std::string& path, std::int64_t data_bytes);

}  // namespace voxmesh::io::detail
