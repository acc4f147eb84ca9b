#include "image_checks.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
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

std::string trim(const std::string& t) {
  const std::size_t b = t.find_first_not_of(" \t\r");
  const std::size_t e = t.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

// Whole-token integer; false for anything else ("1.5", "1e3", "nan", "", overflow).
bool parse_integer(const std::string& s, std::int64_t* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end == s.c_str() || *end != '\0') return false;
  *out = v;
  return true;
}

// The whitespace-separated integers of `s`; empty when any token is not one.
std::vector<std::int64_t> integers_of(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::int64_t> out;
  std::string token;
  std::int64_t v = 0;
  while (is >> token) {
    if (!parse_integer(token, &v)) return {};
    out.push_back(v);
  }
  return out;
}

// True when `pattern` holds exactly one printf integer conversion (%d, %03i; width at
// most 2 digits) and no other '%': MetaIO hands it to sprintf with one int.
bool is_single_integer_pattern(const std::string& pattern) {
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    std::size_t j = i + 1;
    while (j < pattern.size() && j - i <= 2 && std::isdigit(static_cast<unsigned char>(pattern[j])))
      ++j;
    if (j >= pattern.size() || (pattern[j] != 'd' && pattern[j] != 'i')) return false;
    ++conversions;
    i = j;
  }
  return conversions == 1;
}

// Slice files of a MetaImage: "LIST [nD]" followed by the file names, or
// "pattern min max step [subdim]". Each file holds the voxels of the first `subdim`
// axes (default NDims - 1), so there must be exactly prod(DimSize[subdim..]) of them.
Status check_meta_slices(const std::string& path, const std::string& spec, std::istream& rest,
                         const std::vector<std::int64_t>& dims, bool compressed,
                         std::int64_t data_bytes) {
  auto bad = [&](const std::string& why) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + ": ElementDataFile \"" + printable(spec) + "\" " + why);
  };
  if (dims.empty()) return bad("comes without a valid DimSize");
  const auto ndims = static_cast<std::int64_t>(dims.size());
  std::istringstream words(spec);
  std::vector<std::string> tokens;
  for (std::string t; words >> t;) tokens.push_back(t);
  std::int64_t subdim = ndims - 1;
  std::vector<std::string> files;
  if (tokens[0] == "LIST") {
    if (tokens.size() > 2) return bad("has more than a slice dimension after LIST");
    if (tokens.size() == 2) {
      std::string d = tokens[1];
      if (!d.empty() && (d.back() == 'D' || d.back() == 'd')) d.pop_back();
      if (!parse_integer(d, &subdim)) return bad("has an invalid slice dimension");
    }
  } else {
    std::int64_t first = 0, last = 0, step = 0;
    if ((tokens.size() != 4 && tokens.size() != 5) || !parse_integer(tokens[1], &first) ||
        !parse_integer(tokens[2], &last) || !parse_integer(tokens[3], &step) ||
        (tokens.size() == 5 && !parse_integer(tokens[4], &subdim))) {
      return bad("is not \"pattern min max step [subdim]\" with integers");
    }
    if (!is_single_integer_pattern(tokens[0])) {
      return bad("is not a file name pattern with one integer conversion (%d)");
    }
    // MetaIO counts in int; within int the arithmetic below cannot overflow int64.
    const auto in_int = [](std::int64_t v) { return v >= INT_MIN && v <= INT_MAX; };
    if (!in_int(first) || !in_int(last) || !in_int(step) || step == 0 ||
        (last - first) / step < 0 || (last - first) / step >= (1 << 20)) {
      return bad("numbers no slice files (step 0 or pointing away from max) or too many");
    }
    for (std::int64_t i = first; step > 0 ? i <= last : i >= last; i += step) {
      // MetaIO formats the names into a fixed buffer of 255 characters.
      char name[256];
      const int n = std::snprintf(name, sizeof name, tokens[0].c_str(), static_cast<int>(i));
      if (n < 0 || n >= static_cast<int>(sizeof name)) return bad("makes too long file names");
      files.emplace_back(name);
    }
  }
  if (subdim < 1 || subdim >= ndims)
    return bad("has a slice dimension outside 1.." + std::to_string(ndims - 1));
  std::int64_t nfiles = 1;
  for (std::int64_t d = subdim; d < ndims; ++d) {
    if (dims[d] <= 0 || __builtin_mul_overflow(nfiles, dims[d], &nfiles)) {
      return bad("comes with an invalid DimSize");
    }
  }
  if (tokens[0] == "LIST") {
    // MetaIO reads the names exactly as the lines after ElementDataFile, one a line,
    // into a 1024-byte buffer and trims it from strlen() - 1 on: an empty line (or a
    // longer one, which fails getline and leaves the buffer empty) made it write before
    // the buffer (found by the fuzzer: a blank line after "LIST 2D", segfault in
    // MetaImage::ReadStream). A last line without a line end MetaIO does not read.
    std::string line;
    for (std::int64_t n = 1; static_cast<std::int64_t>(files.size()) < nfiles &&
                             std::getline(rest, line) && !rest.eof();
         ++n) {
      if (line.size() >= 1023) {
        return bad("is followed by a slice file name line over 1022 characters (line " +
                   std::to_string(n) + ")");
      }
      const std::string name = trim(line);
      if (name.empty()) {
        return bad("is followed by an empty line where slice file name " + std::to_string(n) +
                   " belongs");
      }
      files.push_back(name);
    }
  }
  if (static_cast<std::int64_t>(files.size()) != nfiles) {
    return bad("names " + std::to_string(files.size()) + " slice files but the image needs " +
               std::to_string(nfiles));
  }
  const std::int64_t per_file = data_bytes / nfiles;
  for (const std::string& name : files) {
    const fs::path p(name);
    const fs::path file = p.is_absolute() ? p : fs::path(path).parent_path() / p;
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec) {
      return Status::error(ErrorCode::kCorruptFile, "the slice file " + printable(file.string()) +
                                                        " named by " + path + " is missing");
    }
    if (!compressed && static_cast<std::int64_t>(size) < per_file) {
      return truncated(printable(file.string()), per_file, static_cast<std::int64_t>(size));
    }
  }
  return Status::ok();
}

}  // namespace

