// Gmsh MSH 2.2 and 4.1, ASCII and binary (Gmsh reference manual, "MSH file format").
//
// Labels become physical tags AND elementary (entity) tags, with a $PhysicalNames entry
// each: the label's tissue name (Mesh::label_names, as given), else "label_<n>", so Gmsh, meshio,
// deal.II and DUNE all see the tissue of every cell. Physical groups and entities are per
// (dimension, label): volume cells of label n belong to volume n, triangles and quads of label n to
// surface n (Gmsh keeps one tag space per dimension), so a surface mesh, or a volume mesh with
// labelled boundary faces, is read with the right dimension.
//
// Element tags: 2.2 writes cells in mesh order, tag = cell index + 1. 4.1 writes them
// grouped in entity blocks (label, then type) and numbers them 1..N in that file order:
// meshio reads $ElementData by position in the file and (binary) requires tags 1..N in
// order, so tags that followed the mesh order would misplace element data there.
//
// Attributes: one post-processing view per attribute, $NodeData for point data and
// $ElementData for cell data (the same section layout in 2.2 and 4.1): one string tag
// (the name), one real tag (time 0), integer tags (time step 0, components, count), then
// per entity its tag and the values as doubles (int tag + doubles in binary). Int32
// values are exact as doubles. Attributes are written as they are in any frame: a
// 3-component attribute is not turned with the coordinates.
//
// Node order: Gmsh numbers tets, hexes and pyramids as VTK does (tet (0,0,0) (1,0,0)
// (0,1,0) (0,0,1); hex bottom quad counter-clockwise seen from the top, then the top quad;
// pyramid base counter-clockwise seen from the apex, then the apex). Its prism winds the
// first triangle counter-clockwise seen from the second, VTK's wedge the other way, so
// wedges are written through fe_node_order. The tests check every cell's sign with
// `gmsh -check`, which warns on each negative-volume element.
//
// Binary files are native-endian, marked by the int 1 after the header line (the format's
// own endianness check). In binary 4.1 all counts and tags are size_t (data-size 8).
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mesh_writers.h"

