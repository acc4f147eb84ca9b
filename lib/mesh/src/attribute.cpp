#include "voxmesh/mesh/attribute.h"

#include <algorithm>
#include <utility>

namespace voxmesh::mesh {

Attribute Attribute::float64(std::string name, int components, std::vector<double> values) {
  Attribute a;
  a.name = std::move(name);
  a.type = AttributeType::kFloat64;
  a.components = components;
  a.real = std::move(values);
  return a;
}

Attribute Attribute::int32(std::string name, int components, std::vector<std::int32_t> values) {
  Attribute a;
  a.name = std::move(name);
  a.type = AttributeType::kInt32;
  a.components = components;
  a.integer = std::move(values);
  return a;
}

const char* attribute_type_name(AttributeType t) {
  return t == AttributeType::kFloat64 ? "float64" : "int32";
}

void AttributeSet::set(Attribute a) {
  if (Attribute* old = find(a.name)) {
    *old = std::move(a);
  } else {
    items_.push_back(std::move(a));
  }
}

const Attribute* AttributeSet::find(const std::string& name) const {
  auto it = std::find_if(items_.begin(), items_.end(),
                         [&](const Attribute& a) { return a.name == name; });
  return it == items_.end() ? nullptr : &*it;
}

Attribute* AttributeSet::find(const std::string& name) {
  auto it = std::find_if(items_.begin(), items_.end(),
                         [&](const Attribute& a) { return a.name == name; });
  return it == items_.end() ? nullptr : &*it;
}

bool AttributeSet::remove(const std::string& name) {
  auto it = std::find_if(items_.begin(), items_.end(),
                         [&](const Attribute& a) { return a.name == name; });
  if (it == items_.end()) return false;
  items_.erase(it);
  return true;
}

}  // namespace voxmesh::mesh