namespace {

// "data file: <format> <min> <max> <step> [<subdim>]": teem formats one name per number
// from min to max, so a huge range stalls it (found by the fuzzer: 0..2147483647 ran
// for minutes). The range must name at least one and at most `voxels` files (each
// holds a voxel at least; 2^20 while the sizes are unknown).
Status check_nrrd_pattern(const std::string& path, const std::string& value, std::int64_t voxels) {
  std::istringstream words(value);
  std::vector<std::string> tokens;
  for (std::string t; words >> t;) tokens.push_back(t);
  if (tokens.size() < 4 || tokens[0].find('%') == std::string::npos) return Status::ok();
  std::int64_t first = 0, last = 0, step = 0;
  const auto in_int = [](std::int64_t v) { return v >= INT_MIN && v <= INT_MAX; };
  const std::int64_t limit = voxels > 0 ? std::min<std::int64_t>(voxels, 1 << 20) : 1 << 20;
  if (!parse_integer(tokens[1], &first) || !parse_integer(tokens[2], &last) ||
      !parse_integer(tokens[3], &step) || !in_int(first) || !in_int(last) || !in_int(step) ||
      step == 0 || (last - first) / step < 0 || (last - first) / step >= limit) {
    return Status::error(ErrorCode::kCorruptFile, path + ": data file \"" + printable(value) +
                                                      "\" does not number between 1 and " +
                                                      std::to_string(limit) + " files");
  }
  return Status::ok();
}

// The files a NRRD "data file:" value names, resolved against the header's folder: the
// one file, the files of a pattern ("fmt min max step [subdim]", which
// check_nrrd_pattern has accepted), or for "LIST [subdim]" the names on the lines after
// it in `rest`.
std::vector<fs::path> nrrd_data_files(const std::string& path, const std::string& value,
                                      std::istream& rest) {
  const fs::path dir = fs::path(path).parent_path();
  auto resolve = [&](const std::string& name) {
    const fs::path p(name);
    return p.is_absolute() ? p : dir / p;
  };
  std::vector<fs::path> files;
  std::istringstream words(value);
  std::vector<std::string> tokens;
  for (std::string t; words >> t;) tokens.push_back(t);
  if (tokens.empty()) return files;
  if (tokens[0] == "LIST") {
    std::string line;
    for (int n = 0; n < (1 << 20) && std::getline(rest, line); ++n) {
      line = trim(line);
      if (!line.empty()) files.push_back(resolve(line));
    }
  } else if (tokens.size() >= 4 && tokens[0].find('%') != std::string::npos) {
    std::int64_t first = 0, last = 0, step = 0;
    const auto in_int = [](std::int64_t v) { return v >= INT_MIN && v <= INT_MAX; };
    if (!is_single_integer_pattern(tokens[0]) || !parse_integer(tokens[1], &first) ||
        !parse_integer(tokens[2], &last) || !parse_integer(tokens[3], &step) || !in_int(first) ||
        !in_int(last) || !in_int(step) || step == 0 || (last - first) / step < 0 ||
        (last - first) / step >= (1 << 20)) {
      return files;
    }
    for (std::int64_t i = first; step > 0 ? i <= last : i >= last; i += step) {
      char name[4096];
      const int n = std::snprintf(name, sizeof name, tokens[0].c_str(), static_cast<int>(i));
      if (n > 0 && n < static_cast<int>(sizeof name)) files.push_back(resolve(name));
    }
  } else {
    files.push_back(resolve(value));
  }
  return files;
}

// teem reads its data files to the end: a device (found by the fuzzer: "data file:
// /dev/zero" with text encoding, where teem's fscanf("%s") into a fixed buffer ran off
// the stack), a FIFO or a directory must not reach it. Missing files teem reports.
Status check_nrrd_data_files_regular(const std::string& path, const std::string& value,
                                     const std::vector<fs::path>& files) {
  for (const fs::path& file : files) {
    std::error_code ec;
    const fs::file_status st = fs::status(file, ec);
    if (ec || !fs::exists(st) || fs::is_regular_file(st)) continue;
    return Status::error(ErrorCode::kCorruptFile, path + ": data file \"" + printable(value) +
                                                      "\" names " + printable(file.string()) +
                                                      ", which is not a regular file");
  }
  return Status::ok();
}

// teem quotes an unparsable value into a fixed-size biff buffer: a long run of garbage
// where a number belongs smashes its stack (found by the fuzzer). No number needs more
// than 64 characters.
Status check_text_values(const std::string& path, std::istream& in) {
  std::size_t run = 0;
  for (int ch; (ch = in.get()) != EOF;) {
    run = std::isspace(ch) || ch == ',' ? 0 : run + 1;
    if (run > 64) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": text voxel data holds a value over 64 characters long");
    }
  }
  return Status::ok();
}

}  // namespace