namespace voxmesh::io {
namespace {

using mesh::CellType;

void write_header(OutputFile& out, const char* version, bool binary) {
  out.text("$MeshFormat\n");
  out.text(version);
  out.text(binary ? " 1 8\n" : " 0 8\n");
  if (binary) {
    out.pod(std::int32_t{1});
    out.ch('\n');
  }
  out.text("$EndMeshFormat\n");
}

// A physical group and entity: the cells of one label and one dimension.
struct Entity {
  int dimension;
  Label label;
};

// Entities present, by dimension, then label.
std::vector<Entity> mesh_entities(const mesh::Mesh& m) {
  std::vector<unsigned char> dims(kMaxLabel + 1, 0);  // bit d: label has cells of dimension d
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    dims[m.labels[c]] |= static_cast<unsigned char>(1u << mesh::cell_dimension(m.cell_type(c)));
  }
  std::vector<Entity> out;
  for (int d = 0; d <= 3; ++d) {
    for (std::int64_t l = 0; l <= kMaxLabel; ++l) {
      if (dims[l] & (1u << d)) out.push_back({d, static_cast<Label>(l)});
    }
  }
  return out;
}

void write_physical_names(OutputFile& out, const std::vector<Entity>& entities,
                          const mesh::LabelNames& names) {
  out.text("$PhysicalNames\n");
  out.integer(static_cast<std::int64_t>(entities.size()));
  out.ch('\n');
  for (const Entity& e : entities) {
    out.integer(e.dimension);
    out.ch(' ');
    out.integer(e.label);
    const auto it = names.find(e.label);
    if (it != names.end()) {
      out.text(" \"");
      out.text(it->second);  // validated: printable, no quote
      out.text("\"\n");
    } else {
      out.text(" \"label_");
      out.integer(e.label);
      out.text("\"\n");
    }
  }
  out.text("$EndPhysicalNames\n");
}

// One view: `tag_of(i)` is the file tag of entity i, `entity_of(i)` the mesh index whose
// values go i-th.
template <class TagOf, class EntityOf>
void write_view(OutputFile& out, const char* section, const mesh::Attribute& a, std::int64_t count,
                bool binary, TagOf tag_of, EntityOf entity_of) {
  out.text("$");
  out.text(section);
  out.text("\n1\n\"");
  out.text(a.name);
  out.text("\"\n1\n0\n3\n0\n");
  out.integer(a.components);
  out.ch('\n');
  out.integer(count);
  out.ch('\n');
  const int k = a.components;
  const bool real = a.type == mesh::AttributeType::kFloat64;
  for (std::int64_t i = 0; i < count; ++i) {
    const std::size_t base = static_cast<std::size_t>(entity_of(i)) * static_cast<std::size_t>(k);
    const std::int64_t tag = tag_of(i);
    if (binary) {
      out.pod(static_cast<std::int32_t>(tag));
      if (real) {
        out.put(a.real.data() + base, sizeof(double) * static_cast<std::size_t>(k));
      } else {
        for (int j = 0; j < k; ++j) out.pod(static_cast<double>(a.integer[base + j]));
      }
    } else {
      out.integer(tag);
      for (int j = 0; j < k; ++j) {
        out.ch(' ');
        if (real) {
          out.real(a.real[base + j]);
        } else {
          out.integer(a.integer[base + j]);
        }
      }
      out.ch('\n');
    }
  }
  if (binary) out.ch('\n');
  out.text("$End");
  out.text(section);
  out.ch('\n');
}

// Views of every attribute. Nodes are tagged p + 1; `cell_at(i)` is the cell whose element
// tag is i + 1.
template <class CellAt>
void write_views(const mesh::Mesh& m, bool binary, OutputFile& out, CellAt cell_at) {
  for (const mesh::Attribute& a : m.point_data) {
    write_view(
        out, "NodeData", a, m.num_points(), binary, [](std::int64_t i) { return i + 1; },
        [](std::int64_t i) { return i; });
  }
  for (const mesh::Attribute& a : m.cell_data) {
    write_view(
        out, "ElementData", a, m.num_cells(), binary, [](std::int64_t i) { return i + 1; },
        cell_at);
  }
}

void write_xyz_ascii(OutputFile& out, const double* p) {
  out.real(p[0]);
  out.ch(' ');
  out.real(p[1]);
  out.ch(' ');
  out.real(p[2]);
  out.ch('\n');
}

// ---- MSH 2.2 ----------------------------------------------------------------------------

void write_msh22(const mesh::Mesh& m, const FramePoints& pts, const std::vector<Entity>& entities,
                 bool binary, OutputFile& out) {
  const std::int64_t num_points = m.num_points();
  const std::int64_t num_cells = m.num_cells();
  write_header(out, "2.2", binary);
  write_physical_names(out, entities, m.label_names);

  out.text("$Nodes\n");
  out.integer(num_points);
  out.ch('\n');
  for (std::int64_t p = 0; p < num_points; ++p) {
    if (binary) {
      // One 28-byte record: int id, 3 doubles (unaligned in the file, hence one memcpy).
      unsigned char record[sizeof(std::int32_t) + 3 * sizeof(double)];
      const std::int32_t id = static_cast<std::int32_t>(p + 1);
      std::memcpy(record, &id, sizeof id);
      std::memcpy(record + sizeof id, pts.point(p), 3 * sizeof(double));
      out.put(record, sizeof record);
    } else {
      out.integer(p + 1);
      out.ch(' ');
      write_xyz_ascii(out, pts.point(p));
    }
  }
  if (binary) out.ch('\n');
  out.text("$EndNodes\n");

  out.text("$Elements\n");
  out.integer(num_cells);
  out.ch('\n');
  // Binary elements come in blocks of one type: cut the cell sequence into runs.
  std::int64_t c = 0;
  while (c < num_cells) {
    const CellType t = m.cell_type(c);
    std::int64_t run_end = c + 1;
    while (run_end < num_cells && m.cell_type(run_end) == t) ++run_end;
    const int k = mesh::num_cell_nodes(t);
    const int* order = mesh::cell_info(t).fe_order;
    const std::int32_t type = mesh::cell_info(t).gmsh_id;
    if (binary) {
      const std::int32_t block[3] = {type, static_cast<std::int32_t>(run_end - c), 2};
      out.put(block, sizeof block);
    }
    for (; c < run_end; ++c) {
      const Index* nodes = m.cell_nodes(c);
      const std::int32_t label = m.labels[c];
      if (binary) {
        std::int32_t record[3 + 8];
        record[0] = static_cast<std::int32_t>(c + 1);
        record[1] = label;  // physical
        record[2] = label;  // elementary
        for (int i = 0; i < k; ++i) record[3 + i] = nodes[order[i]] + 1;
        out.put(record, sizeof(std::int32_t) * static_cast<std::size_t>(3 + k));
      } else {
        out.integer(c + 1);
        out.ch(' ');
        out.integer(type);
        out.text(" 2 ");
        out.integer(label);
        out.ch(' ');
        out.integer(label);
        for (int i = 0; i < k; ++i) {
          out.ch(' ');
          out.integer(nodes[order[i]] + 1);
        }
        out.ch('\n');
      }
    }
  }
  if (binary) out.ch('\n');
  out.text("$EndElements\n");
  write_views(m, binary, out, [](std::int64_t i) { return i; });
}

// ---- MSH 4.1 ----------------------------------------------------------------------------

struct Box {
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest(),
                  std::numeric_limits<double>::lowest()};
};

