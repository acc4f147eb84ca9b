#include "vista_mesh.h"

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "mesh_writers.h"
#include "vista_attributes.h"
#include "vista_session.h"
#include "voxmesh/io/atomic_file.h"

namespace voxmesh::io {

namespace {

constexpr int kVertexFields = 5;     // type, x, y, z, unused
constexpr int kPrimitiveFields = 9;  // vcnt, id[8]
constexpr int kHexLabelOffset = 100;

// The file is written by hand rather than by building libvistaio graphs and calling
// VistaIOWriteFile: libvistaio allocates one node per point and per cell and packs them
// field by field, which for a 5 M element mesh took ~8 s and 1.2 GB; streaming the same
// bytes takes a fraction of that with a 1 MiB buffer. The bytes are the ones libvistaio
// writes (header text, attribute order, quoting, big-endian records; checked in
// tests/io/test_vista.cpp), and read_vista_mesh reads them back through libvistaio.

// Big-endian output through one buffer.
class BigEndianWriter {
 public:
  explicit BigEndianWriter(FILE* f) : f_(f) { buffer_.reserve(kCapacity + 64); }
  void put_bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    buffer_.insert(buffer_.end(), b, b + n);
    if (buffer_.size() >= kCapacity) flush();
  }
  void put_u32(std::uint32_t v) {
    const unsigned char b[4] = {static_cast<unsigned char>(v >> 24),
                                static_cast<unsigned char>(v >> 16),
                                static_cast<unsigned char>(v >> 8), static_cast<unsigned char>(v)};
    put_bytes(b, 4);
  }
  void put_i32(std::int32_t v) { put_u32(static_cast<std::uint32_t>(v)); }
  void put_float(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    put_u32(bits);
  }
  // False once any write failed.
  bool flush() {
    if (!buffer_.empty() && ok_) {
      ok_ = std::fwrite(buffer_.data(), 1, buffer_.size(), f_) == buffer_.size();
    }
    buffer_.clear();
    return ok_;
  }

 private:
  static constexpr std::size_t kCapacity = 1 << 20;
  FILE* f_;
  std::vector<unsigned char> buffer_;
  bool ok_ = true;
};

// The attribute header exactly as VistaIOWriteFile formats it for these two graphs
// (data/length first, then the graph's own attributes, then ours in insertion order).
std::string mesh_header(std::int64_t num_points, std::int64_t num_cells, const std::string& voxel,
                        const char* frame) {
  const std::int64_t vertex_bytes = num_points * (8 + kVertexFields * 4);
  const std::int64_t primitive_bytes = num_cells * (8 + kPrimitiveFields * 4);
  std::ostringstream h;
  // clang-format off: one attribute per line, as in the file
  h << "V-data 2 {\n"
    << "\tgraph: graph {\n"
    << "\t\tdata: 0\n"
    << "\t\tlength: " << vertex_bytes << "\n"
    << "\t\tuseWeights: 0\n"
    << "\t\tsize: " << num_points << "\n"
    << "\t\tnfields: 5\n"
    << "\t\trepn: float\n"
    << "\t\tconvention: natural\n"
    << "\t\tcomponent_interp: vertex\n"
    << "\t\tvoxel: \"" << voxel << "\"\n"
    << "\t\tframe: " << frame << "\n"
    << "\t}\n"
    << "\tgraph: graph {\n"
    << "\t\tdata: " << vertex_bytes << "\n"
    << "\t\tlength: " << primitive_bytes << "\n"
    << "\t\tuseWeights: 0\n"
    << "\t\tsize: " << num_cells << "\n"
    << "\t\tnfields: 9\n"
    << "\t\trepn: long\n"
    << "\t\tmatprops: image {\n"
    << "\t\t\tdata: " << vertex_bytes + primitive_bytes << "\n"
    << "\t\t\tlength: " << num_cells << "\n"
    << "\t\t\tnrows: 1\n"
    << "\t\t\tncolumns: " << num_cells << "\n"
    << "\t\t\trepn: ubyte\n"
    << "\t\t\tcomponent_repn: scalar\n"
    << "\t\t\tcomponent_interp: \"element label\"\n"
    << "\t\t}\n"
    << "\t\tcomponent_interp: primitive\n"
    << "\t\tprimitive_interp: volume\n"
    << "\t\timplicit_links: true\n"
    << "\t}\n"
    << "}\n"
    << "\f\n";
  // clang-format on
  return h.str();
}

Status invalid(const std::string& path, const std::string& what) {
  return Status::error(ErrorCode::kInvalidArgument, "cannot write " + path + ": " + what);
}

const char* graph_repn_name(VistaIOGraph g) { return VistaIORepnName(VistaIONodeRepn(g)); }

}  // namespace