Status check_nrrd_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::int64_t voxels = 0;  // from "sizes", 0 until seen
  std::int64_t number = 0, scanned = 0;
  std::string data_file;
  std::int64_t data_file_line = 0;
  while (scanned < (1 << 20) && std::getline(in, line)) {
    ++number;
    scanned += static_cast<std::int64_t>(line.size()) + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) break;  // end of an attached header
    if (line[0] == '#' || line.find(":=") != std::string::npos) continue;
    if (line.size() > kMaxNrrdLine) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": NRRD header line " + std::to_string(number) + " is " +
                               std::to_string(line.size()) + " bytes long (at most " +
                               std::to_string(kMaxNrrdLine) + " are accepted)");
    }
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(line.substr(0, colon));
    const std::string value = trim(line.substr(colon + 1));
    if (key == "sizes") {
      std::int64_t product = 1;
      bool valid = true;
      for (std::int64_t v : integers_of(value)) {
        valid = valid && v > 0 && !__builtin_mul_overflow(product, v, &product);
      }
      if (valid) voxels = product;
    }
    if (key == "data file" || key == "datafile") {
      VOXMESH_RETURN_IF_ERROR(check_nrrd_pattern(path, value, voxels));
      data_file = value;
      data_file_line = number;
    }
  }
  if (data_file_line > 0) {
    // The names of a LIST follow the field: read them from a fresh stream, so the scan
    // above checked their length too.
    std::ifstream names(path, std::ios::binary);
    for (std::int64_t n = 0; n < data_file_line && std::getline(names, line); ++n) {
    }
    VOXMESH_RETURN_IF_ERROR(
        check_nrrd_data_files_regular(path, data_file, nrrd_data_files(path, data_file, names)));
  }
  return Status::ok();
}

Status check_nrrd_data(const std::string& path, std::int64_t data_bytes, std::int64_t nvox) {
  std::ifstream in(path, std::ios::binary);
  std::string line, encoding = "raw", data_file;
  std::int64_t byte_skip = 0;
  bool attached_end = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      attached_end = true;
      break;
    }
    const std::size_t colon = line.find(':');
    if (line[0] == '#' || colon == std::string::npos || line.find(":=") != std::string::npos)
      continue;
    const std::string key = trim(line.substr(0, colon));
    const std::string value = trim(line.substr(colon + 1));
    if (key == "encoding") encoding = to_lower(value);
    if (key == "byte skip" || key == "byteskip") byte_skip = std::atoll(value.c_str());
    if (key == "data file" || key == "datafile") {
      data_file = value;
      if (value.compare(0, 4, "LIST") == 0) break;  // file names to the end
    }
  }
  const bool text = encoding == "ascii" || encoding == "text" || encoding == "txt";
  std::error_code ec;
  std::int64_t available = 0;
  if (!data_file.empty()) {
    const std::vector<fs::path> files = nrrd_data_files(path, data_file, in);
    VOXMESH_RETURN_IF_ERROR(check_nrrd_data_files_regular(path, data_file, files));
    if (text) {
      // Detached text data goes through the same fscanf as attached data.
      for (const fs::path& file : files) {
        std::ifstream data(file, std::ios::binary);
        if (data) VOXMESH_RETURN_IF_ERROR(check_text_values(printable(file.string()), data));
      }
    }
    // Slice lists and patterns: teem checks each file's size itself; a negative byte
    // skip counts from the end of the file (its size then says nothing here).
    if (data_file.find(' ') != std::string::npos || data_file.compare(0, 4, "LIST") == 0 ||
        byte_skip < 0)
      return Status::ok();
    const fs::path p(data_file);
    const fs::path file = p.is_absolute() ? p : fs::path(path).parent_path() / p;
    const auto size = fs::file_size(file, ec);
    if (ec) return Status::ok();  // teem reports the missing file
    available = static_cast<std::int64_t>(size) - byte_skip;
  } else {
    if (!attached_end || byte_skip < 0) return Status::ok();
    const std::int64_t start = static_cast<std::int64_t>(in.tellg());
    const auto size = fs::file_size(path, ec);
    if (ec || start < 0) return Status::ok();
    available = static_cast<std::int64_t>(size) - start - byte_skip;
  }
  available = std::max<std::int64_t>(available, 0);
  // The fewest bytes that can hold the voxels in each encoding: raw 1:1, hex two
  // digits a byte, text a digit and a separator a voxel, gzip at most 1032:1 (deflate's
  // limit). bzip2 has no useful bound and is left to teem.
  std::int64_t need = -1;
  if (encoding == "raw") need = data_bytes;
  if (encoding == "hex") need = 2 * data_bytes;
  if (encoding == "ascii" || encoding == "text" || encoding == "txt") need = 2 * nvox - 1;
  if (encoding == "gzip" || encoding == "gz") need = data_bytes / 1032;
  if (need >= 0 && available < need) return truncated(path, need, available);
  if (data_file.empty() && text) return check_text_values(path, in);
  return Status::ok();
}

