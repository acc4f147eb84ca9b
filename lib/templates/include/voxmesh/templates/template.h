// Template files: one JSON file per template, schema "voxmesh-template/1" (every key is
// documented in templates/README.md), or a knee file listing several. Reading validates
// every key and the shape (errors name the file, the key and the problem).
//
//   {"schema": "voxmesh-template/1", "type": "meniscus", "name": "medial_meniscus",
//    "label": 10, ..., "provenance": {...}}
//   {"schema": "voxmesh-template/1", "type": "knee", "name": "default_right_knee",
//    "templates": ["distal_femur.json", ...]}         (paths relative to the knee file)
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/templates/bones.h"
#include "voxmesh/templates/cartilage.h"
#include "voxmesh/templates/json_fields.h"
#include "voxmesh/templates/meniscus.h"
#include "voxmesh/templates/shape.h"

namespace voxmesh::templates {

inline constexpr const char* kTemplateSchema = "voxmesh-template/1";

// The parameters of one template; the alternatives grow with the template types
// (bones.h and cartilage.h add theirs). Each alternative P comes with the overloads
// params_type_name(const P&), make_params_shape(const P&), params_to_json(const P&) and a
// parser registered in the type table of template_file.cpp (see meniscus.h).
using TemplateParams = std::variant<MeniscusParams, FemurParams, TibiaParams,
                                    FemoralCartilageParams, TibialCartilageParams>;

struct Template {
  std::string name;  // unique within a knee; 1..64 printable characters
  Label label = 0;   // the label it stands for in a segmentation, 1..65535
  TemplateParams params;
  // Where the values came from (free-form object, kept and written back unchanged).
  nlohmann::json provenance = nlohmann::json::object();
  // The file it was read from ("" when built in memory); cartilage resolves its bone
  // relative to it.
  std::string source_path;
};

// "meniscus", ... (the "type" key).
const char* template_type_name(const TemplateParams& params);

// One template object (the root of a template file, or an inline entry of a knee file).
Result<Template> parse_template(const nlohmann::json& object, const JsonPath& at,
                                const std::string& base_dir);
// The templates of a file: one for a template file, the listed ones for a knee file
// (names and labels must be unique across them). Errors: kFileNotFound, kCorruptFile
// (not JSON: the parser's line and column), kInvalidArgument (schema: the key named).
Result<std::vector<Template>> read_templates(const std::string& path);
// The file's JSON (schema, type, name, label, the parameters, provenance); parse_template
// of it gives the same template back.
nlohmann::json template_to_json(const Template& t);

// The solid, in world coordinates (the template's frame applied).
std::unique_ptr<Shape> make_shape(const Template& t);

}  // namespace voxmesh::templates
