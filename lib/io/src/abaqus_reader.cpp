// Abaqus input (.inp) read back: the mesh part of a deck, as abaqus_writer.cpp writes it
// and as Abaqus, CalculiX and meshio understand it.
//
//   *NODE                                 "id, x[, y[, z]]" (missing coordinates are 0)
//   *ELEMENT, TYPE=<t>, ELSET=<set>       "id, n1, n2, ..."; a line ending with a comma
//                                         continues on the next one
//   ** voxmesh label <n> <NAME>           names label n's set (written with tissue names)
//
// Keywords and parameter names are case-insensitive; other keywords (*HEADING, *NSET,
// *ELSET, *SURFACE, *MATERIAL, steps, ...) and their data lines are skipped; *INCLUDE is
// refused (the deck is not one file). Element types: the table's abaqus_name (C3D4,
// C3D8, C3D6, C3D5, S3, S4), also with the formulation suffixes R, H, I (C3D8R, C3D4H,
// S4R: same nodes); others (C3D10, B31, ...) are refused, or counted and skipped with
// ReadMeshOptions::skip_foreign_cells.
//
// Label of an element: from its ELSET: LABEL_<n> gives n, a name of a "** voxmesh label"
// comment gives that label; other sets (and elements without ELSET) get the labels 1, 2, ...
// not taken by those, in order of appearance, which a warning lists.
// Cells are sorted by element id (the writer's ids are the cell index + 1).
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mesh_reader_support.h"

namespace voxmesh::io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Comma-separated fields of a line (a trailing comma gives no empty last field).
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (start <= line.size()) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    const std::string_view f = trim(line.substr(start, end - start));
    if (!(comma == std::string_view::npos && f.empty() && !out.empty())) out.push_back(f);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool parse_int(std::string_view s, std::int64_t& v) {
  ByteCursor c(s);
  return c.integer(v) && c.token().empty();
}
bool parse_real(std::string_view s, double& v) {
  ByteCursor c(s);
  return c.real(v) && c.token().empty();
}

// "LABEL_<n>" -> n, or -1.
std::int64_t label_of_default_name(const std::string& upper) {
  constexpr std::string_view kPrefix = "LABEL_";
  if (upper.compare(0, kPrefix.size(), kPrefix) != 0) return -1;
  std::int64_t n = -1;
  if (!parse_int(std::string_view(upper).substr(kPrefix.size()), n) || n < 0 || n > kMaxLabel) {
    return -1;
  }
  return n;
}

// The table's type of an Abaqus element type name. Suffixes that change the formulation
// but not the nodes (R reduced integration, H hybrid, I incompatible modes: C3D8R,
// C3D8RH, C3D4H, S4R) map to the plain type.
const mesh::CellTypeInfo* element_type(std::string name) {
  if (const mesh::CellTypeInfo* t = cell_type_by_abaqus_name(name)) return t;
  while (!name.empty() && (name.back() == 'R' || name.back() == 'H' || name.back() == 'I')) {
    name.pop_back();
    if (const mesh::CellTypeInfo* t = cell_type_by_abaqus_name(name)) return t;
  }
  return nullptr;
}

class AbaqusReader {
 public:
  AbaqusReader(const std::string& path, std::string_view data, const ReadMeshOptions& options,
               ReadMeshResult& out)
      : path_(path), in_(data), options_(options), out_(out), builder_(path) {}

  Status read() {
    builder_.reserve(0, 0, 0);
    enum class Block { kNone, kNode, kElement, kSkip } block = Block::kNone;
    const mesh::CellTypeInfo* type = nullptr;
    std::size_t set = 0;
    bool skipped_type = false;
    std::string skipped_name;
    while (!in_.at_end()) {
      const int line_no = in_.line();
      std::string_view line = trim(in_.line_text());
      if (line.empty()) continue;
      if (line.substr(0, 2) == "**") {
        read_comment(line);
        continue;
      }
      if (line.front() == '*') {
        std::string keyword_line(line);
        while (!keyword_line.empty() && keyword_line.back() == ',' && !in_.at_end()) {
          keyword_line += std::string(trim(in_.line_text()));
        }
        const std::vector<std::string_view> fields = split_fields(keyword_line);
        const std::string keyword = to_upper(trim(fields[0].substr(1)));
        std::map<std::string, std::string> params;
        for (std::size_t i = 1; i < fields.size(); ++i) {
          const std::size_t eq = fields[i].find('=');
          const std::string key = to_upper(trim(fields[i].substr(0, eq)));
          params[key] =
              eq == std::string_view::npos ? "" : to_upper(trim(fields[i].substr(eq + 1)));
        }
        if (keyword == "INCLUDE") {
          return Status::error(ErrorCode::kUnsupportedFormat,
                               path_ + ": line " + std::to_string(line_no) +
                                   ": *INCLUDE is not followed; give the deck as one file");
        }
        if (keyword == "NODE") {
          block = Block::kNode;
        } else if (keyword == "ELEMENT") {
          const auto t = params.find("TYPE");
          if (t == params.end() || t->second.empty()) {
            return corrupt_at(path_, line_no, "*ELEMENT without TYPE=");
          }
          type = element_type(t->second);
          skipped_type = type == nullptr;
          skipped_name = t->second;
          if (skipped_type && !options_.skip_foreign_cells) {
            return Status::error(ErrorCode::kUnsupportedFormat,
                                 path_ + ": line " + std::to_string(line_no) + ": element type " +
                                     t->second + " is not a cell type voxmesh reads");
          }
          const auto e = params.find("ELSET");
          set = set_index(e == params.end() ? std::string() : e->second);
          block = Block::kElement;
        } else {
          block = Block::kSkip;
        }
        continue;
      }
      if (block == Block::kNode) {
        VOXMESH_RETURN_IF_ERROR(read_node(line, line_no));
      } else if (block == Block::kElement) {
        std::string record(line);
        while (!record.empty() && record.back() == ',' && !in_.at_end()) {
          record += std::string(trim(in_.line_text()));
        }
        if (skipped_type) {
          ++out_.skipped_cells[skipped_name];
          continue;
        }
        VOXMESH_RETURN_IF_ERROR(read_element(record, line_no, *type, set));
      } else if (block == Block::kNone) {
        return corrupt_at(path_, line_no, "data line before any keyword");
      }
    }
    if (builder_.num_nodes() == 0) {
      return Status::error(ErrorCode::kCorruptFile, path_ + " has no *NODE data");
    }
    Result<mesh::Mesh> m = builder_.finish();
    if (!m) return m.status();
    VOXMESH_RETURN_IF_ERROR(resolve_labels(*m));
    out_.mesh = std::move(*m);
    return Status::ok();
  }