Status check_meta_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  // The header ends with ElementDataFile; a binary file without one ends the scan at
  // the first NUL-free 64 KiB, enough for any real header.
  std::int64_t scanned = 0;
  while (scanned < (1 << 16) && std::getline(in, line)) {
    scanned += static_cast<std::int64_t>(line.size()) + 1;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq));
    if (key == "ElementDataFile") break;
    const std::string value = trim(line.substr(eq + 1));
    if (key == "ElementType" && (value == "MET_STRING" || value == "MET_ASCII_CHAR")) {
      // MetaIO converts text voxels of these types with sprintf into a buffer sized for
      // the element (found by the fuzzer: heap overflow); not label types anyway.
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path + ": ElementType " + value + " is not a numeric voxel type");
    }
    if (key != "NDims") continue;
    std::int64_t n = 0;
    if (!parse_integer(value, &n) || n < 1 || n > 10) {
      return Status::error(ErrorCode::kCorruptFile, path + ": NDims = \"" + printable(value) +
                                                        "\" is not a dimension count 1..10");
    }
  }
  return Status::ok();
}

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
  std::vector<std::int64_t> dims;
  std::string compressed_size;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key == "CompressedData") compressed = to_lower(value) == "true";
    if (key == "HeaderSize") header_size = std::atoll(value.c_str());
    if (key == "DimSize") dims = integers_of(value);
    if (key == "CompressedDataSize") compressed_size = value;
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
    if (data_file.compare(0, 4, "LIST") == 0 || data_file.find('%') != std::string::npos) {
      return check_meta_slices(path, data_file, in, dims, compressed, data_bytes);
    }
    const fs::path p(data_file);
    data = (p.is_absolute() ? p : fs::path(path).parent_path() / p).string();
    // The error_code form: a name too long for the file system made fs::exists throw
    // out of the reader (found by the fuzzer); it is a missing file.
    std::error_code exists_ec;
    if (!fs::exists(data, exists_ec)) {
      return Status::error(ErrorCode::kCorruptFile, "the voxel data file " + printable(data) +
                                                        " named by " + path + " is missing");
    }
    if (header_size > 0) start = header_size;
  }
  std::error_code ec;
  const std::int64_t size = static_cast<std::int64_t>(fs::file_size(data, ec));
  if (ec) {
    return Status::error(ErrorCode::kCorruptFile,
                         "cannot open " + printable(data) + ": " + ec.message());
  }
  if (compressed) {
    // MetaIO allocates CompressedDataSize bytes before reading them (found by the
    // fuzzer: -266 and 1e9 asked for 2^64 bytes and 1 GB): it must be a byte count
    // the file holds.
    if (!compressed_size.empty()) {
      std::int64_t n = 0;
      if (!parse_integer(compressed_size, &n) || n <= 0) {
        return Status::error(ErrorCode::kCorruptFile, path + ": CompressedDataSize = \"" +
                                                          printable(compressed_size) +
                                                          "\" is not a positive byte count");
      }
      if (n > size - start) return truncated(path, n, std::max<std::int64_t>(0, size - start));
    }
    auto have = inflated_size(data, start);
    if (!have) return have.status();
    if (*have < data_bytes) return truncated(path, data_bytes, *have);
    return Status::ok();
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
