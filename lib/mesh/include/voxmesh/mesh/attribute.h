// Named per-node and per-cell arrays carried by a Mesh: parametric coordinates and
// surface tags of templates, a solver's potential, partition owners and global ids,
// the unshifted positions of a node-shifted mesh.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxmesh::mesh {

enum class AttributeType : std::uint8_t { kFloat64, kInt32 };

// One array: `components` values per entity (1: scalar, 3: vector, ...), entity-major:
// value (entity e, component k) at [e * components + k]. Exactly one of `real` and
// `integer` holds the values, chosen by `type`.
struct Attribute {
  std::string name;
  AttributeType type = AttributeType::kFloat64;
  int components = 1;
  std::vector<double> real;
  std::vector<std::int32_t> integer;

  std::int64_t size() const {
    return static_cast<std::int64_t>(type == AttributeType::kFloat64 ? real.size()
                                                                     : integer.size());
  }
  // Entities covered; size() / components.
  std::int64_t count() const { return components > 0 ? size() / components : 0; }

  static Attribute float64(std::string name, int components, std::vector<double> values);
  static Attribute int32(std::string name, int components, std::vector<std::int32_t> values);
};

const char* attribute_type_name(AttributeType t);

// Attributes of one entity kind (nodes or cells), in insertion order; names are unique.
class AttributeSet {
 public:
  // Adds `a` or replaces the attribute of the same name.
  void set(Attribute a);
  const Attribute* find(const std::string& name) const;
  Attribute* find(const std::string& name);
  bool remove(const std::string& name);
  void clear() { items_.clear(); }
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Attribute>& items() const { return items_; }
  std::vector<Attribute>& items() { return items_; }
  auto begin() const { return items_.begin(); }
  auto end() const { return items_.end(); }

 private:
  std::vector<Attribute> items_;
};

}  // namespace voxmesh::mesh
