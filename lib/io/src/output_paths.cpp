#include "voxmesh/io/output_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

namespace voxmesh::io {

namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string trim(const std::string& t) {
  const std::size_t b = t.find_first_not_of(" \t\r");
  const std::size_t e = t.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

// The value of the first "key<sep>value" line of a text header (at most 64 KiB read:
// headers are small, and a binary file must not be scanned whole).
std::optional<std::string> header_value(const std::string& path, const std::string& key, char sep) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::size_t read = 0;
  while (read < (1u << 16) && std::getline(in, line)) {
    read += line.size() + 1;
    const std::size_t at = line.find(sep);
    if (at == std::string::npos) continue;
    if (lower(trim(line.substr(0, at))) == key) return trim(line.substr(at + 1));
  }
  return std::nullopt;
}

// A data file named by a detached header, relative to the header's directory.
void add_named_data_file(const std::string& header, const std::optional<std::string>& name,
                         std::vector<std::string>& files) {
  if (!name || name->empty() || *name == "LOCAL" || name->compare(0, 4, "LIST") == 0 ||
      name->find('%') != std::string::npos || name->find(' ') != std::string::npos) {
    return;
  }
  const fs::path p(*name);
  files.push_back((p.is_absolute() ? p : fs::path(header).parent_path() / p).string());
}

// Identity of an existing file (through symlinks), or nullopt.
std::optional<std::pair<dev_t, ino_t>> file_id(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return std::make_pair(st.st_dev, st.st_ino);
}

// Absolute, symlink-resolved spelling of a path that may not exist yet.
std::string absolute_spelling(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? path : p.lexically_normal().string();
}

bool same_file(const std::string& a, const std::string& b) {
  const auto ia = file_id(a);
  const auto ib = file_id(b);
  if (ia && ib) return *ia == *ib;
  if (ia || ib) return false;
  return absolute_spelling(a) == absolute_spelling(b);
}

}  // namespace

std::vector<std::string> input_files(const std::string& path) {
  std::vector<std::string> files{path};
  const std::string l = lower(path);
  auto stem = [&](std::size_t ext_size) { return path.substr(0, path.size() - ext_size); };
  if (ends_with(l, ".hdr")) {
    files.push_back(stem(4) + ".img");
    files.push_back(stem(4) + ".img.gz");
    files.push_back(stem(4) + ".IMG");
  } else if (ends_with(l, ".img.gz")) {
    files.push_back(stem(7) + ".hdr");
  } else if (ends_with(l, ".img")) {
    files.push_back(stem(4) + ".hdr");
    files.push_back(stem(4) + ".HDR");
  } else if (ends_with(l, ".mhd") || ends_with(l, ".mha")) {
    add_named_data_file(path, header_value(path, "elementdatafile", '='), files);
  } else if (ends_with(l, ".nhdr") || ends_with(l, ".nrrd")) {
    auto name = header_value(path, "data file", ':');
    if (!name) name = header_value(path, "datafile", ':');
    add_named_data_file(path, name, files);
  }
  return files;
}

Status check_outputs_distinct(const std::vector<NamedPath>& inputs,
                              const std::vector<NamedPath>& outputs) {
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const NamedPath& out = outputs[o];
    if (out.path.empty()) continue;
    for (const NamedPath& in : inputs) {
      if (in.path.empty()) continue;
      for (const std::string& file : input_files(in.path)) {
        if (!same_file(out.path, file)) continue;
        const std::string what = file == in.path
                                     ? "the " + in.option + " " + in.path
                                     : file + ", the data file of the " + in.option + " " + in.path;
        return Status::error(ErrorCode::kInvalidArgument, out.option + " " + out.path +
                                                              " is the same file as " + what +
                                                              "; refusing to overwrite an input");
      }
    }
    for (std::size_t p = 0; p < o; ++p) {
      const NamedPath& other = outputs[p];
      if (other.path.empty() || !same_file(out.path, other.path)) continue;
      return Status::error(
          ErrorCode::kInvalidArgument,
          out.option + " " + out.path + " is the same file as " + other.option + " " + other.path);
    }
  }
  return Status::ok();
}

std::string resolve_output_path(const std::string& path) {
  std::error_code ec;
  if (!fs::is_symlink(path, ec)) return path;
  const fs::path target = fs::canonical(path, ec);
  return ec ? path : target.string();
}

Status check_replaceable(const std::string& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return Status::ok();  // nothing to replace
  if (S_ISLNK(st.st_mode) && ::stat(path.c_str(), &st) != 0) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path +
                                                  ": it is a symlink to a missing file (" +
                                                  std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::error(ErrorCode::kIoError,
                         "cannot write " + path + ": " +
                             (S_ISDIR(st.st_mode) ? "it is a directory" : "not a regular file"));
  }
  // A file nobody may write is a file the user protected: root could replace it, but must
  // not do so silently.
  const bool no_write_bit = (st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0;
  if (no_write_bit || ::access(path.c_str(), W_OK) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": the existing file is " +
                                                  "read-only (mode " + mode +
                                                  "); refusing to replace it");
  }
  return Status::ok();
}

}  // namespace voxmesh::io
