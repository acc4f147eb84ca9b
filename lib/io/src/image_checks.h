// Checks a label image file must pass before its voxels are read, shared by the ITK and
// Vista readers: the size checks (before anything is allocated) and the truncation checks
// for the formats whose libraries do not notice short data themselves. Private to the io
// module.
#pragma once

#include <array>
#include <cstddef>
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
// `data_bytes` of voxel data, inline (LOCAL), in the named data file, or in slice files
// (a LIST or a printf-style pattern "name%03d.raw min max step [subdim]"), maybe
// compressed. A slice list or pattern must name exactly the files the dimensions need
// (pattern: one integer conversion, a non-zero step; LIST: one name a line right after
// ElementDataFile, no empty or over-long line), each holding its slices: MetaIO divides
// by the step and writes outside its buffers otherwise (found by the fuzzer).
Status check_meta_data(const std::string& path, std::int64_t data_bytes);

// Before ITK parses a NRRD header (attached: up to the blank line; detached: the .nhdr):
// no field line longer than kMaxNrrdLine bytes. teem formats the offending line into a
// fixed-size error buffer (biff) and smashes its stack on a longer one (found by the
// fuzzer). Comments and "key:=value" pairs, which teem stores without complaint, may be
// longer. A "data file:" pattern must number 1..min(voxels, 2^20) files (teem
// formats every name of a huge range: a hang), and every data file it names that exists
// must be a regular file (teem's text reader ran off the stack on /dev/zero).
// kCorruptFile naming the line or the field.
constexpr std::size_t kMaxNrrdLine = 512;
Status check_nrrd_header(const std::string& path);

// After the header, before the read buffer is allocated: the data a NRRD file (or its
// single detached data file) holds must be able to hold `data_bytes` (`nvox` voxels) in
// its encoding (raw, hex, text; gzip by deflate's 1032:1 limit), so that a tiny file
// claiming gigabytes is "truncated" instead of an allocation of gigabytes (found by the
// fuzzer: 8 GiB for a 300-byte file). Text data, attached or in detached files, must
// hold no value over 64 characters (teem's error formatting smashes its stack).
// kCorruptFile.
Status check_nrrd_data(const std::string& path, std::int64_t data_bytes, std::int64_t nvox);

// Before ITK parses a MetaImage header: NDims, when present, must be an integer 1..10
// (MetaIO loops for minutes over a huge or negative one; kCorruptFile), and ElementType
// must not be MET_STRING or MET_ASCII_CHAR (MetaIO overflows a buffer converting them;
// kUnsupportedFormat).
Status check_meta_header(const std::string& path);

}  // namespace voxmesh::io::detail
