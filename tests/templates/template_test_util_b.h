// Helpers of the bone and cartilage tests: the checked-in default templates.
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace voxmesh::templates::testing_b {

inline std::string templates_dir() { return std::string(VOXMESH_TEST_DATA) + "/../../templates"; }

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return nlohmann::json::parse(ss.str());
}

inline nlohmann::json default_json(const std::string& stem) {
  return read_json(templates_dir() + "/" + stem + ".json");
}

}  // namespace voxmesh::templates::testing_b
