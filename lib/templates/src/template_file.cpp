#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "voxmesh/templates/template.h"

namespace voxmesh::templates {

namespace {

Status invalid(const JsonPath& at, const std::string& what) {
  return Status::error(ErrorCode::kInvalidArgument, at.prefix() + what);
}

// The keys every template object has besides its type's own.
const std::vector<std::string> kCommonKeys = {"schema", "type", "name", "label"};

// One row per template type: the "type" name and its parser. Adding a type: one row here
// plus the type's params_type_name / make_params_shape / params_to_json overloads (next to
// its parameter struct) and its alternative in TemplateParams.
using TypeParser = Result<TemplateParams> (*)(const nlohmann::json& object, const JsonPath& at,
                                              const std::string& base_dir);
struct TypeEntry {
  const char* name;
  TypeParser parse;
};

template <class P, Result<P> (*Parse)(const nlohmann::json&, const JsonPath&,
                                      const std::vector<std::string>&)>
Result<TemplateParams> parse_as(const nlohmann::json& object, const JsonPath& at,
                                const std::string& /*base_dir*/) {
  auto p = Parse(object, at, kCommonKeys);
  if (!p) return p.status();
  return TemplateParams(std::move(*p));
}

// Bones and cartilage (bones.h, cartilage.h) check the common keys themselves.
template <class P, Result<P> (*Parse)(const nlohmann::json&, const JsonPath&, const std::string&)>
Result<TemplateParams> parse_in_dir(const nlohmann::json& object, const JsonPath& at,
                                    const std::string& base_dir) {
  auto p = Parse(object, at, base_dir);
  if (!p) return p.status();
  return TemplateParams(std::move(*p));
}
template <class P, Result<P> (*Parse)(const nlohmann::json&, const JsonPath&)>
Result<TemplateParams> parse_plain(const nlohmann::json& object, const JsonPath& at,
                                   const std::string& /*base_dir*/) {
  auto p = Parse(object, at);
  if (!p) return p.status();
  return TemplateParams(std::move(*p));
}
// For types whose parser resolves files relative to the template (cartilage: its bone).
template <class P, Result<P> (*Parse)(const nlohmann::json&, const JsonPath&,
                                      const std::vector<std::string>&, const std::string&)>
Result<TemplateParams> parse_as_with_dir(const nlohmann::json& object, const JsonPath& at,
                                         const std::string& base_dir) {
  auto p = Parse(object, at, kCommonKeys, base_dir);
  if (!p) return p.status();
  return TemplateParams(std::move(*p));
}

const TypeEntry kTypes[] = {
    {"meniscus", &parse_as<MeniscusParams, &parse_meniscus>},
    {"femur", &parse_plain<FemurParams, &parse_femur>},
    {"tibia", &parse_plain<TibiaParams, &parse_tibia>},
    {"femoral_cartilage", &parse_in_dir<FemoralCartilageParams, &parse_femoral_cartilage>},
    {"tibial_cartilage", &parse_in_dir<TibialCartilageParams, &parse_tibial_cartilage>},
};

std::string known_type_list() {
  std::string s;
  for (const auto& e : kTypes) s += (s.empty() ? "" : ", ") + std::string("\"") + e.name + "\"";
  return s + ", \"knee\"";
}

Status check_schema(const nlohmann::json& object, const JsonPath& at) {
  if (!object.is_object()) {
    return invalid(at, "expected a template object, got " + json_type_phrase(object));
  }
  auto it = object.find("schema");
  if (it == object.end()) {
    return invalid(
        at, std::string("missing key 'schema' (expected \"schema\": \"") + kTemplateSchema + "\")");
  }
  if (!it->is_string() || it->get<std::string>() != kTemplateSchema) {
    return invalid(at.child("schema"), std::string("expected \"") + kTemplateSchema + "\", got " +
                                           (it->is_string() ? "\"" + it->get<std::string>() + "\""
                                                            : json_type_phrase(*it)));
  }
  return Status::ok();
}

Status check_name(const std::string& name, const JsonPath& at) {
  if (name.empty() || name.size() > 64) {
    return invalid(at, "expected 1 to 64 characters, got " + std::to_string(name.size()));
  }
  for (unsigned char c : name) {
    if (c < 0x21 || c > 0x7e) {
      return invalid(at, "'" + name + "' has a character that is not printable ASCII (or a space)");
    }
  }
  return Status::ok();
}

Result<std::vector<Template>> read_templates_impl(const std::string& path, bool allow_knee);

Result<std::vector<Template>> read_knee(const nlohmann::json& root, const JsonPath& at,
                                        const std::string& path) {
  VOXMESH_RETURN_IF_ERROR(check_known_keys(root, at, {"schema", "type", "name", "templates"}));
  auto name = get_string(root, at, "name");
  if (!name) return name.status();
  VOXMESH_RETURN_IF_ERROR(check_name(*name, at.child("name")));
  auto list = require_key(root, at, "templates");
  if (!list) return list.status();
  const JsonPath list_at = at.child("templates");
  if (!(*list)->is_array() || (*list)->empty()) {
    return invalid(list_at, "expected a non-empty array of template file paths or objects, got " +
                                json_type_phrase(**list));
  }
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  std::vector<Template> out;
  std::map<std::string, std::size_t> names;
  std::map<Label, std::size_t> labels;
  for (std::size_t i = 0; i < (*list)->size(); ++i) {
    const nlohmann::json& entry = (**list)[i];
    const JsonPath entry_at = list_at.index(i);
    std::vector<Template> got;
    if (entry.is_string()) {
      const std::filesystem::path rel(entry.get<std::string>());
      const std::string sub =
          rel.is_absolute() ? rel.string() : (std::filesystem::path(base_dir) / rel).string();
      auto r = read_templates_impl(sub, false);
      if (!r) {
        return Status::error(r.status().code(), entry_at.prefix() + r.status().message());
      }
      got = std::move(*r);
    } else if (entry.is_object()) {
      // Inline entries share the knee file's schema.
      nlohmann::json obj = entry;
      if (obj.find("schema") == obj.end()) obj["schema"] = kTemplateSchema;
      auto t = parse_template(obj, entry_at, base_dir);
      if (!t) return t.status();
      t->source_path = path;
      got.push_back(std::move(*t));
    } else {
      return invalid(entry_at,
                     "expected a template file path or object, got " + json_type_phrase(entry));
    }
    for (auto& t : got) {
      if (auto n = names.find(t.name); n != names.end()) {
        return invalid(entry_at, "duplicate template name '" + t.name + "' (also templates[" +
                                     std::to_string(n->second) + "])");
      }
      if (auto l = labels.find(t.label); l != labels.end()) {
        return invalid(entry_at, "duplicate label " + std::to_string(t.label) + " of '" + t.name +
                                     "' (also templates[" + std::to_string(l->second) + "])");
      }
      names[t.name] = i;
      labels[t.label] = i;
      out.push_back(std::move(t));
    }
  }
  return out;
}

Result<std::vector<Template>> read_templates_impl(const std::string& path, bool allow_knee) {
  auto root = read_json_file(path);
  if (!root) return root.status();
  const JsonPath at{path, ""};
  VOXMESH_RETURN_IF_ERROR(check_schema(*root, at));
  auto type = get_string(*root, at, "type");
  if (!type) return type.status();
  if (*type == "knee") {
    if (!allow_knee) {
      return invalid(at.child("type"), "a knee file cannot list another knee file");
    }
    return read_knee(*root, at, path);
  }
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  auto t = parse_template(*root, at, base_dir);
  if (!t) return t.status();
  t->source_path = path;
  std::vector<Template> out;
  out.push_back(std::move(*t));
  return out;
}

}  // namespace

// ---- meniscus keys ----

Result<MeniscusParams> parse_meniscus(const nlohmann::json& object, const JsonPath& at,
                                      const std::vector<std::string>& known) {
  std::vector<std::string> keys = known;
  keys.insert(keys.end(),
              {"side", "angle_deg", "r_inner", "r_outer", "h_inner", "h_outer", "frame"});
  VOXMESH_RETURN_IF_ERROR(check_known_keys(object, at, keys));
  MeniscusParams m;
  auto side = get_string(object, at, "side");
  if (!side) return side.status();
  if (*side == "medial") {
    m.side = MeniscusParams::Side::kMedial;
  } else if (*side == "lateral") {
    m.side = MeniscusParams::Side::kLateral;
  } else {
    return invalid(at.child("side"), "expected \"medial\" or \"lateral\", got \"" + *side + "\"");
  }
  auto angle = get_number(object, at, "angle_deg");
  if (!angle) return angle.status();
  m.angle_deg = *angle;
  std::array<std::pair<const char*, std::array<double, 3>*>, 4> quads = {{{"r_inner", &m.r_inner},
                                                                          {"r_outer", &m.r_outer},
                                                                          {"h_inner", &m.h_inner},
                                                                          {"h_outer", &m.h_outer}}};
  for (auto& [key, dst] : quads) {
    auto q = get_numbers<3>(object, at, key);
    if (!q) return q.status();
    *dst = *q;
  }
  auto frame_json = require_key(object, at, "frame");
  if (!frame_json) return frame_json.status();
  auto frame = parse_frame(**frame_json, at.child("frame"));
  if (!frame) return frame.status();
  m.frame = *frame;
  if (auto s = m.validate(); !s) {
    // The message names the key(s) and the angle.
    return Status::error(ErrorCode::kInvalidArgument,
                         at.prefix() + "degenerate meniscus: " + s.message());
  }
  return m;
}

nlohmann::json params_to_json(const MeniscusParams& m) {
  auto arr = [](const std::array<double, 3>& q) {
    return nlohmann::json::array({q[0], q[1], q[2]});
  };
  nlohmann::json j;
  j["side"] = m.side == MeniscusParams::Side::kMedial ? "medial" : "lateral";
  j["angle_deg"] = m.angle_deg;
  j["r_inner"] = arr(m.r_inner);
  j["r_outer"] = arr(m.r_outer);
  j["h_inner"] = arr(m.h_inner);
  j["h_outer"] = arr(m.h_outer);
  j["frame"] = frame_to_json(m.frame);
  return j;
}

// ---- generic ----

const char* template_type_name(const TemplateParams& params) {
  return std::visit([](const auto& p) { return params_type_name(p); }, params);
}

Result<Template> parse_template(const nlohmann::json& object, const JsonPath& at,
                                const std::string& base_dir) {
  VOXMESH_RETURN_IF_ERROR(check_schema(object, at));
  auto type = get_string(object, at, "type");
  if (!type) return type.status();
  const TypeEntry* entry = nullptr;
  for (const auto& e : kTypes) {
    if (*type == e.name) entry = &e;
  }
  if (entry == nullptr) {
    if (*type == "knee") {
      return invalid(at.child("type"), "a knee file cannot be an entry of a knee file");
    }
    return invalid(at.child("type"),
                   "unknown template type \"" + *type + "\" (known: " + known_type_list() + ")");
  }
  Template t;
  auto name = get_string(object, at, "name");
  if (!name) return name.status();
  VOXMESH_RETURN_IF_ERROR(check_name(*name, at.child("name")));
  t.name = *name;
  auto label = get_integer(object, at, "label");
  if (!label) return label.status();
  if (*label < 1 || *label > kMaxLabel) {
    return invalid(at.child("label"),
                   "expected a label in 1..65535, got " + std::to_string(*label));
  }
  t.label = static_cast<Label>(*label);
  auto params = entry->parse(object, at, base_dir);
  if (!params) return params.status();
  t.params = std::move(*params);
  if (auto p = object.find("provenance"); p != object.end()) {
    if (!p->is_object()) {
      return invalid(at.child("provenance"), "expected an object, got " + json_type_phrase(*p));
    }
    t.provenance = *p;
  }
  return t;
}

Result<std::vector<Template>> read_templates(const std::string& path) {
  return read_templates_impl(path, true);
}

nlohmann::json template_to_json(const Template& t) {
  nlohmann::json j;
  j["schema"] = kTemplateSchema;
  j["type"] = template_type_name(t.params);
  j["name"] = t.name;
  j["label"] = t.label;
  const nlohmann::json p = std::visit([](const auto& x) { return params_to_json(x); }, t.params);
  for (auto it = p.begin(); it != p.end(); ++it) j[it.key()] = it.value();
  j["provenance"] = t.provenance;
  return j;
}

std::unique_ptr<Shape> make_shape(const Template& t) {
  return std::visit([](const auto& p) { return make_params_shape(p); }, t.params);
}

}  // namespace voxmesh::templates
