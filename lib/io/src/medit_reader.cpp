// MEDIT / Gamma mesh (.mesh, ASCII) read back, as medit_writer.cpp writes it and as MMG,
// Gmsh and meshio write it: whitespace-separated keywords and numbers, '#' comments.
//
//   MeshVersionFormatted 1|2, Dimension 3
//   Vertices n, then "x y z ref"            (the vertex ref is not kept)
//   Tetrahedra / Hexahedra / Prisms / Pyramids / Triangles / Quadrilaterals n,
//   then n records of the cell's vertex ids (1-based, format order) and its ref = label
//   End
//
// Vertex and edge flags (Corners, Ridges, Required*), Normals and Tangents are skipped.
// Edges are cells outside the table: refused, or counted and skipped with
// ReadMeshOptions::skip_foreign_cells. Only Dimension 3 is read. Cells keep file order
// (sections by type, as the format requires).
#include <string>

#include "mesh_reader_support.h"

namespace voxmesh::io {
namespace {

// Sections that are not cells: how many numbers follow per entry.
struct FlagSection {
  const char* name;
  int numbers;
};
constexpr FlagSection kFlagSections[] = {{"Corners", 1},
                                         {"Ridges", 1},
                                         {"RequiredVertices", 1},
                                         {"RequiredEdges", 1},
                                         {"RequiredTriangles", 1},
                                         {"RequiredQuadrilaterals", 1},
                                         {"RequiredTetrahedra", 1},
                                         {"RequiredHexahedra", 1},
                                         {"Normals", 3},
                                         {"Tangents", 3},
                                         {"NormalAtVertices", 2},
                                         {"TangentAtVertices", 2}};

class MeditReader {
 public:
  MeditReader(const std::string& path, std::string_view data, const ReadMeshOptions& options,
              ReadMeshResult& out)
      : path_(path), in_(data), options_(options), out_(out), builder_(path) {}

  Status read() {
    bool have_version = false, have_end = false;
    while (!have_end) {
      skip_comments();
      const int line_no = in_.line();
      const std::string_view keyword = in_.token();
      if (keyword.empty()) break;
      if (iequals(keyword, "MeshVersionFormatted")) {
        std::int64_t v = 0;
        if (!in_.integer(v) || v < 1 || v > 4) return error(line_no, "bad MeshVersionFormatted");
        have_version = true;
      } else if (!have_version) {
        return error(line_no, "not a MEDIT file: no MeshVersionFormatted first");
      } else if (iequals(keyword, "Dimension")) {
        std::int64_t d = 0;
        if (!in_.integer(d)) return error(line_no, "bad Dimension");
        if (d != 3) {
          return Status::error(ErrorCode::kUnsupportedFormat,
                               path_ + ": Dimension " + std::to_string(d) + " is not read (3 is)");
        }
      } else if (iequals(keyword, "Vertices")) {
        VOXMESH_RETURN_IF_ERROR(read_vertices(line_no));
      } else if (iequals(keyword, "End")) {
        have_end = true;
      } else if (const mesh::CellTypeInfo* type = cell_type_by_medit_section(keyword)) {
        VOXMESH_RETURN_IF_ERROR(read_cells(line_no, *type));
      } else if (iequals(keyword, "Edges")) {
        VOXMESH_RETURN_IF_ERROR(skip_entries(line_no, "Edges", 3, /*cells=*/true));
      } else {
        const FlagSection* flags = nullptr;
        for (const FlagSection& f : kFlagSections) {
          if (iequals(keyword, f.name)) flags = &f;
        }
        if (flags == nullptr) {
          return error(line_no, "unknown keyword '" + std::string(keyword.substr(0, 40)) + "'");
        }
        VOXMESH_RETURN_IF_ERROR(skip_entries(line_no, flags->name, flags->numbers, false));
      }
    }
    if (!have_version) return error(in_.line(), "empty file: no MeshVersionFormatted");
    if (!have_end) {
      return Status::error(ErrorCode::kCorruptFile,
                           path_ + " has no End keyword (truncated file?)");
    }
    Result<mesh::Mesh> m = builder_.finish();
    if (!m) return m.status();
    out_.mesh = std::move(*m);
    return Status::ok();
  }

