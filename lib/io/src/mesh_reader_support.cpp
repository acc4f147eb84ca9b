// The shared pieces of the .msh, .inp and .mesh readers (mesh_reader_support.h).
#include "mesh_reader_support.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <unordered_map>

namespace voxmesh::io {

Result<std::string> read_whole_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return Status::error(ErrorCode::kFileNotFound,
                         "cannot open mesh " + path + ": " + std::strerror(errno));
  }
  std::string data;
  char buffer[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) data.append(buffer, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return Status::error(ErrorCode::kIoError, "cannot read mesh " + path);
  return data;
}

// ---- ByteCursor ---------------------------------------------------------------------------

void ByteCursor::skip_space() {
  while (pos_ < data_.size()) {
    const char c = data_[pos_];
    if (c == '\n') {
      ++line_;
    } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
      break;
    }
    ++pos_;
  }
}

std::string_view ByteCursor::token() {
  skip_space();
  const std::size_t begin = pos_;
  while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  return data_.substr(begin, pos_ - begin);
}

std::string_view ByteCursor::line_text() {
  const std::size_t begin = pos_;
  const std::size_t nl = data_.find('\n', pos_);
  const std::size_t end = nl == std::string_view::npos ? data_.size() : nl;
  pos_ = nl == std::string_view::npos ? data_.size() : nl + 1;
  if (nl != std::string_view::npos) ++line_;
  std::string_view text = data_.substr(begin, end - begin);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  return text;
}

