// Binary STL (.stl): the surface format of CAD, 3-D printing and most viewers.
//
//   80-byte header       text naming voxmesh and the frame, zero-padded; never starts with
//                        "solid" (readers take such files for ASCII STL)
//   uint32               number of triangles
//   per triangle         float32 normal[3], float32 vertex[3][3], uint16 attribute 0
//
// All little-endian, as the format defines it. Triangles are written as they are; each
// quad as the two triangles of its table entry (cell_type.h: 0-1-2 and 0-2-3), both wound
// like the quad. The normal is the unit normal (p1-p0) x (p2-p0) / |...| of the triangle
// in the output frame, computed in double, or 0 0 0 for a degenerate triangle (what
// readers expect for "no normal"). STL has no labels, no node sharing and no attributes:
// the file is only the triangles. Volume cells are refused: extract the boundary first.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "mesh_writers.h"

namespace voxmesh::io {
namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kTriangleBytes = 50;

void put_le32(unsigned char* at, std::uint32_t v) {
  at[0] = static_cast<unsigned char>(v);
  at[1] = static_cast<unsigned char>(v >> 8);
  at[2] = static_cast<unsigned char>(v >> 16);
  at[3] = static_cast<unsigned char>(v >> 24);
}

void put_le_float(unsigned char* at, double v) {
  const float f = static_cast<float>(v);
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  put_le32(at, bits);
}

// One 50-byte record for the triangle (a, b, c).
void put_triangle(OutputFile& out, const double* a, const double* b, const double* c) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x = length > 0 ? x / length : 0.0;
  unsigned char record[kTriangleBytes];
  for (int k = 0; k < 3; ++k) put_le_float(record + 4 * k, n[k]);
  const double* corners[3] = {a, b, c};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) put_le_float(record + 12 + 12 * i + 4 * k, corners[i][k]);
  }
  record[48] = 0;  // attribute byte count
  record[49] = 0;
  out.put(record, sizeof record);
}

}  // namespace

Status write_stl_mesh(const mesh::Mesh& m, const std::string& path,
                      const MeshWriteOptions& options) {
  const std::int64_t volume_cell = first_cell_of_dimension(m, 3);
  if (volume_cell >= 0) {
    return Status::error(ErrorCode::kUnsupportedFormat,
                         "cannot write " + path + ": STL holds surface triangles only, but cell " +
                             std::to_string(volume_cell) + " is a " +
                             mesh::cell_type_name(m.cell_type(volume_cell)) +
                             " (a volume cell); write its boundary surface instead");
  }
  std::uint64_t num_triangles = 0;
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    num_triangles += static_cast<std::uint64_t>(mesh::cell_info(m.cell_type(c)).num_tets);
  }
  if (num_triangles > UINT32_MAX) {
    return Status::error(ErrorCode::kTooLarge, "cannot write " + path + ": " +
                                                   std::to_string(num_triangles) +
                                                   " triangles; STL counts at most 2^32 - 1");
  }
  const FramePoints pts(m, options.frame);
  return write_atomically(path, [&](OutputFile& out) {
    unsigned char header[kHeaderBytes + 4] = {};
    const std::string text =
        std::string("voxmesh binary STL, mm, frame ") + frame_record(pts.frame());
    std::memcpy(header, text.data(), text.size());  // < 80 bytes
    put_le32(header + kHeaderBytes, static_cast<std::uint32_t>(num_triangles));
    out.put(header, sizeof header);
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      const mesh::CellTypeInfo& info = mesh::cell_info(m.cell_type(c));
      const Index* nodes = m.cell_nodes(c);
      for (int t = 0; t < info.num_tets; ++t) {
        put_triangle(out, pts.point(nodes[info.tets[t][0]]), pts.point(nodes[info.tets[t][1]]),
                     pts.point(nodes[info.tets[t][2]]));
      }
    }
    return Status::ok();
  });
}

}  // namespace voxmesh::io