 private:
  Status error(int line, const std::string& what) const { return corrupt_at(path_, line, what); }

  void skip_comments() {
    in_.skip_space();
    while (!in_.at_end() && peek_hash()) {
      in_.line_text();
      in_.skip_space();
    }
  }
  bool peek_hash() {
    ByteCursor probe = in_;
    const std::string_view t = probe.token();
    return !t.empty() && t.front() == '#';
  }

  Status count(int line_no, const char* section, std::int64_t& n) {
    skip_comments();
    if (!in_.integer(n) || n < 0) {
      return error(line_no, std::string("bad entry count after ") + section);
    }
    return Status::ok();
  }

  Status read_vertices(int line_no) {
    std::int64_t n = 0;
    VOXMESH_RETURN_IF_ERROR(count(line_no, "Vertices", n));
    builder_.reserve(n, 0, in_.remaining());
    for (std::int64_t i = 0; i < n; ++i) {
      double x[3];
      std::int64_t ref = 0;
      if (!in_.real(x[0]) || !in_.real(x[1]) || !in_.real(x[2]) || !in_.integer(ref)) {
        return error(in_.line(), "bad or missing vertex " + std::to_string(i + 1) + " of " +
                                     std::to_string(n) + " (truncated file?)");
      }
      builder_.add_node(builder_.num_nodes() + 1, x);
    }
    return Status::ok();
  }

  Status read_cells(int line_no, const mesh::CellTypeInfo& type) {
    std::int64_t n = 0;
    VOXMESH_RETURN_IF_ERROR(count(line_no, type.medit_section, n));
    builder_.reserve(0, n, in_.remaining());
    std::int64_t nodes[mesh::kMaxCellNodes];
    for (std::int64_t i = 0; i < n; ++i) {
      bool ok = true;
      for (int j = 0; j < type.num_nodes && ok; ++j) ok = in_.integer(nodes[j]);
      std::int64_t ref = 0;
      ok = ok && in_.integer(ref);
      if (!ok) {
        return error(in_.line(), std::string("bad or missing entry ") + std::to_string(i + 1) +
                                     " of " + std::to_string(n) + " in " + type.medit_section +
                                     " (truncated file?)");
      }
      if (ref < 0 || ref > kMaxLabel) {
        return error(in_.line(),
                     "reference " + std::to_string(ref) + " is not a label in 0..65535");
      }
      builder_.add_cell(-1, type.type, nodes, static_cast<Label>(ref));
    }
    return Status::ok();
  }

  Status skip_entries(int line_no, const char* section, int numbers, bool cells) {
    if (cells && !options_.skip_foreign_cells) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           path_ + ": line " + std::to_string(line_no) + ": " + section +
                               " are not a cell type voxmesh reads");
    }
    std::int64_t n = 0;
    VOXMESH_RETURN_IF_ERROR(count(line_no, section, n));
    for (std::int64_t i = 0; i < n; ++i) {
      for (int j = 0; j < numbers; ++j) {
        if (in_.token().empty()) {
          return error(in_.line(), std::string(section) + " section is truncated");
        }
      }
    }
    if (cells) out_.skipped_cells["line"] += n;
    return Status::ok();
  }

  const std::string& path_;
  ByteCursor in_;
  const ReadMeshOptions& options_;
  ReadMeshResult& out_;
  MeshBuilder builder_;
};

}  // namespace

Status read_medit_mesh(const std::string& path, const ReadMeshOptions& options,
                       ReadMeshResult& out) {
  Result<std::string> data = read_whole_file(path);
  if (!data) return data.status();
  return MeditReader(path, *data, options, out).read();
}

}  // namespace voxmesh::io
