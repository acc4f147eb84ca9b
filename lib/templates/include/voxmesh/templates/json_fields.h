// Reading template files: typed access to JSON keys whose errors name the key by its path
// in the file ("medial_meniscus.json: r_inner[2]: expected a number, got a string"), so
// every schema error has its own clear message. All functions return kInvalidArgument.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"

namespace voxmesh::templates {

// A position in a template file: the file name (for messages) and the key path inside it.
struct JsonPath {
  std::string file;  // "" for in-memory documents
  std::string key;   // "frame.axes[1]"; "" for the root

  JsonPath child(const std::string& key_name) const;
  JsonPath index(std::size_t i) const;
  // "FILE: KEY: " (parts left out when empty), for message prefixes.
  std::string prefix() const;
};

// The JSON document of a template file. kFileNotFound (no such regular file, or
// unreadable), kCorruptFile ("not valid JSON at line L, column C: ...").
Result<nlohmann::json> read_json_file(const std::string& path);

// The JSON type's name as a user reads it: "a number", "a string", "an array", ...
std::string json_type_phrase(const nlohmann::json& value);

// `object[key]`, which must exist ("missing key 'r_inner'").
Result<const nlohmann::json*> require_key(const nlohmann::json& object, const JsonPath& at,
                                          const std::string& key);
// Keys of `object` not in `known` give "unknown key 'X'" (catches typos such as
// "r_iner"); keys starting with '_' or named "provenance" / "comment" are always allowed.
Status check_known_keys(const nlohmann::json& object, const JsonPath& at,
                        const std::vector<std::string>& known);

Result<double> get_number(const nlohmann::json& object, const JsonPath& at, const std::string& key);
// As get_number, or `fallback` when the key is absent.
Result<double> get_number_or(const nlohmann::json& object, const JsonPath& at,
                             const std::string& key, double fallback);
Result<std::string> get_string(const nlohmann::json& object, const JsonPath& at,
                               const std::string& key);
Result<int> get_integer(const nlohmann::json& object, const JsonPath& at, const std::string& key);
// An array of exactly N numbers.
template <std::size_t N>
Result<std::array<double, N>> get_numbers(const nlohmann::json& object, const JsonPath& at,
                                          const std::string& key);
// An array of numbers of any length >= min_size.
Result<std::vector<double>> get_number_list(const nlohmann::json& object, const JsonPath& at,
                                            const std::string& key, std::size_t min_size = 0);

}  // namespace voxmesh::templates
