// voxmesh_naive_emitter: the program a user would write in an afternoon to turn a label
// image into 5 tetrahedra per voxel, kept as a yardstick for the whole
// `voxmesh mesh IMAGE -o OUT.vtu --element tet5` process (tools/bench-vs-naive runs the
// two side by side).
//
// What it does: reads the image with voxmesh::io::read_label_image (the reader voxmesh
// uses, so the read phases compare); numbers one node per voxel corner used by a
// non-background voxel through a full-lattice int32 map (slice by slice, x fastest);
// places the nodes at physical LPS coordinates (a voxel corner is continuous index - 1/2);
// emits 5 tets per voxel, the split alternating with voxel parity so shared faces match,
// positively oriented also in mirrored frames; writes a binary VTU by hand (appended raw,
// header_type UInt64, Float64 points, Int32 connectivity and offsets, UInt8 types, UInt16
// cell data "label") with fwrite through a 16 MiB buffer. Single-threaded.
//
// What it does not do: no label selection (every non-zero label is meshed), no bricks
// (one voxel per element), no node shifting, no RAS output, no verification of the
// elements, no quality statistics, no bandwidth, no atomic write (a failed write can leave
// a partial file). Little-endian hosts only (the VTU says LittleEndian).
//
// Usage: voxmesh_naive_emitter IMAGE OUT.vtu
// Prints the counts and "read X s, mesh Y s, write Z s, total T s".
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

#include "voxmesh/io/image_io.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Voxel corners in VTK hexahedron order, as offsets in the node lattice.
constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
// 5-tet splits: even voxels (i+j+k even) have the central tet on corners 1 3 4 6, odd
// voxels on 0 2 5 7, so every face diagonal joins two odd-parity lattice nodes.
int tets[2][5][4] = {{{1, 3, 4, 6}, {0, 1, 3, 4}, {2, 1, 3, 6}, {5, 1, 4, 6}, {7, 3, 4, 6}},
                     {{0, 2, 5, 7}, {1, 0, 2, 5}, {3, 0, 2, 7}, {4, 0, 5, 7}, {6, 2, 5, 7}}};

// Positive volume in physical space: positive in index space, negative if mirrored.
void orient_tets(bool mirrored) {
  for (auto& split : tets) {
    for (auto& t : split) {
      int a[3], b[3], c[3];
      for (int d = 0; d < 3; ++d) {
        a[d] = kCorner[t[1]][d] - kCorner[t[0]][d];
        b[d] = kCorner[t[2]][d] - kCorner[t[0]][d];
        c[d] = kCorner[t[3]][d] - kCorner[t[0]][d];
      }
      const int det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                      a[2] * (b[0] * c[1] - b[1] * c[0]);
      if ((det > 0) == mirrored) std::swap(t[1], t[2]);
    }
  }
}

