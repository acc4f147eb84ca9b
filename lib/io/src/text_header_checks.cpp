#include "text_header_checks.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "image_format.h"

namespace voxmesh::io::detail {

namespace {

namespace fs = std::filesystem;

std::string trim(const std::string& t) {
  const std::size_t b = t.find_first_not_of(" \t\r\n");
  const std::size_t e = t.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
}

// The first token of `value` that parses completely as a number that is not finite
// ("nan", "inf", "1e999"), or empty.
std::string non_finite_token(const std::string& value) {
  std::string token;
  auto check = [&](std::string* bad) {
    if (token.empty()) return;
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() && *end == '\0' && !std::isfinite(v) && bad->empty()) *bad = token;
    token.clear();
  };
  std::string bad;
  for (char c : value) {
    if (c == ' ' || c == '\t' || c == '(' || c == ')' || c == ',' || c == '\r') {
      check(&bad);
    } else {
      token += c;
    }
  }
  check(&bad);
  return bad;
}

Status non_finite(const std::string& path, const char* kind, const std::string& field,
                  const std::string& token) {
  return Status::error(ErrorCode::kInvalidGeometry,
                       path + ": " + kind + " header field \"" + field + "\" holds " + token +
                           ": spacing, direction and origin values must be finite");
}

// NRRD header lines up to the blank line that ends an attached header (or EOF for a
// detached one). `data_start` is the byte where attached data begins (-1: no blank line).
struct NrrdHeader {
  std::vector<std::pair<std::string, std::string>> fields;  // lower-case field, value
  std::int64_t data_start = -1;
  bool valid = false;
};

NrrdHeader read_nrrd_header(const std::string& path) {
  NrrdHeader h;
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.compare(0, 4, "NRRD") != 0) return h;
  h.valid = true;
  // Headers are small; a binary file named .nrrd must not make us read it all as lines.
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      h.data_start = static_cast<std::int64_t>(in.tellg());
      break;
    }
    if (line[0] == '#') continue;
    const std::size_t colon = line.find(": ");
    if (colon == std::string::npos || line.compare(colon, 3, ":=") == 0) continue;
    if (colon > 0 && line[colon - 1] == ':') continue;  // "key:=value" pairs
    h.fields.emplace_back(to_lower(trim(line.substr(0, colon))), trim(line.substr(colon + 2)));
  }
  return h;
}

}  // namespace

Status check_nrrd_header_numbers(const std::string& path) {
  const NrrdHeader h = read_nrrd_header(path);
  if (!h.valid) return Status::ok();
  for (const auto& [field, value] : h.fields) {
    if (field != "space directions" && field != "space origin" && field != "spacings" &&
        field != "thicknesses" && field != "axis mins" && field != "axismins" &&
        field != "axis maxs" && field != "axismaxs" && field != "measurement frame") {
      continue;
    }
    const std::string bad = non_finite_token(value);
    if (!bad.empty()) return non_finite(path, "NRRD", field, bad);
  }
  return Status::ok();
}

Status check_meta_header_numbers(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  static const char* kKeys[] = {"ElementSpacing", "ElementSize", "Offset",
                                "Origin",         "Position",    "TransformMatrix",
                                "Rotation",       "Orientation", "CenterOfRotation"};
  for (int n = 0; n < 1000 && std::getline(in, line); ++n) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq));
    if (key == "ElementDataFile") break;  // the last header line
    for (const char* k : kKeys) {
      if (key != k) continue;
      const std::string bad = non_finite_token(line.substr(eq + 1));
      if (!bad.empty()) return non_finite(path, "MetaImage", key, bad);
    }
  }
  return Status::ok();
}

}  // namespace voxmesh::io::detail