 private:
  // "** voxmesh label <n> <NAME>"
  void read_comment(std::string_view line) {
    ByteCursor c(line.substr(2));
    if (c.token() != "voxmesh" || c.token() != "label") return;
    std::int64_t n = -1;
    if (!c.integer(n) || n < 0 || n > kMaxLabel) return;
    const std::string_view name = c.token();
    if (!name.empty()) named_[to_upper(name)] = static_cast<Label>(n);
  }

  std::size_t set_index(const std::string& name) {
    const auto it = std::find(sets_.begin(), sets_.end(), name);
    if (it != sets_.end()) return static_cast<std::size_t>(it - sets_.begin());
    sets_.push_back(name);
    return sets_.size() - 1;
  }

  Status read_node(std::string_view line, int line_no) {
    const std::vector<std::string_view> f = split_fields(line);
    std::int64_t id = 0;
    double x[3] = {0, 0, 0};
    if (f.size() < 2 || f.size() > 4 || !parse_int(f[0], id)) {
      return corrupt_at(path_, line_no, "bad *NODE line (expected id, x, y, z)");
    }
    for (std::size_t i = 1; i < f.size(); ++i) {
      if (!parse_real(f[i], x[i - 1])) {
        return corrupt_at(path_, line_no,
                          "bad coordinate '" + std::string(f[i].substr(0, 30)) + "'");
      }
    }
    builder_.add_node(id, x);
    return Status::ok();
  }

  Status read_element(const std::string& record, int line_no, const mesh::CellTypeInfo& type,
                      std::size_t set) {
    const std::vector<std::string_view> f = split_fields(record);
    if (f.size() != static_cast<std::size_t>(type.num_nodes) + 1) {
      return corrupt_at(path_, line_no,
                        std::string(type.abaqus_name) + " element needs an id and " +
                            std::to_string(type.num_nodes) + " nodes, the line has " +
                            std::to_string(f.size()) + " fields");
    }
    std::int64_t id = 0, nodes[mesh::kMaxCellNodes];
    bool ok = parse_int(f[0], id);
    for (int i = 0; i < type.num_nodes && ok; ++i) ok = parse_int(f[i + 1], nodes[i]);
    if (!ok) return corrupt_at(path_, line_no, "element record is not integers");
    if (set > kMaxLabel) return corrupt_at(path_, line_no, "more than 65535 element sets");
    builder_.add_cell(id, type.type, nodes, static_cast<Label>(set));
    return Status::ok();
  }

  // Set index (stored as the label for now) -> label.
  Status resolve_labels(mesh::Mesh& m) {
    std::vector<std::int64_t> label_of(sets_.size(), -1);
    std::set<std::int64_t> taken;
    for (std::size_t s = 0; s < sets_.size(); ++s) {
      const auto named = named_.find(sets_[s]);
      label_of[s] = named != named_.end() ? named->second : label_of_default_name(sets_[s]);
      if (label_of[s] >= 0) taken.insert(label_of[s]);
    }
    std::string numbered;
    std::int64_t next = 1;
    for (std::size_t s = 0; s < sets_.size(); ++s) {
      if (label_of[s] >= 0) continue;
      while (taken.count(next)) ++next;
      if (next > kMaxLabel)
        return Status::error(ErrorCode::kCorruptFile, path_ + ": too many element sets");
      label_of[s] = next++;
      numbered += (numbered.empty() ? "" : ", ") +
                  (sets_[s].empty() ? std::string("(no ELSET)") : sets_[s]) + " -> " +
                  std::to_string(label_of[s]);
    }
    if (!numbered.empty()) {
      out_.warnings.push_back(path_ +
                              ": element sets without a label (LABEL_<n> or a '** voxmesh "
                              "label' line) numbered in order of appearance: " +
                              numbered);
    }
    for (Label& l : m.labels) l = static_cast<Label>(label_of[l]);
    return Status::ok();
  }

  const std::string& path_;
  ByteCursor in_;
  const ReadMeshOptions& options_;
  ReadMeshResult& out_;
  MeshBuilder builder_;
  std::vector<std::string> sets_;       // upper-case ELSET names, in order of appearance
  std::map<std::string, Label> named_;  // from "** voxmesh label" lines
};

}  // namespace

Status read_abaqus_mesh(const std::string& path, const ReadMeshOptions& options,
                        ReadMeshResult& out) {
  Result<std::string> data = read_whole_file(path);
  if (!data) return data.status();
  return AbaqusReader(path, *data, options, out).read();
}

}  // namespace voxmesh::io
