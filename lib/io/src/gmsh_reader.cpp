// Gmsh MSH 2.2 and 4.1, ASCII and binary, read back (Gmsh reference manual, "MSH file
// format"): what gmsh_writer.cpp writes, and what Gmsh itself exports.
//
// Label of a cell: 2.2 its first tag (the physical tag; 0 when it has no tags). 4.1 the
// first physical tag of its entity in $Entities, else the entity tag itself (files saved
// without physical groups).
// Cells are sorted by element tag; node tags may be any positive integers.
// Sections other than $MeshFormat, $Entities, $Nodes and $Elements ($PhysicalNames,
// $NodeData, $ElementData, ...) are skipped; $NodeData / $ElementData views are not read.
// Element types outside the cell table (points, lines, second-order cells) are refused,
// or counted and skipped with ReadMeshOptions::skip_foreign_cells (their node count is
// known for the common ones, which binary files need to step over them).
// Binary files must have the reader's byte order (the int 1 after the header line tells).
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mesh_reader_support.h"

namespace voxmesh::io {
namespace {

// Node counts of the Gmsh element types a file may hold besides ours, and a name for the
// skipped-cells report (meshio's names).
struct ForeignType {
  int id;
  int nodes;
  const char* name;
};
constexpr ForeignType kForeign[] = {
    {15, 1, "vertex"},        {1, 2, "line"},      {8, 3, "line3"},        {9, 6, "triangle6"},
    {10, 9, "quad9"},         {16, 8, "quad8"},    {11, 10, "tetra10"},    {17, 20, "hexahedron20"},
    {12, 27, "hexahedron27"}, {18, 15, "wedge15"}, {13, 18, "wedge18"},    {19, 13, "pyramid13"},
    {14, 14, "pyramid14"},    {26, 4, "line4"},    {21, 10, "triangle10"}, {29, 20, "tetra20"}};

const ForeignType* foreign_type(std::int64_t id) {
  for (const ForeignType& f : kForeign) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

class GmshReader {
 public:
  GmshReader(const std::string& path, std::string_view data, const ReadMeshOptions& options,
             ReadMeshResult& out)
      : path_(path), in_(data), options_(options), out_(out), builder_(path) {}

  Status read() {
    bool have_format = false, have_nodes = false, have_elements = false;
    while (true) {
      const std::string_view section = in_.token();
      if (section.empty()) break;
      if (section.front() != '$')
        return error("expected a $Section line, found '" + std::string(section.substr(0, 40)) +
                     "'");
      in_.line_text();  // rest of the section line
      const std::string name(section.substr(1));
      if (name == "MeshFormat") {
        VOXMESH_RETURN_IF_ERROR(read_format());
        have_format = true;
        continue;  // read_format consumed its $End line
      }
      if (!have_format) return error("the file does not start with $MeshFormat");
      if (name == "Entities" && version_ == 41) {
        VOXMESH_RETURN_IF_ERROR(read_entities());
      } else if (name == "Nodes") {
        VOXMESH_RETURN_IF_ERROR(version_ == 41 ? read_nodes41() : read_nodes22());
        have_nodes = true;
      } else if (name == "Elements") {
        VOXMESH_RETURN_IF_ERROR(version_ == 41 ? read_elements41() : read_elements22());
        have_elements = true;
      } else {
        // Unknown or unread sections ($PhysicalNames, views, ...): up to their end tag.
        if (!in_.skip_past("$End" + name)) {
          return error("section $" + name + " has no $End" + name + " (truncated file?)");
        }
        continue;
      }
      VOXMESH_RETURN_IF_ERROR(expect_end(name));
    }
    if (!have_format) return error("empty file: no $MeshFormat");
    if (!have_nodes || !have_elements) {
      return Status::error(ErrorCode::kCorruptFile, path_ + " has no " +
                                                        (have_nodes ? "$Elements" : "$Nodes") +
                                                        " section (truncated file?)");
    }
    Result<mesh::Mesh> m = builder_.finish();
    if (!m) return m.status();
    out_.mesh = std::move(*m);
    return Status::ok();
  }

 private:
  Status error(const std::string& what) const { return corrupt_at(path_, in_.line(), what); }
  Status truncated(const char* section) const {
    return Status::error(ErrorCode::kCorruptFile,
                         path_ + ": $" + std::string(section) +
                             " section is truncated or corrupt (near line " +
                             std::to_string(in_.line()) + ")");
  }

  Status expect_end(const std::string& name) {
    const std::string_view end = in_.token();
    if (end != "$End" + name) {
      return error("expected $End" + name + ", found '" + std::string(end.substr(0, 40)) + "'");
    }
    in_.line_text();
    return Status::ok();
  }

  Status read_format() {
    const std::string_view version = in_.token();
    std::int64_t file_type = -1, data_size = -1;
    if (!in_.integer(file_type) || !in_.integer(data_size)) return error("bad $MeshFormat line");
    if (version == "2.2" || version == "2.1" || version == "2.0") {
      version_ = 22;
    } else if (version == "4.1") {
      version_ = 41;
    } else {
      return Status::error(ErrorCode::kUnsupportedFormat, path_ + ": MSH version " +
                                                              std::string(version.substr(0, 20)) +
                                                              " is not read (2.2 and 4.1 are)");
    }
    if (file_type != 0 && file_type != 1) return error("bad file-type in $MeshFormat");
    if (data_size != 8) return error("data-size " + std::to_string(data_size) + " is not 8");
    binary_ = file_type == 1;
    in_.line_text();
    if (binary_) {
      std::int32_t one = 0;
      if (!in_.pod(one)) return truncated("MeshFormat");
      if (one != 1) {
        return Status::error(ErrorCode::kUnsupportedFormat,
                             path_ + ": binary MSH file of the other byte order is not read");
      }
    }
    return expect_end("MeshFormat");
  }

  // ---- numbers in either encoding: ints and size_t in binary 4.1, text otherwise ----
  bool size_field(std::int64_t& v) {
    if (!binary_) return in_.integer(v) && v >= 0;
    std::uint64_t u = 0;
    if (!in_.pod(u) || u > static_cast<std::uint64_t>(INT64_MAX)) return false;
    v = static_cast<std::int64_t>(u);
    return true;
  }
  bool int_field(std::int64_t& v) {
    if (!binary_) return in_.integer(v);
    std::int32_t i = 0;
    if (!in_.pod(i)) return false;
    v = i;
    return true;
  }
  bool real_field(double& v) { return binary_ ? in_.pod(v) : in_.real(v); }

  // ---- 2.2 ----
  Status read_nodes22() {
    std::int64_t n = 0;
    if (!in_.integer(n) || n < 0) return error("bad node count in $Nodes");
    if (binary_) in_.line_text();
    builder_.reserve(n, 0, in_.remaining());
    for (std::int64_t i = 0; i < n; ++i) {
      std::int64_t id = 0;
      double x[3];
      if (binary_) {
        std::int32_t id32 = 0;
        if (!in_.pod(id32) || !in_.pod(x[0]) || !in_.pod(x[1]) || !in_.pod(x[2])) {
          return truncated("Nodes");
        }
        id = id32;
      } else if (!in_.integer(id) || !in_.real(x[0]) || !in_.real(x[1]) || !in_.real(x[2])) {
        return error("bad node record " + std::to_string(i + 1) + " of " + std::to_string(n));
      }
      builder_.add_node(id, x);
    }
    return Status::ok();
  }

  Status add_element(std::int64_t tag, std::int64_t type, const std::int64_t* nodes, Label label) {
    const mesh::CellTypeInfo* info = cell_type_by_gmsh_id(type);
    builder_.add_cell(tag, info->type, nodes, label);
    return Status::ok();
  }

  // Known types go on; foreign ones are counted (skip mode) or refused.
  // `cells`: how many cells of the type follow (counted when skipped).
  Status classify(std::int64_t type, int& nodes, bool& keep, std::int64_t cells = 1) {
    if (const mesh::CellTypeInfo* info = cell_type_by_gmsh_id(type)) {
      nodes = info->num_nodes;
      keep = true;
      return Status::ok();
    }
    const ForeignType* f = foreign_type(type);
    if (!options_.skip_foreign_cells) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path_ + ": line " + std::to_string(in_.line()) + ": Gmsh element type " +
                               std::to_string(type) + (f ? std::string(" (") + f->name + ")" : "") +
                               " is not a cell type voxmesh reads");
    }
    if (f == nullptr && binary_) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path_ + ": Gmsh element type " + std::to_string(type) +
                               " has a node count voxmesh does not know");
    }
    nodes = f ? f->nodes : -1;
    keep = false;
    if (cells > 0) out_.skipped_cells[f ? f->name : "gmsh type " + std::to_string(type)] += cells;
    return Status::ok();
  }

  static Label to_label(std::int64_t v, bool& ok) {
    ok = v >= 0 && v <= kMaxLabel;
    return ok ? static_cast<Label>(v) : Label{0};
  }

  Status read_elements22() {
    std::int64_t n = 0;
    if (!in_.integer(n) || n < 0) return error("bad element count in $Elements");
    if (binary_) in_.line_text();
    builder_.reserve(0, n, in_.remaining());
    std::int64_t nodes[64];
    std::int64_t done = 0;
    while (done < n) {
      if (binary_) {
        std::int32_t header[3];
        if (!in_.pod(header[0]) || !in_.pod(header[1]) || !in_.pod(header[2])) {
          return truncated("Elements");
        }
        int k = 0;
        bool keep = false;
        if (header[1] <= 0 || header[1] > n - done || header[2] < 0 || header[2] > 64) {
          return truncated("Elements");
        }
        VOXMESH_RETURN_IF_ERROR(classify(header[0], k, keep, header[1]));
        for (std::int32_t e = 0; e < header[1]; ++e) {
          std::int32_t tag = 0, first_tag = 0;
          if (!in_.pod(tag)) return truncated("Elements");
          for (std::int32_t t = 0; t < header[2]; ++t) {
            std::int32_t v = 0;
            if (!in_.pod(v)) return truncated("Elements");
            if (t == 0) first_tag = v;
          }
          for (int i = 0; i < k; ++i) {
            std::int32_t v = 0;
            if (!in_.pod(v)) return truncated("Elements");
            nodes[i] = v;
          }
          bool ok = true;
          const Label label = to_label(first_tag, ok);
          if (!ok) return label_error(first_tag);
          if (keep) VOXMESH_RETURN_IF_ERROR(add_element(tag, header[0], nodes, label));
        }
        done += header[1];
      } else {
        in_.skip_space();
        const int line = in_.line();
        ByteCursor record(in_.line_text());
        std::int64_t tag = 0, type = 0, ntags = 0, first_tag = 0;
        if (!record.integer(tag) || !record.integer(type) || !record.integer(ntags) || ntags < 0 ||
            ntags > 64) {
          return corrupt_at(path_, line, "bad element record");
        }
        for (std::int64_t t = 0; t < ntags; ++t) {
          std::int64_t v = 0;
          if (!record.integer(v)) return corrupt_at(path_, line, "bad element tags");
          if (t == 0) first_tag = v;
        }
        int k = 0;
        bool keep = false;
        VOXMESH_RETURN_IF_ERROR(classify(type, k, keep));
        ++done;
        if (!keep) continue;
        for (int i = 0; i < k; ++i) {
          if (!record.integer(nodes[i])) {
            return corrupt_at(path_, line,
                              "element " + std::to_string(tag) + " has fewer than " +
                                  std::to_string(k) + " nodes");
          }
        }
        if (!record.token().empty()) {
          return corrupt_at(
              path_, line,
              "element " + std::to_string(tag) + " has more than " + std::to_string(k) + " nodes");
        }
        bool ok = true;
        const Label label = to_label(first_tag, ok);
        if (!ok) return label_error(first_tag);
        VOXMESH_RETURN_IF_ERROR(add_element(tag, type, nodes, label));
      }
    }
    if (binary_) in_.skip_space();
    return Status::ok();
  }

  Status label_error(std::int64_t v) const {
    return error("physical tag " + std::to_string(v) + " is not a label in 0..65535");
  }

  // ---- 4.1 ----
  Status read_entities() {
    std::int64_t counts[4];
    for (std::int64_t& c : counts) {
      if (!size_field(c)) return truncated("Entities");
    }
    for (int dim = 0; dim < 4; ++dim) {
      for (std::int64_t e = 0; e < counts[dim]; ++e) {
        std::int64_t tag = 0, nphys = 0, first_phys = -1;
        if (!int_field(tag)) return truncated("Entities");
        double box[6];
        for (int i = 0; i < (dim == 0 ? 3 : 6); ++i) {
          if (!real_field(box[i])) return truncated("Entities");
        }
        if (!size_field(nphys)) return truncated("Entities");
        for (std::int64_t p = 0; p < nphys; ++p) {
          std::int64_t v = 0;
          if (!int_field(v)) return truncated("Entities");
          if (p == 0) first_phys = v;
        }
        if (dim > 0) {
          std::int64_t nbound = 0;
          if (!size_field(nbound)) return truncated("Entities");
          for (std::int64_t b = 0; b < nbound; ++b) {
            std::int64_t v = 0;
            if (!int_field(v)) return truncated("Entities");
          }
        }
        // Gmsh's physical tags may be negative only for orientation; the label is |tag|.
        physical_[{dim, tag}] = first_phys >= 0 ? first_phys : (nphys > 0 ? -first_phys : tag);
      }
    }
    if (binary_) in_.skip_space();
    return Status::ok();
  }

  Status read_nodes41() {
    std::int64_t blocks = 0, n = 0, min_tag = 0, max_tag = 0;
    if (!size_field(blocks) || !size_field(n) || !size_field(min_tag) || !size_field(max_tag)) {
      return truncated("Nodes");
    }
    builder_.reserve(n, 0, in_.remaining());
    std::vector<std::int64_t> tags;
    for (std::int64_t b = 0; b < blocks; ++b) {
      std::int64_t dim = 0, entity = 0, parametric = 0, count = 0;
      if (!int_field(dim) || !int_field(entity) || !int_field(parametric) || !size_field(count) ||
          dim < 0 || dim > 3 || count > n) {
        return truncated("Nodes");
      }
      tags.clear();
      for (std::int64_t i = 0; i < count; ++i) {
        std::int64_t t = 0;
        if (!size_field(t)) return truncated("Nodes");
        tags.push_back(t);
      }
      // Parametric nodes carry dim extra coordinates (u, v) after x y z, none in a volume.
      const int extra = parametric != 0 && dim < 3 ? static_cast<int>(dim) : 0;
      for (std::int64_t i = 0; i < count; ++i) {
        double x[3], ignored = 0;
        for (double& v : x) {
          if (!real_field(v)) return truncated("Nodes");
        }
        for (int e = 0; e < extra; ++e) {
          if (!real_field(ignored)) return truncated("Nodes");
        }
        builder_.add_node(tags[static_cast<std::size_t>(i)], x);
      }
    }
    if (binary_) in_.skip_space();
    return Status::ok();
  }

  Status read_elements41() {
    std::int64_t blocks = 0, n = 0, min_tag = 0, max_tag = 0;
    if (!size_field(blocks) || !size_field(n) || !size_field(min_tag) || !size_field(max_tag)) {
      return truncated("Elements");
    }
    builder_.reserve(0, n, in_.remaining());
    std::int64_t nodes[64];
    for (std::int64_t b = 0; b < blocks; ++b) {
      std::int64_t dim = 0, entity = 0, type = 0, count = 0;
      if (!int_field(dim) || !int_field(entity) || !int_field(type) || !size_field(count) ||
          count > n) {
        return truncated("Elements");
      }
      const auto it = physical_.find({dim, entity});
      if (it == physical_.end()) {
        return error("element block of entity (" + std::to_string(dim) + ", " +
                     std::to_string(entity) + ") which $Entities does not define");
      }
      bool label_ok = true;
      const Label label = to_label(it->second, label_ok);
      if (!label_ok) return label_error(it->second);
      int k = 0;
      bool keep = false;
      VOXMESH_RETURN_IF_ERROR(classify(type, k, keep, count));
      for (std::int64_t e = 0; e < count; ++e) {
        std::int64_t tag = 0;
        if (!keep && !binary_) {  // one element per line: step over it whatever its size
          in_.skip_space();
          if (in_.at_end()) return truncated("Elements");
          in_.line_text();
          continue;
        }
        if (!size_field(tag)) return truncated("Elements");
        for (int i = 0; i < k; ++i) {
          if (!size_field(nodes[i])) return truncated("Elements");
        }
        if (keep) VOXMESH_RETURN_IF_ERROR(add_element(tag, type, nodes, label));
      }
    }
    if (binary_) in_.skip_space();
    return Status::ok();
  }

  const std::string& path_;
  ByteCursor in_;
  const ReadMeshOptions& options_;
  ReadMeshResult& out_;
  MeshBuilder builder_;
  int version_ = 0;
  bool binary_ = false;
  std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> physical_;  // (dim, tag)
};

}  // namespace

Status read_gmsh_mesh(const std::string& path, const ReadMeshOptions& options,
                      ReadMeshResult& out) {
  Result<std::string> data = read_whole_file(path);
  if (!data) return data.status();
  return GmshReader(path, *data, options, out).read();
}

}  // namespace voxmesh::io