Status write_vista_mesh(const mesh::Mesh& mesh, const std::string& path,
                        const MeshWriteOptions& options) {
  const std::int64_t num_points = mesh.num_points();
  const std::int64_t num_cells = mesh.num_cells();
  if (num_cells == 0 || num_points == 0) return invalid(path, "the mesh has no cells");
  if (mesh.points.size() % 3 != 0) return invalid(path, "points size is not a multiple of 3");
  if (num_points > INT_MAX || num_cells > INT_MAX) {
    return Status::error(ErrorCode::kTooLarge, "cannot write " + path +
                                                   ": Vista graphs take at most " +
                                                   std::to_string(INT_MAX) + " nodes");
  }
  if (!mesh.uniform_type && (static_cast<std::int64_t>(mesh.cell_types.size()) != num_cells ||
                             static_cast<std::int64_t>(mesh.offsets.size()) != num_cells + 1)) {
    return invalid(path, "a mixed mesh needs one type per cell and #cells + 1 offsets");
  }

  // Per cell: node count, start in the connectivity and stored label, checked here so
  // that the libvistaio part can trust them.
  std::vector<std::uint8_t> vcnt(static_cast<std::size_t>(num_cells));
  std::vector<std::int64_t> begins(static_cast<std::size_t>(num_cells));
  std::vector<std::uint8_t> stored(static_cast<std::size_t>(num_cells));
  const std::int64_t connectivity_size = static_cast<std::int64_t>(mesh.connectivity.size());
  for (std::int64_t c = 0; c < num_cells; ++c) {
    const mesh::CellType t = mesh.cell_type(c);
    if (mesh::cell_dimension(t) != 3) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           "cannot write " + path +
                               ": the Vista FE mesh layout holds volume cells only (tetrahedra, "
                               "hexahedra), cell " +
                               std::to_string(c) + " is a " + mesh::cell_type_name(t) +
                               " (a surface cell); use .vtu, .msh or .obj for surfaces");
    }
    if (t != mesh::CellType::kTetrahedron && t != mesh::CellType::kHexahedron) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           "cannot write " + path +
                               ": the Vista FE mesh layout holds only "
                               "tetrahedra and hexahedra, cell " +
                               std::to_string(c) + " is a " + mesh::cell_type_name(t));
    }
    const int n = mesh::num_cell_nodes(t);
    const std::int64_t begin = mesh.cell_begin(c);
    if (begin < 0 || begin + n > connectivity_size) {
      return invalid(path, "cell " + std::to_string(c) + " lies outside the connectivity");
    }
    const int label =
        mesh.labels[c] +
        (t == mesh::CellType::kHexahedron && options.vista_hex_label_offset ? kHexLabelOffset : 0);
    if (label > 255) {
      return Status::error(ErrorCode::kTooLarge,
                           "cannot write " + path +
                               ": Vista stores element labels as ubyte (0..255), but cell " +
                               std::to_string(c) + " has label " + std::to_string(mesh.labels[c]) +
                               (label != mesh.labels[c] ? " (" + std::to_string(label) +
                                                              " with vgrid's +100 for "
                                                              "hexahedra)"
                                                        : std::string()) +
                               "; renumber the labels or use another format");
    }
    vcnt[c] = static_cast<std::uint8_t>(n);
    begins[c] = begin;
    stored[c] = static_cast<std::uint8_t>(label);
  }
  for (Index id : mesh.connectivity) {
    if (id < 0 || id >= num_points) {
      return invalid(path, "connectivity refers to node " + std::to_string(id) + " outside [0, " +
                               std::to_string(num_points) + ")");
    }
  }

  // libvistaio 1.2 reads data offsets and lengths as 32-bit ints.
  const std::int64_t binary_bytes =
      num_points * (8 + kVertexFields * 4) + num_cells * (8 + kPrimitiveFields * 4 + 1);
  if (binary_bytes > INT_MAX) {
    return Status::error(ErrorCode::kTooLarge,
                         "cannot write " + path + ": the mesh needs " +
                             std::to_string(binary_bytes >> 20) +
                             " MiB of Vista data; Vista readers take at most 2 GiB per file");
  }

  AtomicFile file(path);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  FILE* f = std::fopen(file.temp_path().c_str(), "wb");
  if (f == nullptr) {
    return Status::error(ErrorCode::kIoError,
                         "cannot create " + file.temp_path() + ": " + std::strerror(errno));
  }
  BigEndianWriter out(f);
  const FramePoints pts(mesh, options.frame);
  const std::string header =
      mesh_header(num_points, num_cells, vista::format_exact3(options.vista_voxel),
                  frame_record(options.frame));
  out.put_bytes(header.data(), header.size());
  // Vertex graph: index, no links, (type 1.0, x, y, z, 0) as float32.
  for (std::int64_t i = 0; i < num_points; ++i) {
    out.put_i32(static_cast<std::int32_t>(i + 1));
    out.put_i32(0);
    out.put_float(1.0f);
    const double* p = pts.point(i);
    out.put_float(static_cast<float>(p[0]));
    out.put_float(static_cast<float>(p[1]));
    out.put_float(static_cast<float>(p[2]));
    out.put_float(0.0f);
  }
  // Primitives graph: index, no links, (vcnt, 8 ids 1-based, unused 0) as int32.
  for (std::int64_t c = 0; c < num_cells; ++c) {
    out.put_i32(static_cast<std::int32_t>(c + 1));
    out.put_i32(0);
    const int n = vcnt[c];
    out.put_i32(n);
    const Index* ids = mesh.connectivity.data() + begins[c];
    for (int k = 0; k < 8; ++k) out.put_i32(k < n ? ids[k] + 1 : 0);
  }
  out.put_bytes(stored.data(), stored.size());  // matprops
  const bool written = out.flush();
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    return Status::error(ErrorCode::kIoError, "cannot write " + path + ": " +
                                                  std::strerror(written ? errno : write_errno));
  }
  return file.commit();
}

