#include "voxmesh/templates/json_fields.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace voxmesh::templates {

namespace {

Status key_error(const JsonPath& at, const std::string& what) {
  return Status::error(ErrorCode::kInvalidArgument, at.prefix() + what);
}

Result<double> as_number(const nlohmann::json& value, const JsonPath& at) {
  if (!value.is_number()) {
    return key_error(at, "expected a number, got " + json_type_phrase(value));
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) return key_error(at, "not a finite number");
  return x;
}

}  // namespace

JsonPath JsonPath::child(const std::string& key_name) const {
  return {file, key.empty() ? key_name : key + "." + key_name};
}

JsonPath JsonPath::index(std::size_t i) const {
  return {file, key + "[" + std::to_string(i) + "]"};
}

std::string JsonPath::prefix() const {
  std::string p;
  if (!file.empty()) p += file + ": ";
  if (!key.empty()) p += key + ": ";
  return p;
}

std::string json_type_phrase(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::object:
      return "an object";
    case nlohmann::json::value_t::array:
      return "an array";
    case nlohmann::json::value_t::string:
      return "a string";
    case nlohmann::json::value_t::boolean:
      return "a boolean";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

Result<const nlohmann::json*> require_key(const nlohmann::json& object, const JsonPath& at,
                                          const std::string& key) {
  if (!object.is_object()) {
    return key_error(at, "expected an object, got " + json_type_phrase(object));
  }
  auto it = object.find(key);
  if (it == object.end()) return key_error(at, "missing key '" + key + "'");
  return &*it;
}

Status check_known_keys(const nlohmann::json& object, const JsonPath& at,
                        const std::vector<std::string>& known) {
  if (!object.is_object()) {
    return key_error(at, "expected an object, got " + json_type_phrase(object));
  }
  for (auto it = object.begin(); it != object.end(); ++it) {
    const std::string& k = it.key();
    if (!k.empty() && k[0] == '_') continue;
    if (k == "provenance" || k == "comment") continue;
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      return key_error(at, "unknown key '" + k + "'");
    }
  }
  return Status::ok();
}

Result<double> get_number(const nlohmann::json& object, const JsonPath& at,
                          const std::string& key) {
  auto v = require_key(object, at, key);
  if (!v) return v.status();
  return as_number(**v, at.child(key));
}

Result<double> get_number_or(const nlohmann::json& object, const JsonPath& at,
                             const std::string& key, double fallback) {
  if (object.is_object() && object.find(key) == object.end()) return fallback;
  return get_number(object, at, key);
}

Result<std::string> get_string(const nlohmann::json& object, const JsonPath& at,
                               const std::string& key) {
  auto v = require_key(object, at, key);
  if (!v) return v.status();
  if (!(*v)->is_string()) {
    return key_error(at.child(key), "expected a string, got " + json_type_phrase(**v));
  }
  return (*v)->get<std::string>();
}

Result<int> get_integer(const nlohmann::json& object, const JsonPath& at, const std::string& key) {
  auto x = get_number(object, at, key);
  if (!x) return x.status();
  if (*x != std::floor(*x) || std::fabs(*x) > 2147483647.0) {
    return key_error(at.child(key), "expected an integer, got " + std::to_string(*x));
  }
  return static_cast<int>(*x);
}

Result<std::vector<double>> get_number_list(const nlohmann::json& object, const JsonPath& at,
                                            const std::string& key, std::size_t min_size) {
  auto v = require_key(object, at, key);
  if (!v) return v.status();
  const JsonPath here = at.child(key);
  if (!(*v)->is_array()) {
    return key_error(here, "expected an array of numbers, got " + json_type_phrase(**v));
  }
  if ((*v)->size() < min_size) {
    return key_error(here, "expected at least " + std::to_string(min_size) + " numbers, got " +
                               std::to_string((*v)->size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < (*v)->size(); ++i) {
    auto x = as_number((**v)[i], here.index(i));
    if (!x) return x.status();
    out.push_back(*x);
  }
  return out;
}

Result<nlohmann::json> read_json_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Status::error(ErrorCode::kFileNotFound,
                         path + ": cannot open template file (no such regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(ErrorCode::kFileNotFound, path + ": cannot open template file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Line and column of the byte the parser stopped at (e.byte is 1-based).
    std::size_t line = 1, column = 1;
    const std::size_t stop = e.byte == 0 ? 0 : std::min<std::size_t>(e.byte - 1, text.size());
    for (std::size_t i = 0; i < stop; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    // nlohmann's message: "[json.exception.parse_error.101] parse error at line 3, column 5:
    // syntax error while parsing ..."; keep the part after the last ": " prefix tag.
    const auto colon = what.find("syntax error");
    if (colon != std::string::npos) what = what.substr(colon);
    return Status::error(ErrorCode::kCorruptFile, path + ": not valid JSON at line " +
                                                      std::to_string(line) + ", column " +
                                                      std::to_string(column) + ": " + what);
  }
}

template <std::size_t N>
Result<std::array<double, N>> get_numbers(const nlohmann::json& object, const JsonPath& at,
                                          const std::string& key) {
  auto v = require_key(object, at, key);
  if (!v) return v.status();
  const JsonPath here = at.child(key);
  if (!(*v)->is_array() || (*v)->size() != N) {
    return key_error(
        here, "expected an array of " + std::to_string(N) + " numbers, got " +
                  ((*v)->is_array() ? "an array of " + std::to_string((*v)->size()) + " values"
                                    : json_type_phrase(**v)));
  }
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    auto x = as_number((**v)[i], here.index(i));
    if (!x) return x.status();
    out[i] = *x;
  }
  return out;
}

template Result<std::array<double, 2>> get_numbers<2>(const nlohmann::json&, const JsonPath&,
                                                      const std::string&);
template Result<std::array<double, 3>> get_numbers<3>(const nlohmann::json&, const JsonPath&,
                                                      const std::string&);
template Result<std::array<double, 4>> get_numbers<4>(const nlohmann::json&, const JsonPath&,
                                                      const std::string&);

}  // namespace voxmesh::templates
