#include "image_checks.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "image_format.h"
#include "voxmesh/core/types.h"

namespace voxmesh::io::detail {

namespace {

namespace fs = std::filesystem;

// Sizes and the product check shared with the Vista reader.
bool checked_product(const std::array<std::int64_t, 3>& size, std::int64_t* out) {
  std::int64_t n = 1;
  for (std::int64_t s : size) {
    if (s <= 0 || __builtin_mul_overflow(n, s, &n)) return false;
  }
  *out = n;
  return true;
}

Status truncated(const std::string& path, std::int64_t need, std::int64_t have) {
  return Status::error(ErrorCode::kCorruptFile,
                       path + " is truncated: its voxel data needs " + std::to_string(need) +
                           " bytes but the file holds " + std::to_string(have));
}

// Bytes a possibly gzip-compressed file decompresses to (its size when not compressed);
// kCorruptFile when the gzip stream is damaged or cut short.
Result<std::int64_t> content_size(const std::string& path) {
  std::error_code ec;
  const auto raw_size = fs::file_size(path, ec);
  if (ec) {
    return Status::error(ErrorCode::kCorruptFile, "cannot open " + path + ": " + ec.message());
  }
  gzFile gz = gzopen(path.c_str(), "rb");
  if (gz == nullptr) return Status::error(ErrorCode::kCorruptFile, "cannot open " + path);
  gzbuffer(gz, 1 << 20);
  // gzread passes uncompressed files through unchanged; no need to read those.
  if (gzdirect(gz) != 0) {
    gzclose(gz);
    return static_cast<std::int64_t>(raw_size);
  }
  std::vector<char> scratch(1 << 20);
  std::int64_t total = 0;
  int n = 0;
  while ((n = gzread(gz, scratch.data(), static_cast<unsigned>(scratch.size()))) > 0) total += n;
  int err = Z_OK;
  const char* msg = gzerror(gz, &err);
  const std::string reason = msg ? msg : "";
  gzclose(gz);
  if (n < 0 || (err != Z_OK && err != Z_STREAM_END)) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + " is damaged or truncated (gzip: " + reason + ")");
  }
  return total;
}

std::string with_extension(const std::string& path, const std::string& ext_lower,
                           const std::string& replacement) {
  return path.substr(0, path.size() - ext_lower.size()) + replacement;
}

// Bytes a zlib (deflate) stream starting at `start` of `path` inflates to; kCorruptFile
// when the stream is damaged or ends early.
Result<std::int64_t> inflated_size(const std::string& path, std::int64_t start) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(start);
  z_stream z{};
  if (!in || inflateInit(&z) != Z_OK) {
    return Status::error(ErrorCode::kCorruptFile, "cannot read the compressed data of " + path);
  }
  std::vector<unsigned char> input(1 << 16), output(1 << 20);
  std::int64_t total = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (z.avail_in == 0) {
      in.read(reinterpret_cast<char*>(input.data()), static_cast<std::streamsize>(input.size()));
      z.avail_in = static_cast<uInt>(in.gcount());
      z.next_in = input.data();
      if (z.avail_in == 0) break;  // input exhausted before the end of the stream
    }
    z.next_out = output.data();
    z.avail_out = static_cast<uInt>(output.size());
    rc = inflate(&z, Z_NO_FLUSH);
    total += static_cast<std::int64_t>(output.size() - z.avail_out);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) break;
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + ": compressed voxel data is damaged or truncated");
  }
  return total;
}

}  // namespace

Status check_nifti_data(const std::string& path, std::int64_t nvox, std::int64_t vox_offset,
                        std::int64_t bytes_per_voxel) {
  const std::string ext = lower_extension(path);
  std::string data = path;
  if (ext == ".hdr" || ext == ".img" || ext == ".img.gz") {
    // Analyze / NIfTI pair: header in .hdr, voxels in .img (maybe gzipped).
    if (ext == ".hdr") {
      data = with_extension(path, ext, ".img");
      if (!fs::exists(data) && fs::exists(data + ".gz")) data += ".gz";
    }
    if (!fs::exists(data)) {
      return Status::error(ErrorCode::kCorruptFile,
                           "the voxel data file " + data + " of " + path + " is missing");
    }
  }
  std::int64_t data_bytes = 0;
  if (__builtin_mul_overflow(nvox, bytes_per_voxel, &data_bytes))
    data_bytes = INT64_MAX - vox_offset;
  auto have = content_size(data);
  if (!have) return have.status();
  if (*have - vox_offset < data_bytes) {
    return truncated(path, data_bytes, std::max<std::int64_t>(0, *have - vox_offset));
  }
  return Status::ok();
}