// Bounding box of the nodes of each entity's cells: the entity boxes of $Entities.
std::vector<Box> entity_boxes(const mesh::Mesh& m, const FramePoints& pts,
                              const std::vector<Entity>& entities) {
  std::vector<int> slot(std::size_t{4} * (kMaxLabel + 1), -1);  // (dimension, label) -> box
  for (std::size_t i = 0; i < entities.size(); ++i) {
    slot[static_cast<std::size_t>(entities[i].dimension) * (kMaxLabel + 1) + entities[i].label] =
        static_cast<int>(i);
  }
  std::vector<Box> boxes(entities.size());
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const std::size_t key =
        static_cast<std::size_t>(mesh::cell_dimension(m.cell_type(c))) * (kMaxLabel + 1) +
        m.labels[c];
    Box& b = boxes[static_cast<std::size_t>(slot[key])];
    const Index* nodes = m.cell_nodes(c);
    for (int i = 0; i < m.cell_size(c); ++i) {
      const double* p = pts.point(nodes[i]);
      for (int d = 0; d < 3; ++d) {
        b.lo[d] = std::min(b.lo[d], p[d]);
        b.hi[d] = std::max(b.hi[d], p[d]);
      }
    }
  }
  return boxes;
}

// Header fields of MSH 4.1 sections: in ASCII decimal numbers separated by spaces, one
// record per line; in binary, the same fields as int / size_t / double with no separators.
class Fields {
 public:
  Fields(OutputFile& out, bool binary) : out_(out), binary_(binary) {}
  Fields& size(std::int64_t v) {  // a size_t field
    if (binary_) {
      out_.pod(static_cast<std::uint64_t>(v));
    } else {
      space();
      out_.integer(v);
    }
    return *this;
  }
  Fields& integer(std::int64_t v) {  // an int field
    if (binary_) {
      out_.pod(static_cast<std::int32_t>(v));
    } else {
      space();
      out_.integer(v);
    }
    return *this;
  }
  Fields& real(double v) {
    if (binary_) {
      out_.pod(v);
    } else {
      space();
      out_.real(v);
    }
    return *this;
  }
  void end_line() {
    if (!binary_) out_.ch('\n');
    first_ = true;
  }
  // Binary data is followed by a newline before the $End line, as Gmsh itself writes it.
  void end_section(const char* end_tag) {
    if (binary_) out_.ch('\n');
    out_.text(end_tag);
  }

 private:
  void space() {
    if (!first_) out_.ch(' ');
    first_ = false;
  }
  OutputFile& out_;
  bool binary_;
  bool first_ = true;
};

