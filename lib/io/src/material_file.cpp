#include "voxmesh/io/material_file.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace voxmesh::io {

Result<std::map<Label, int>> read_material_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(ErrorCode::kFileNotFound, "cannot open material file " + path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(buffer.str(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("e_max") || !j["e_max"].is_object()) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + ": expected JSON {\"e_max\": {\"LABEL\": voxels, ...}}");
  }
  std::map<Label, int> out;
  for (const auto& [key, value] : j["e_max"].items()) {
    if (key.empty() || key.size() > 5 || key.find_first_not_of("0123456789") != std::string::npos ||
        std::stol(key) < 1 || std::stol(key) > kMaxLabel) {
      return Status::error(ErrorCode::kCorruptFile,
                           path + ": '" + key + "' is not a tissue label (1..65535)");
    }
    if (!value.is_number_integer() || value.get<std::int64_t>() < 1 ||
        value.get<std::int64_t>() > (1 << 20)) {
      return Status::error(ErrorCode::kCorruptFile, path + ": label " + key +
                                                        ": e_max must be an integer number of "
                                                        "voxels, 1 .. 1048576");
    }
    out[static_cast<Label>(std::stol(key))] = static_cast<int>(value.get<std::int64_t>());
  }
  return out;
}

}  // namespace voxmesh::io