bool write_vtu(const char* path, const std::vector<double>& points,
               const std::vector<std::int32_t>& conn, const std::vector<std::uint16_t>& labels) {
  const std::uint64_t np = points.size() / 3, nc = labels.size();
  // Appended blocks in file order: points, connectivity, offsets, types, label.
  const std::uint64_t bytes[5] = {np * 24, nc * 16, nc * 4, nc, nc * 2};
  std::uint64_t at[5] = {0};
  for (int b = 1; b < 5; ++b) at[b] = at[b - 1] + 8 + bytes[b - 1];
  std::vector<char> buffer(1 << 24);
  std::FILE* f = std::fopen(path, "wb");
  if (!f) return false;
  std::setvbuf(f, buffer.data(), _IOFBF, buffer.size());
  std::fprintf(f,
               "<?xml version=\"1.0\"?>\n"
               "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
               "header_type=\"UInt64\">\n<UnstructuredGrid>\n"
               "<Piece NumberOfPoints=\"%llu\" NumberOfCells=\"%llu\">\n"
               "<CellData Scalars=\"label\">\n<DataArray type=\"UInt16\" Name=\"label\" "
               "format=\"appended\" offset=\"%llu\"/>\n</CellData>\n"
               "<Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
               "format=\"appended\" offset=\"%llu\"/>\n</Points>\n<Cells>\n"
               "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" "
               "offset=\"%llu\"/>\n"
               "<DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"%llu\"/>\n"
               "<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"%llu\"/>\n"
               "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_",
               (unsigned long long)np, (unsigned long long)nc, (unsigned long long)at[4],
               (unsigned long long)at[0], (unsigned long long)at[1], (unsigned long long)at[2],
               (unsigned long long)at[3]);
  std::fwrite(&bytes[0], 8, 1, f);
  std::fwrite(points.data(), 1, bytes[0], f);
  std::fwrite(&bytes[1], 8, 1, f);
  std::fwrite(conn.data(), 1, bytes[1], f);
  // Offsets (end of each cell) and types are not stored: made a chunk at a time.
  std::vector<std::int32_t> offsets(1 << 20);
  std::fwrite(&bytes[2], 8, 1, f);
  for (std::uint64_t c = 0; c < nc; c += offsets.size()) {
    const std::uint64_t n = std::min<std::uint64_t>(offsets.size(), nc - c);
    for (std::uint64_t i = 0; i < n; ++i) offsets[i] = static_cast<std::int32_t>(4 * (c + i + 1));
    std::fwrite(offsets.data(), 4, n, f);
  }
  const std::vector<std::uint8_t> types(1 << 20, 10);  // VTK_TETRA
  std::fwrite(&bytes[3], 8, 1, f);
  for (std::uint64_t c = 0; c < nc; c += types.size())
    std::fwrite(types.data(), 1, std::min<std::uint64_t>(types.size(), nc - c), f);
  std::fwrite(&bytes[4], 8, 1, f);
  std::fwrite(labels.data(), 1, bytes[4], f);
  std::fputs("\n</AppendedData>\n</VTKFile>\n", f);
  const bool ok = !std::ferror(f);
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s IMAGE OUT.vtu\n", argv[0]);
    return 2;
  }
  const auto t0 = Clock::now();
  auto read = voxmesh::io::read_label_image(argv[1]);
  if (!read) {
    std::fprintf(stderr, "error: %s\n", read.status().message().c_str());
    return 3;
  }
  const voxmesh::image::LabelImage& image = *read;
  const auto t1 = Clock::now();

  const auto& g = image.geometry();
  const std::int64_t nx = g.size()[0], ny = g.size()[1], nz = g.size()[2];
  const std::int64_t lx = nx + 1, ly = ny + 1, lz = nz + 1;
  std::vector<std::int32_t> node(lx * ly * lz, -1);
  std::int64_t voxels = 0;
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        if (image.at(i, j, k) == 0) continue;
        ++voxels;
        for (const auto& c : kCorner) node[(i + c[0]) + lx * ((j + c[1]) + ly * (k + c[2]))] = 0;
      }
  if (voxels * 20 > std::numeric_limits<std::int32_t>::max()) {
    std::fprintf(stderr, "error: %lld voxels are too many for Int32 connectivity offsets\n",
                 (long long)voxels);
    return 3;
  }
  std::vector<double> points;
  std::int32_t nodes = 0;
  for (std::int64_t k = 0; k < lz; ++k)
    for (std::int64_t j = 0; j < ly; ++j)
      for (std::int64_t i = 0; i < lx; ++i) {
        std::int32_t& n = node[i + lx * (j + ly * k)];
        if (n < 0) continue;
        n = nodes++;
        const Eigen::Vector3d p = g.index_to_physical(Eigen::Vector3d(i - 0.5, j - 0.5, k - 0.5));
        points.insert(points.end(), {p[0], p[1], p[2]});
      }
  orient_tets(g.is_mirrored());
  std::vector<std::int32_t> conn;
  std::vector<std::uint16_t> labels;
  conn.reserve(voxels * 20);
  labels.reserve(voxels * 5);
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::uint16_t label = image.at(i, j, k);
        if (label == 0) continue;
        std::int32_t v[8];
        for (int c = 0; c < 8; ++c)
          v[c] = node[(i + kCorner[c][0]) + lx * ((j + kCorner[c][1]) + ly * (k + kCorner[c][2]))];
        for (const auto& t : tets[(i + j + k) & 1]) {
          for (int c : t) conn.push_back(v[c]);
          labels.push_back(label);
        }
      }
  const auto t2 = Clock::now();

  if (!write_vtu(argv[2], points, conn, labels)) {
    std::perror(argv[2]);
    return 1;
  }
  const auto t3 = Clock::now();
  std::printf("voxels %lld, nodes %d, tets %zu, tissue volume %.6g mm^3\n", (long long)voxels,
              nodes, labels.size(), voxels * g.voxel_volume());
  std::printf("read %.3f s, mesh %.3f s, write %.3f s, total %.3f s\n", seconds(t0, t1),
              seconds(t1, t2), seconds(t2, t3), seconds(t0, t3));
  return 0;
}
