// Private to io: what the text and binary mesh readers (.msh, .inp, .mesh) share: the
// whole file in memory, a cursor over it that knows its line, and a builder that turns
// file node ids and file node orders into a Mesh.
//
// Robustness: every count a header claims is only a loop bound, never an allocation
// size (reservations are capped by the file size), and every loop iteration consumes
// input or fails at its end, so a corrupt or truncated file ends in one kCorruptFile
// message naming the line or section, never a crash, a huge allocation or a hang.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io {

// Readers behind read_mesh_with_frame, one per format; the coordinates come back as the
// file holds them (these formats record no frame). `out` receives the mesh, the skipped
// cells (options.skip_foreign_cells) and warnings.
Status read_gmsh_mesh(const std::string& path, const ReadMeshOptions& options, ReadMeshResult& out);
Status read_abaqus_mesh(const std::string& path, const ReadMeshOptions& options,
                        ReadMeshResult& out);
Status read_medit_mesh(const std::string& path, const ReadMeshOptions& options,
                       ReadMeshResult& out);

// The whole file; kFileNotFound / kIoError when it cannot be read.
Result<std::string> read_whole_file(const std::string& path);

// A position in a file's bytes, for text (tokens, lines) and native-endian binary reads
// alike. Line numbers count the newlines passed, 1-based.
class ByteCursor {
 public:
  explicit ByteCursor(std::string_view data) : data_(data) {}

  bool at_end() const { return pos_ >= data_.size(); }
  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  int line() const { return line_; }

  // Skips spaces, tabs, CR and newlines.
  void skip_space();
  // The next whitespace-delimited token (empty at the end of the data).
  std::string_view token();
  // The rest of the current line without its CR/LF, moving past the newline.
  std::string_view line_text();
  // Numbers as text tokens; false when the token is missing or not entirely a number.
  bool integer(std::int64_t& v);
  bool real(double& v);
  // Native-endian binary value; false when fewer than sizeof(T) bytes remain.
  template <class T>
  bool pod(T& v) {
    if (remaining() < sizeof(T)) return false;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  // Moves past `n` bytes; false when fewer remain.
  bool skip_bytes(std::size_t n);
  // Moves to just after the next occurrence of `text`; false when there is none.
  bool skip_past(std::string_view text);

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// Collects nodes by file id and cells by file node ids in file order, then builds the
// Mesh: node ids resolved, each cell's nodes put into VTK order (the inverse of the
// writers' fe_order), cells sorted by their file id (stable, so cells without ids keep
// file order). Ids may be any non-negative integers; duplicates and unknown ids are
// kCorruptFile.
class MeshBuilder {
 public:
  // `where` prefixes every message (the path).
  explicit MeshBuilder(std::string where) : where_(std::move(where)) {}

  // A bound on how many nodes / cells can follow, from the bytes left: reservations use
  // min(claim, bound) so that a lying header costs no memory.
  void reserve(std::int64_t nodes, std::int64_t cells, std::size_t bytes_left);
  void add_node(std::int64_t id, const double xyz[3]);
  // `file_nodes`: num_cell_nodes(type) node ids in the format's order (fe_order).
  void add_cell(std::int64_t id, mesh::CellType type, const std::int64_t* file_nodes, Label label);
  std::int64_t num_nodes() const { return static_cast<std::int64_t>(node_ids_.size()); }
  std::int64_t num_cells() const { return static_cast<std::int64_t>(cell_ids_.size()); }
  Result<mesh::Mesh> finish();

 private:
  std::string where_;
  std::vector<std::int64_t> node_ids_;
  std::vector<double> points_;
  std::vector<std::int64_t> cell_ids_;
  std::vector<mesh::CellType> types_;
  std::vector<Label> labels_;
  std::vector<std::int64_t> conn_;  // file node ids, VTK order
};

// The table entry whose file id matches (nullptr: none). Looks the cell-type table up,
// so no reader switches on a type.
const mesh::CellTypeInfo* cell_type_by_gmsh_id(std::int64_t id);
const mesh::CellTypeInfo* cell_type_by_abaqus_name(std::string_view upper_name);
const mesh::CellTypeInfo* cell_type_by_medit_section(std::string_view name);

// Case-insensitive ASCII comparison; upper-case copy.
bool iequals(std::string_view a, std::string_view b);
std::string to_upper(std::string_view s);

// "path: line N: what" as kCorruptFile.
Status corrupt_at(const std::string& path, int line, const std::string& what);

}  // namespace voxmesh::io
