#include "voxmesh/io/label_names.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace voxmesh::io {

namespace {

// A decimal label 1..65535 (or 0 when `allow_zero`), the whole of `text`.
bool parse_label(const std::string& text, bool allow_zero, Label& out) {
  if (text.empty() || text.size() > 5 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  const long v = std::stol(text);
  if (v > kMaxLabel || (v == 0 && !allow_zero)) return false;
  out = static_cast<Label>(v);
  return true;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

Status add_name(mesh::LabelNames& names, Label label, const std::string& name,
                const std::string& where, ErrorCode code) {
  if (auto s = mesh::validate_label_name(name); !s) {
    return Status::error(code, where + ": " + s.message());
  }
  if (!names.emplace(label, name).second) {
    return Status::error(code, where + ": label " + std::to_string(label) + " is named twice");
  }
  return Status::ok();
}

Result<mesh::LabelNames> parse_json(const std::string& text, const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    return Status::error(ErrorCode::kCorruptFile,
                         path + ": not a JSON object of label -> name ({\"1\": \"scalp\"})");
  }
  mesh::LabelNames names;
  for (const auto& [key, value] : j.items()) {
    Label label = 0;
    if (!parse_label(key, true, label) || !value.is_string()) {
      return Status::error(ErrorCode::kCorruptFile, path + ": entry \"" + key +
                                                        "\" is not a label 0..65535 with a "
                                                        "string name");
    }
    if (label == kBackground) continue;
    VOXMESH_RETURN_IF_ERROR(add_name(names, label, value.get<std::string>(),
                                     path + ": label " + key, ErrorCode::kCorruptFile));
  }
  return names;
}

// ITK-SNAP: IDX R G B A VIS MSH "LABEL" per line, '#' comments.
Result<mesh::LabelNames> parse_itksnap(const std::string& text, const std::string& path) {
  mesh::LabelNames names;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string where = path + " line " + std::to_string(number);
    const auto open = t.find('"');
    const auto close = open == std::string::npos ? open : t.find('"', open + 1);
    std::istringstream fields(t.substr(0, open));
    std::string idx;
    double value = 0;
    int numbers = 0;
    fields >> idx;
    while (fields >> value) ++numbers;
    Label label = 0;
    if (close == std::string::npos || !parse_label(idx, true, label) || numbers != 6 ||
        !trim(t.substr(close + 1)).empty()) {
      return Status::error(ErrorCode::kCorruptFile,
                           where +
                               ": expected IDX R G B A VIS MSH \"LABEL\" (ITK-SNAP label "
                               "description)");
    }
    if (label == kBackground) continue;
    VOXMESH_RETURN_IF_ERROR(add_name(names, label, t.substr(open + 1, close - open - 1), where,
                                     ErrorCode::kCorruptFile));
  }
  return names;
}

}  // namespace

Result<mesh::LabelNames> parse_label_name_list(const std::string& list) {
  mesh::LabelNames names;
  std::size_t begin = 0;
  while (begin <= list.size()) {
    std::size_t end = list.find(',', begin);
    if (end == std::string::npos) end = list.size();
    const std::string entry = list.substr(begin, end - begin);
    const auto eq = entry.find('=');
    Label label = 0;
    if (eq == std::string::npos || !parse_label(trim(entry.substr(0, eq)), false, label)) {
      return Status::error(
          ErrorCode::kInvalidArgument,
          "--names: expected LABEL=NAME with a label 1..65535, got '" + entry + "'");
    }
    VOXMESH_RETURN_IF_ERROR(add_name(names, label, trim(entry.substr(eq + 1)),
                                     "--names: label " + std::to_string(label),
                                     ErrorCode::kInvalidArgument));
    begin = end + 1;
  }
  return names;
}

Result<mesh::LabelNames> read_label_names(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(ErrorCode::kFileNotFound, "cannot open label table " + path);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return parse_json(text, path);
  return parse_itksnap(text, path);
}

Result<mesh::LabelNames> label_names_from_argument(const std::string& value) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(value, ec)) return read_label_names(value);
  if (value.find('=') != std::string::npos) return parse_label_name_list(value);
  return Status::error(ErrorCode::kFileNotFound,
                       "--names: no label table " + value + " (and not a LABEL=NAME list)");
}

}  // namespace voxmesh::io