Status check_meta_data(const std::string& path, std::int64_t data_bytes) {
  // The header is "Key = Value" lines; ElementDataFile is the last one.
  std::ifstream in(path, std::ios::binary);
  std::string line, data_file;
  bool compressed = false;
  std::int64_t header_size = 0;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string t) {
      const std::size_t b = t.find_first_not_of(" \t\r");
      const std::size_t e = t.find_last_not_of(" \t\r");
      return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
    };
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key == "CompressedData") compressed = to_lower(value) == "true";
    if (key == "HeaderSize") header_size = std::atoll(value.c_str());
    if (key == "ElementDataFile") {
      data_file = value;
      break;
    }
  }
  if (data_file.empty()) return Status::ok();  // ITK accepted it; nothing we can check
  std::int64_t start = 0;
  std::string data = path;
  if (data_file == "LOCAL") {
    start = static_cast<std::int64_t>(in.tellg());
    if (start < 0) return truncated(path, data_bytes, 0);
  } else {
    // Lists ("LIST") and printf-style patterns ("slice%03d.raw 1 64 1") of slice files:
    // left to MetaIO.
    if (data_file.compare(0, 4, "LIST") == 0 || data_file.find(' ') != std::string::npos ||
        data_file.find('%') != std::string::npos) {
      return Status::ok();
    }
    const fs::path p(data_file);
    data = (p.is_absolute() ? p : fs::path(path).parent_path() / p).string();
    if (!fs::exists(data)) {
      return Status::error(ErrorCode::kCorruptFile,
                           "the voxel data file " + data + " named by " + path + " is missing");
    }
    if (header_size > 0) start = header_size;
  }
  if (compressed) {
    auto have = inflated_size(data, start);
    if (!have) return have.status();
    if (*have < data_bytes) return truncated(path, data_bytes, *have);
    return Status::ok();
  }
  std::error_code ec;
  const std::int64_t size = static_cast<std::int64_t>(fs::file_size(data, ec));
  if (ec) {
    return Status::error(ErrorCode::kCorruptFile, "cannot open " + data + ": " + ec.message());
  }
  if (size - start < data_bytes) {
    return truncated(path, data_bytes, std::max<std::int64_t>(0, size - start));
  }
  return Status::ok();
}

std::int64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::int64_t value = 0;
  std::string unit;
  while (in >> key >> value) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return value * 1024;  // the kernel reports kB
  }
  return -1;
}

Status check_image_size(const std::array<std::int64_t, 3>& size,
                        std::int64_t buffer_bytes_per_voxel, const std::string& path) {
  const std::string dims =
      std::to_string(size[0]) + " x " + std::to_string(size[1]) + " x " + std::to_string(size[2]);
  std::int64_t nvox = 0;
  if (!checked_product(size, &nvox)) {
    return Status::error(ErrorCode::kTooLarge,
                         path + ": image dimensions " + dims + " overflow a 64-bit voxel count");
  }
  if (nvox > kMaxVoxels) {
    return Status::error(ErrorCode::kTooLarge, path + ": image of " + dims + " = " +
                                                   std::to_string(nvox) +
                                                   " voxels exceeds the limit of " +
                                                   std::to_string(kMaxVoxels) + " voxels");
  }
  // Labels take 2 bytes per voxel; the read buffer comes on top while converting.
  const std::int64_t need =
      nvox * (static_cast<std::int64_t>(sizeof(Label)) + buffer_bytes_per_voxel);
  const std::int64_t avail = available_memory_bytes();
  if (avail >= 0 && need > avail) {
    return Status::error(ErrorCode::kTooLarge, path + ": reading " + dims + " voxels needs " +
                                                   std::to_string(need >> 20) + " MiB but only " +
                                                   std::to_string(avail >> 20) +
                                                   " MiB of memory is available");
  }
  return Status::ok();
}

}  // namespace voxmesh::io::detail