Result<mesh::Mesh> read_vista_mesh(const std::string& path,
                                   std::optional<image::Convention>* recorded_frame) {
  vista::Session session;
  auto list = session.read_file(path);
  if (!list) return list.status();
  auto corrupt = [&](const std::string& what) {
    return Status::error(ErrorCode::kCorruptFile, path + ": " + what);
  };

  std::vector<VistaIOGraph> graphs;
  VistaIOAttrListPosn posn;
  for (VistaIOFirstAttr(list->get(), &posn); VistaIOAttrExists(&posn); VistaIONextAttr(&posn)) {
    if (VistaIOGetAttrRepn(&posn) == VistaIOGraphRepn) {
      graphs.push_back(static_cast<VistaIOGraph>(posn.ptr->value));
    }
  }
  if (graphs.size() < 2) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " holds " + std::to_string(graphs.size()) +
                             " graphs; a Vista FE mesh has a vertex graph and a primitives graph");
  }
  if (graphs.size() > 2) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         path + " holds " + std::to_string(graphs.size()) +
                             " graphs (a distributed mesh?); only the two-graph layout is read");
  }
  VistaIOGraph vertices = graphs[0];
  VistaIOGraph primitives = graphs[1];
  const VistaIORepnKind vrepn = VistaIONodeRepn(vertices);
  if ((vrepn != VistaIOFloatRepn && vrepn != VistaIODoubleRepn) ||
      VistaIOGraphNFields(vertices) < 4) {
    return corrupt(std::string("vertex graph must be repn float with at least 4 fields, it is ") +
                   graph_repn_name(vertices) + " with " +
                   std::to_string(VistaIOGraphNFields(vertices)));
  }
  if (VistaIONodeRepn(primitives) != VistaIOLongRepn ||
      VistaIOGraphNFields(primitives) != kPrimitiveFields) {
    return corrupt(std::string("primitives graph must be repn long with 9 fields, it is ") +
                   graph_repn_name(primitives) + " with " +
                   std::to_string(VistaIOGraphNFields(primitives)));
  }
  VistaIOString frame_text = nullptr;
  std::optional<image::Convention> frame;
  if (VistaIOGetAttr(VistaIOGraphAttrList(vertices), "frame", nullptr, VistaIOStringRepn,
                     &frame_text) == VistaIOAttrFound) {
    frame = parse_frame_record(frame_text != nullptr ? frame_text : "");
    if (!frame) {
      return corrupt(std::string("the vertex graph's frame is '") +
                     (frame_text != nullptr ? frame_text : "") + "'; expected LPS or RAS");
    }
  }
  if (recorded_frame != nullptr) *recorded_frame = frame;
  // The read filter has already required indices 1..size without holes.
  const int num_points = VistaIOGraphNSize(vertices);
  const int num_cells = VistaIOGraphNSize(primitives);

  VistaIOImage matprops = nullptr;
  for (VistaIOFirstAttr(VistaIOGraphAttrList(primitives), &posn); VistaIOAttrExists(&posn);
       VistaIONextAttr(&posn)) {
    if (std::strcmp(VistaIOGetAttrName(&posn), "matprops") == 0 &&
        VistaIOGetAttrRepn(&posn) == VistaIOImageRepn) {
      matprops = static_cast<VistaIOImage>(posn.ptr->value);
    }
  }
  if (matprops == nullptr) return corrupt("the primitives graph has no matprops element labels");
  if (VistaIOPixelRepn(matprops) != VistaIOUByteRepn ||
      VistaIOImageNPixels(matprops) != num_cells) {
    return corrupt("matprops must be a ubyte image with one label per primitive (" +
                   std::to_string(num_cells) + "), it has " +
                   std::to_string(VistaIOImageNPixels(matprops)) + " " +
                   VistaIOPixelRepnName(matprops) + " values");
  }

  mesh::Mesh out;
  out.points.resize(static_cast<std::size_t>(num_points) * 3);
  for (int i = 0; i < num_points; ++i) {
    VistaIONode node = VistaIOGraphGetNode(vertices, i + 1);
    if (node == nullptr) return corrupt("vertex " + std::to_string(i + 1) + " is missing");
    for (int k = 0; k < 3; ++k) {
      out.points[3 * i + k] = vrepn == VistaIOFloatRepn
                                  ? reinterpret_cast<const VistaIOFloat*>(node->data)[1 + k]
                                  : reinterpret_cast<const VistaIODouble*>(node->data)[1 + k];
    }
  }
  const auto* labels = static_cast<const VistaIOUByte*>(VistaIOImageData(matprops));
  out.labels.reserve(static_cast<std::size_t>(num_cells));
  bool has_tets = false, has_hexes = false;
  for (int c = 0; c < num_cells; ++c) {
    VistaIONode node = VistaIOGraphGetNode(primitives, c + 1);
    const int vcnt = node ? reinterpret_cast<const VistaIOLong*>(node->data)[0] : -1;
    has_tets |= vcnt == 4;
    has_hexes |= vcnt == 8;
  }
  if (has_tets != has_hexes) {
    out.set_uniform(has_tets ? mesh::CellType::kTetrahedron : mesh::CellType::kHexahedron);
    out.connectivity.reserve(static_cast<std::size_t>(num_cells) * (has_tets ? 4 : 8));
  }
  for (int c = 0; c < num_cells; ++c) {
    VistaIONode node = VistaIOGraphGetNode(primitives, c + 1);
    if (node == nullptr) return corrupt("primitive " + std::to_string(c + 1) + " is missing");
    const auto* d = reinterpret_cast<const VistaIOLong*>(node->data);
    const int vcnt = d[0];
    if (vcnt != 4 && vcnt != 8) {
      return corrupt("primitive " + std::to_string(c + 1) + " has " + std::to_string(vcnt) +
                     " vertices; only tetrahedra (4) and hexahedra (8) are supported");
    }
    Index ids[8];
    for (int k = 0; k < vcnt; ++k) {
      const VistaIOLong id = d[1 + k];
      if (id < 1 || id > num_points) {
        return corrupt("primitive " + std::to_string(c + 1) + " refers to vertex " +
                       std::to_string(id) + " outside 1.." + std::to_string(num_points));
      }
      ids[k] = id - 1;
    }
    out.add_cell(vcnt == 4 ? mesh::CellType::kTetrahedron : mesh::CellType::kHexahedron, ids,
                 labels[c]);
  }
  return out;
}

}  // namespace voxmesh::io