bool ByteCursor::integer(std::int64_t& v) {
  const std::string_view t = token();
  if (t.empty()) return false;
  const char* begin = t.data() + (t.front() == '+' ? 1 : 0);
  const auto r = std::from_chars(begin, t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool ByteCursor::real(double& v) {
  const std::string_view t = token();
  if (t.empty()) return false;
  const char* begin = t.data() + (t.front() == '+' ? 1 : 0);
  const auto r = std::from_chars(begin, t.data() + t.size(), v);
  // Fortran-style exponents ("1.0D+01") are not ours to guess: refused as not a number.
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

bool ByteCursor::skip_bytes(std::size_t n) {
  if (remaining() < n) return false;
  for (std::size_t i = pos_; i < pos_ + n; ++i) line_ += data_[i] == '\n';
  pos_ += n;
  return true;
}

bool ByteCursor::skip_past(std::string_view text) {
  const std::size_t at = data_.find(text, pos_);
  if (at == std::string_view::npos) return false;
  return skip_bytes(at + text.size() - pos_);
}

// ---- MeshBuilder --------------------------------------------------------------------------

void MeshBuilder::reserve(std::int64_t nodes, std::int64_t cells, std::size_t bytes_left) {
  // A node takes at least 4 bytes of a file (binary 2.2: 28), a cell at least 2 per node.
  const auto bound = static_cast<std::int64_t>(bytes_left / 4);
  if (nodes > 0) {
    const auto n = static_cast<std::size_t>(std::min(nodes, bound));
    node_ids_.reserve(n);
    points_.reserve(3 * n);
  }
  if (cells > 0) {
    const auto n = static_cast<std::size_t>(std::min(cells, bound));
    cell_ids_.reserve(n);
    types_.reserve(n);
    labels_.reserve(n);
  }
}

void MeshBuilder::add_node(std::int64_t id, const double xyz[3]) {
  node_ids_.push_back(id);
  points_.insert(points_.end(), xyz, xyz + 3);
}

void MeshBuilder::add_cell(std::int64_t id, mesh::CellType type, const std::int64_t* file_nodes,
                           Label label) {
  const mesh::CellTypeInfo& info = mesh::cell_info(type);
  std::int64_t vtk[mesh::kMaxCellNodes];
  // The writers put VTK node order[j] at file position j; undo that.
  for (int j = 0; j < info.num_nodes; ++j) vtk[info.fe_order[j]] = file_nodes[j];
  cell_ids_.push_back(id);
  types_.push_back(type);
  labels_.push_back(label);
  conn_.insert(conn_.end(), vtk, vtk + info.num_nodes);
}

Result<mesh::Mesh> MeshBuilder::finish() {
  const std::int64_t np = num_nodes();
  const std::int64_t nc = num_cells();
  if (np > kMaxIndex || nc > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge,
                         where_ + " has more nodes or cells than the 32-bit index limit");
  }
  // File id -> index: the identity for ids 1..N in order (every file we write), else a map.
  bool sequential = true;
  for (std::int64_t p = 0; p < np && sequential; ++p) sequential = node_ids_[p] == p + 1;
  std::unordered_map<std::int64_t, Index> index_of;
  if (!sequential) {
    index_of.reserve(static_cast<std::size_t>(np));
    for (std::int64_t p = 0; p < np; ++p) {
      if (!index_of.emplace(node_ids_[p], static_cast<Index>(p)).second) {
        return Status::error(
            ErrorCode::kCorruptFile,
            where_ + ": node id " + std::to_string(node_ids_[p]) + " is defined twice");
      }
    }
  }
  mesh::Mesh m;
  m.points = std::move(points_);
  std::vector<std::int64_t> order(static_cast<std::size_t>(nc));
  std::iota(order.begin(), order.end(), std::int64_t{0});
  if (!std::is_sorted(cell_ids_.begin(), cell_ids_.end())) {
    std::stable_sort(order.begin(), order.end(),
                     [&](std::int64_t a, std::int64_t b) { return cell_ids_[a] < cell_ids_[b]; });
  }
  std::vector<std::int64_t> start(static_cast<std::size_t>(nc) + 1, 0);
  for (std::int64_t c = 0; c < nc; ++c) start[c + 1] = start[c] + mesh::num_cell_nodes(types_[c]);
  for (std::int64_t k = 0; k < nc; ++k) {
    const std::int64_t c = order[static_cast<std::size_t>(k)];
    if (k > 0 && cell_ids_[c] == cell_ids_[order[k - 1]] && cell_ids_[c] >= 0) {
      return Status::error(
          ErrorCode::kCorruptFile,
          where_ + ": element id " + std::to_string(cell_ids_[c]) + " is defined twice");
    }
    Index nodes[mesh::kMaxCellNodes];
    const int n = mesh::num_cell_nodes(types_[c]);
    for (int i = 0; i < n; ++i) {
      const std::int64_t id = conn_[start[c] + i];
      if (sequential) {
        if (id < 1 || id > np) {
          return Status::error(ErrorCode::kCorruptFile,
                               where_ + ": element " + std::to_string(cell_ids_[c]) +
                                   " refers to node " + std::to_string(id) +
                                   ", which is not defined");
        }
        nodes[i] = static_cast<Index>(id - 1);
      } else {
        const auto it = index_of.find(id);
        if (it == index_of.end()) {
          return Status::error(ErrorCode::kCorruptFile,
                               where_ + ": element " + std::to_string(cell_ids_[c]) +
                                   " refers to node " + std::to_string(id) +
                                   ", which is not defined");
        }
        nodes[i] = it->second;
      }
    }
    m.add_cell(types_[c], nodes, labels_[c]);
  }
  if (nc == 0) m.offsets.assign(1, 0);
  return m;
}

// ---- lookups --------------------------------------------------------------------------------

const mesh::CellTypeInfo* cell_type_by_gmsh_id(std::int64_t id) {
  for (const mesh::CellTypeInfo& info : mesh::kCellTypes) {
    if (info.gmsh_id == id) return &info;
  }
  return nullptr;
}

const mesh::CellTypeInfo* cell_type_by_abaqus_name(std::string_view upper_name) {
  for (const mesh::CellTypeInfo& info : mesh::kCellTypes) {
    if (upper_name == info.abaqus_name) return &info;
  }
  return nullptr;
}

const mesh::CellTypeInfo* cell_type_by_medit_section(std::string_view name) {
  for (const mesh::CellTypeInfo& info : mesh::kCellTypes) {
    if (iequals(name, info.medit_section)) return &info;
  }
  return nullptr;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i])))
      return false;
  }
  return true;
}

std::string to_upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

Status corrupt_at(const std::string& path, int line, const std::string& what) {
  return Status::error(ErrorCode::kCorruptFile,
                       path + ": line " + std::to_string(line) + ": " + what);
}

}  // namespace voxmesh::io