// Entities: one surface or volume per (dimension, label), entity tag = physical tag =
// label, no boundary. Nodes: one block, classified on the first entity of the highest
// dimension. Gmsh accepts nodes of an entity that are used by elements of other entities
// (node tags are global), and this avoids choosing an owner per interface node.
void write_msh41(const mesh::Mesh& m, const FramePoints& pts, const std::vector<Entity>& entities,
                 bool binary, OutputFile& out) {
  const std::int64_t num_points = m.num_points();
  const std::int64_t num_cells = m.num_cells();
  Fields f(out, binary);

  write_header(out, "4.1", binary);
  write_physical_names(out, entities, m.label_names);

  const std::vector<Box> boxes = entity_boxes(m, pts, entities);
  std::int64_t per_dimension[4] = {0, 0, 0, 0};
  for (const Entity& e : entities) ++per_dimension[e.dimension];
  out.text("$Entities\n");
  for (std::int64_t n : per_dimension) f.size(n);
  f.end_line();
  for (std::size_t i = 0; i < entities.size(); ++i) {
    const Box& b = boxes[i];
    f.integer(entities[i].label);
    f.real(b.lo[0]).real(b.lo[1]).real(b.lo[2]).real(b.hi[0]).real(b.hi[1]).real(b.hi[2]);
    f.size(1).integer(entities[i].label).size(0).end_line();
  }
  f.end_section("$EndEntities\n");

  const Entity& owner = entities.back();  // sorted by dimension: the highest comes last
  const Entity* first_of_top = &owner;
  for (const Entity& e : entities) {
    if (e.dimension == owner.dimension) {
      first_of_top = &e;
      break;
    }
  }
  out.text("$Nodes\n");
  f.size(1).size(num_points).size(1).size(num_points).end_line();
  f.integer(first_of_top->dimension).integer(first_of_top->label).integer(0).size(num_points);
  f.end_line();
  if (binary) {
    for (std::int64_t p = 0; p < num_points; ++p) out.pod(static_cast<std::uint64_t>(p + 1));
    out.raw(pts.values().data(), pts.values().size() * sizeof(double));
  } else {
    for (std::int64_t p = 0; p < num_points; ++p) {
      out.integer(p + 1);
      out.ch('\n');
    }
    for (std::int64_t p = 0; p < num_points; ++p) write_xyz_ascii(out, pts.point(p));
  }
  f.end_section("$EndNodes\n");

  const CellGroups grouped = group_cells(m, GroupBy::kLabelThenType);
  out.text("$Elements\n");
  f.size(static_cast<std::int64_t>(grouped.groups.size())).size(num_cells).size(1).size(num_cells);
  f.end_line();
  for (const CellGroup& g : grouped.groups) {
    f.integer(mesh::cell_dimension(g.type))
        .integer(g.label)
        .integer(mesh::cell_info(g.type).gmsh_id)
        .size(g.end - g.begin)
        .end_line();
    const int k = mesh::num_cell_nodes(g.type);
    const int* order = mesh::cell_info(g.type).fe_order;
    for (std::int64_t i = g.begin; i < g.end; ++i) {
      const Index* nodes = m.cell_nodes(grouped.order[static_cast<std::size_t>(i)]);
      if (binary) {
        std::uint64_t record[1 + 8];
        record[0] = static_cast<std::uint64_t>(i) + 1;
        for (int j = 0; j < k; ++j) {
          record[1 + j] = static_cast<std::uint64_t>(nodes[order[j]]) + 1;
        }
        out.put(record, sizeof(std::uint64_t) * static_cast<std::size_t>(1 + k));
      } else {
        out.integer(i + 1);
        for (int j = 0; j < k; ++j) {
          out.ch(' ');
          out.integer(std::int64_t{nodes[order[j]]} + 1);
        }
        out.ch('\n');
      }
    }
  }
  f.end_section("$EndElements\n");
  write_views(m, binary, out,
              [&](std::int64_t i) { return grouped.order[static_cast<std::size_t>(i)]; });
}

// A name goes between double quotes on one line of the file.
Status check_view_names(const mesh::AttributeSet& set, const std::string& path) {
  for (const mesh::Attribute& a : set) {
    for (char c : a.name) {
      if (c == '"' || c == '\n' || c == '\r') {
        return Status::error(ErrorCode::kInvalidArgument,
                             "cannot write " + path + ": attribute name '" + a.name +
                                 "' holds a quote or line break, which a Gmsh view name cannot");
      }
    }
  }
  return Status::ok();
}

}  // namespace

Status write_gmsh_mesh(const mesh::Mesh& m, const std::string& path,
                       const MeshWriteOptions& options) {
  const std::vector<Entity> entities = mesh_entities(m);
  // Gmsh physical and entity tags are strictly positive; label 0 is background and has no
  // tag to go to.
  if (std::any_of(entities.begin(), entities.end(),
                  [](const Entity& e) { return e.label == kBackground; })) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "Gmsh needs positive physical tags; the mesh has cells with label 0 "
                         "(background): relabel or drop them before writing " +
                             path);
  }
  VOXMESH_RETURN_IF_ERROR(check_view_names(m.point_data, path));
  VOXMESH_RETURN_IF_ERROR(check_view_names(m.cell_data, path));
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    if (options.gmsh_version == GmshVersion::k22) {
      write_msh22(m, pts, entities, options.binary, out);
    } else {
      write_msh41(m, pts, entities, options.binary, out);
    }
    return Status::ok();
  });
}

}  // namespace voxmesh::io
