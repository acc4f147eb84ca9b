// Vista (.v): label images (ours and MIA's) and the SimBio/FieldTrip FE mesh layout,
// checked through our reader (libvistaio), an independent byte-level decoder, and the
// shared referee (meshcheck).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../../lib/io/src/vista_mesh.h"  // private to io: the Vista mesh entry points
#include "util/process.h"
#include "util/synthetic.h"
#include "voxmesh/io/image_io.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/mesh/mesh.h"

// libvistaio's headers are on the include path only when the build gives test_io the
// library's include directories; the direct libvistaio test below needs them.
#if __has_include(<vistaio.h>)
#include <vistaio.h>
#define VOXMESH_TEST_HAS_VISTAIO 1
#endif

namespace voxmesh::io {
namespace {

namespace fs = std::filesystem;

class VistaTest : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  testutil::TempDir dir_;  // fresh per test, removed afterwards
};

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// ---- test meshes --------------------------------------------------------------------

// Structured grid of nx*ny*nz cubes of edge h. Cube (i,j,k) is a hexahedron when
// `hex(i,j,k)`, else six Kuhn tetrahedra around its main diagonal (a conforming split);
// labels vary per cube.
template <class IsHex>
mesh::Mesh grid_mesh(int nx, int ny, int nz, double h, IsHex hex) {
  mesh::Mesh m;
  auto node = [&](int i, int j, int k) {
    return static_cast<Index>(i + (nx + 1) * (j + (ny + 1) * k));
  };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        m.points.push_back(0.5 + i * h);
        m.points.push_back(-3.0 + j * h * 1.5);
        m.points.push_back(10.0 + k * h * 0.75);
      }
  auto volume = [&](const Index* t) {
    const double* p[4];
    for (int a = 0; a < 4; ++a) p[a] = m.point(t[a]);
    double u[3], v[3], w[3];
    for (int a = 0; a < 3; ++a) {
      u[a] = p[1][a] - p[0][a];
      v[a] = p[2][a] - p[0][a];
      w[a] = p[3][a] - p[0][a];
    }
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
           u[2] * (v[0] * w[1] - v[1] * w[0]);
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Label label = static_cast<Label>(1 + (i + 2 * j + 3 * k) % 5);
        if (hex(i, j, k)) {
          const Index c[8] = {node(i, j, k),
                              node(i + 1, j, k),
                              node(i + 1, j + 1, k),
                              node(i, j + 1, k),
                              node(i, j, k + 1),
                              node(i + 1, j, k + 1),
                              node(i + 1, j + 1, k + 1),
                              node(i, j + 1, k + 1)};
          m.add_cell(mesh::CellType::kHexahedron, c, label);
          continue;
        }
        const int step[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        for (const auto& p : perms) {
          int a[3] = {i, j, k};
          Index t[4];
          t[0] = node(a[0], a[1], a[2]);
          for (int s = 0; s < 2; ++s) {
            for (int d = 0; d < 3; ++d) a[d] += step[p[s]][d];
            t[1 + s] = node(a[0], a[1], a[2]);
          }
          t[3] = node(i + 1, j + 1, k + 1);
          if (volume(t) < 0) std::swap(t[1], t[2]);
          m.add_cell(mesh::CellType::kTetrahedron, t, label);
        }
      }
  return m;
}

mesh::Mesh mixed_mesh() {
  return grid_mesh(3, 2, 2, 1.0, [](int i, int, int) { return i == 1; });
}

void expect_same_mesh(const mesh::Mesh& a, const mesh::Mesh& b) {
  ASSERT_EQ(a.num_points(), b.num_points());
  ASSERT_EQ(a.num_cells(), b.num_cells());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    // Vista stores float32 coordinates.
    ASSERT_EQ(b.points[i], static_cast<double>(static_cast<float>(a.points[i]))) << i;
  }
  for (std::int64_t c = 0; c < a.num_cells(); ++c) {
    ASSERT_EQ(a.cell_type(c), b.cell_type(c)) << c;
    ASSERT_EQ(a.labels[c], b.labels[c]) << c;
    for (int k = 0; k < a.cell_size(c); ++k) ASSERT_EQ(a.cell_nodes(c)[k], b.cell_nodes(c)[k]);
  }
}

// ---- independent decoder ------------------------------------------------------------

std::uint32_t be32(const std::string& s, std::size_t at) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data() + at);
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
float be_float(const std::string& s, std::size_t at) {
  const std::uint32_t bits = be32(s, at);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

struct Block {
  std::int64_t data, length;
};

// Checks the byte layout of a Vista mesh file without libvistaio: header, delimiter,
// contiguous data blocks in header order, and big-endian records decoded back.
void check_vista_mesh_bytes(const std::string& file, const mesh::Mesh& m, bool hex_offset) {
  const std::string bytes = read_all(file);
  ASSERT_EQ(bytes.compare(0, 9, "V-data 2 "), 0);
  const std::size_t cut = bytes.find("\f\n");
  ASSERT_NE(cut, std::string::npos);
  const std::string header = bytes.substr(0, cut);
  const std::size_t binary = cut + 2;

  std::vector<Block> blocks;
  const std::regex pair_re("data: (\\d+)\\s+length: (\\d+)");
  for (auto it = std::sregex_iterator(header.begin(), header.end(), pair_re);
       it != std::sregex_iterator(); ++it) {
    blocks.push_back({std::stoll((*it)[1]), std::stoll((*it)[2])});
  }
  ASSERT_EQ(blocks.size(), 3u);  // vertices, primitives, matprops
  std::int64_t expect = 0;
  for (const Block& b : blocks) {
    EXPECT_EQ(b.data, expect);
    expect = b.data + b.length;
  }
  EXPECT_EQ(static_cast<std::int64_t>(bytes.size() - binary), expect);

  for (const char* line :
       {"repn: float", "nfields: 5", "repn: long", "nfields: 9", "convention: natural",
        "component_interp: vertex", "component_interp: primitive", "primitive_interp: volume",
        "implicit_links: true", "matprops: image", "repn: ubyte",
        "component_interp: \"element label\"", "useWeights: 0"}) {
    EXPECT_NE(header.find(line), std::string::npos) << line;
  }
  EXPECT_LT(header.find("repn: float"), header.find("repn: long"));  // vertices first

  const std::size_t np = static_cast<std::size_t>(m.num_points());
  const std::size_t nc = static_cast<std::size_t>(m.num_cells());
  ASSERT_EQ(blocks[0].length, static_cast<std::int64_t>(np * (8 + 5 * 4)));
  ASSERT_EQ(blocks[1].length, static_cast<std::int64_t>(nc * (8 + 9 * 4)));
  ASSERT_EQ(blocks[2].length, static_cast<std::int64_t>(nc));
  for (std::size_t i = 0; i < np; ++i) {
    const std::size_t at = binary + blocks[0].data + i * 28;
    ASSERT_EQ(be32(bytes, at), i + 1);
    ASSERT_EQ(be32(bytes, at + 4), 0u);
    ASSERT_EQ(be_float(bytes, at + 8), 1.0f);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(be_float(bytes, at + 12 + 4 * k), static_cast<float>(m.points[3 * i + k]));
    }
  }
  for (std::size_t c = 0; c < nc; ++c) {
    const std::size_t at = binary + blocks[1].data + c * 44;
    ASSERT_EQ(be32(bytes, at), c + 1);
    ASSERT_EQ(be32(bytes, at + 4), 0u);
    const std::uint32_t vcnt = be32(bytes, at + 8);
    ASSERT_EQ(vcnt, static_cast<std::uint32_t>(m.cell_size(c)));
    for (std::uint32_t k = 0; k < 8; ++k) {
      const std::uint32_t id = be32(bytes, at + 12 + 4 * k);
      ASSERT_EQ(id, k < vcnt ? static_cast<std::uint32_t>(m.cell_nodes(c)[k] + 1) : 0u);
    }
    const int offset = hex_offset && vcnt == 8 ? 100 : 0;
    ASSERT_EQ(static_cast<unsigned char>(bytes[binary + blocks[2].data + c]), m.labels[c] + offset);
  }
}

// ---- images -------------------------------------------------------------------------

TEST_F(VistaTest, ImageRoundTripKeepsRepnAndGeometry) {
  struct Case {
    Label max_label;
    const char* repn;
  };
  for (const Case& c :
       {Case{255, "repn: ubyte"}, Case{32767, "repn: short"}, Case{65535, "repn: long"}}) {
    auto src = testutil::blank(5, 4, 3, Eigen::Vector3d(0.3646, 0.7, 1.5),
                               testutil::mirrored_frame(), Eigen::Vector3d(-91.5, 126.0, -73.25));
    for (std::size_t i = 0; i < src.labels().size(); ++i) {
      src.labels()[i] = static_cast<Label>((i * 977) % (c.max_label + 1u));
    }
    src.labels()[3] = c.max_label;
    const std::string file = path("im.v");
    ASSERT_TRUE(write_label_image(src, file).is_ok());
    const std::string header = read_all(file).substr(0, 400);
    EXPECT_NE(header.find(c.repn), std::string::npos) << header;
    EXPECT_NE(header.find("nbands: 3"), std::string::npos);
    EXPECT_NE(header.find("nrows: 4"), std::string::npos);
    EXPECT_NE(header.find("ncolumns: 5"), std::string::npos);
    EXPECT_NE(header.find("voxel: \"0.364600 0.700000 1.500000\""), std::string::npos) << header;
    auto back = read_label_image(file);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    EXPECT_EQ(back->labels(), src.labels());
    EXPECT_EQ(back->geometry().spacing(), src.geometry().spacing());
    EXPECT_EQ(back->geometry().origin(), src.geometry().origin());
    EXPECT_EQ(back->geometry().direction(), src.geometry().direction());
  }
}

TEST_F(VistaTest, ImageWithoutOurAttributesGetsUnitSpacingZeroOriginIdentity) {
  // Hand-written minimal Vista image: only the required attributes.
  std::string file =
      "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 8\n\t\tnbands: 2\n"
      "\t\tnrows: 2\n\t\tncolumns: 2\n\t\trepn: ubyte\n\t}\n}\n\f\n";
  file += std::string("\x00\x01\x02\x03\x04\x05\x06\x07", 8);
  write_bytes(path("min.v"), file);
  auto im = read_label_image(path("min.v"));
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->geometry().spacing(), Eigen::Vector3d::Ones());
  EXPECT_EQ(im->geometry().origin(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(im->geometry().direction().isIdentity());
  EXPECT_EQ(im->at(1, 0, 0), 1);  // x = column
  EXPECT_EQ(im->at(0, 1, 0), 2);  // y = row
  EXPECT_EQ(im->at(0, 0, 1), 4);  // z = band
}

TEST_F(VistaTest, ReadsImagesWrittenByMia) {
  if (!testutil::program_available("mia-3dimagefilter")) {
    GTEST_SKIP() << "mia-3dimagefilter not installed";
  }
  for (Label max_label : {Label{200}, Label{40000}}) {
    auto src = testutil::blank(9, 7, 5, Eigen::Vector3d(0.5, 0.75, 2.0));
    for (std::size_t i = 0; i < src.labels().size(); ++i) {
      src.labels()[i] = static_cast<Label>((i * 31) % (max_label + 1u));
    }
    src.labels()[0] = max_label;
    const std::string nifti = path("src.nii.gz");
    const std::string vista = path("mia.v");
    ASSERT_TRUE(write_label_image(src, nifti).is_ok());
    const auto run = testutil::run_process({"mia-3dimagefilter", "-i", nifti, "-o", vista});
    ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
    auto from_nifti = read_label_image(nifti);
    auto from_mia = read_label_image(vista);
    ASSERT_TRUE(from_nifti.is_ok()) << from_nifti.status().message();
    ASSERT_TRUE(from_mia.is_ok()) << from_mia.status().message();
    ASSERT_EQ(from_mia->size(), from_nifti->size());
    EXPECT_EQ(from_mia->labels(), from_nifti->labels()) << "max label " << max_label;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(from_mia->geometry().spacing()[a], from_nifti->geometry().spacing()[a], 1e-6);
    }
  }
}

TEST_F(VistaTest, ReadsRealHeadConvertedByMia) {
  const std::string nifti = testutil::shared_real("head/colin27_fieldtrip_3layer.nii.gz");
  if (nifti.empty()) GTEST_SKIP() << "shared real data not present";
  if (!testutil::program_available("mia-3dimagefilter")) {
    GTEST_SKIP() << "mia-3dimagefilter not installed";
  }
  const std::string vista = path("colin.v");
  const auto run = testutil::run_process({"mia-3dimagefilter", "-i", nifti, "-o", vista});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  auto a = read_label_image(nifti);
  auto b = read_label_image(vista);
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  ASSERT_TRUE(b.is_ok()) << b.status().message();
  EXPECT_EQ(a->size(), b->size());
  EXPECT_EQ(a->labels(), b->labels());
  EXPECT_EQ(a->geometry().spacing(), b->geometry().spacing());
}

TEST_F(VistaTest, CorruptImagesAreRefused) {
  auto src = testutil::blank(20, 20, 20);
  for (std::size_t i = 0; i < src.labels().size(); ++i) src.labels()[i] = static_cast<Label>(i % 7);
  ASSERT_TRUE(write_label_image(src, path("good.v")).is_ok());
  const std::string good = read_all(path("good.v"));
  const std::size_t cut = good.find("\f\n");

  write_bytes(path("half.v"), good.substr(0, good.size() / 2));  // data cut
  write_bytes(path("header_only.v"), good.substr(0, cut + 2));   // no data at all
  write_bytes(path("no_delimiter.v"), good.substr(0, cut));      // header cut
  write_bytes(path("garbage.v"), "V-data 2 {\n\timage: image {\n\t\tdata: zero\n");
  write_bytes(path("text.v"), "hello, this is not Vista\n");
  write_bytes(path("empty.v"), "");
  // The header claims more data than the dimensions need.
  std::string wrong = good;
  wrong.replace(wrong.find("ncolumns: 20"), 12, "ncolumns: 21");
  write_bytes(path("wrong_dims.v"), wrong);
  for (const char* name : {"half.v", "header_only.v", "no_delimiter.v", "garbage.v", "text.v",
                           "empty.v", "wrong_dims.v"}) {
    auto im = read_label_image(path(name));
    ASSERT_FALSE(im.is_ok()) << name;
    EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << name << ": " << im.status().message();
    EXPECT_FALSE(im.status().message().empty());
  }
}

TEST_F(VistaTest, AbsurdImageDimensionsAreTooLarge) {
  const std::string file =
      "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 8\n\t\tnbands: 100000\n"
      "\t\tnrows: 100000\n\t\tncolumns: 100000\n\t\trepn: ubyte\n\t}\n}\n\f\n" +
      std::string(8, '\0');
  write_bytes(path("huge.v"), file);
  auto im = read_label_image(path("huge.v"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kTooLarge) << im.status().message();
}

TEST_F(VistaTest, FloatImagesNeedIntegralValues) {
  auto make = [&](float value) {
    std::string file =
        "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 8\n\t\tnbands: 1\n"
        "\t\tnrows: 1\n\t\tncolumns: 2\n\t\trepn: float\n\t}\n}\n\f\n";
    for (float f : {3.0f, value}) {
      std::uint32_t bits;
      std::memcpy(&bits, &f, 4);
      for (int s = 24; s >= 0; s -= 8) file += static_cast<char>((bits >> s) & 0xff);
    }
    return file;
  };
  write_bytes(path("ok.v"), make(300.0f));
  auto ok = read_label_image(path("ok.v"));
  ASSERT_TRUE(ok.is_ok()) << ok.status().message();
  EXPECT_EQ(ok->labels()[1], 300);
  write_bytes(path("frac.v"), make(2.5f));
  auto frac = read_label_image(path("frac.v"));
  ASSERT_FALSE(frac.is_ok());
  EXPECT_NE(frac.status().message().find("not integers (found 2.5"), std::string::npos)
      << frac.status().message();
  write_bytes(path("neg.v"), make(-1.0f));
  auto neg = read_label_image(path("neg.v"));
  ASSERT_FALSE(neg.is_ok());
  EXPECT_NE(neg.status().message().find("-1"), std::string::npos) << neg.status().message();
}

TEST_F(VistaTest, MeshFileIsNotAnImage) {
  ASSERT_TRUE(write_vista_mesh(mixed_mesh(), path("mesh.v"), {}).is_ok());
  auto im = read_label_image(path("mesh.v"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kUnsupportedFormat) << im.status().message();
}

// ---- meshes -------------------------------------------------------------------------

TEST_F(VistaTest, MeshRoundTripMixed) {
  const mesh::Mesh m = mixed_mesh();
  ASSERT_GT(m.count_cells(mesh::CellType::kHexahedron), 0);
  ASSERT_GT(m.count_cells(mesh::CellType::kTetrahedron), 0);
  MeshWriteOptions options;
  options.vista_voxel[0] = 0.5;
  options.vista_voxel[2] = 2.0;
  ASSERT_TRUE(write_vista_mesh(m, path("m.v"), options).is_ok());
  auto back = read_vista_mesh(path("m.v"));
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_FALSE(back->uniform_type.has_value());
  expect_same_mesh(m, *back);
  check_vista_mesh_bytes(path("m.v"), m, false);
  EXPECT_NE(read_all(path("m.v")).find("voxel: \"0.500000 1.000000 2.000000\""), std::string::npos);
}

TEST_F(VistaTest, MeshRoundTripUniform) {
  for (bool hex : {false, true}) {
    const mesh::Mesh m = grid_mesh(2, 3, 2, 0.5, [&](int, int, int) { return hex; });
    ASSERT_TRUE(write_vista_mesh(m, path("u.v"), {}).is_ok());
    auto back = read_vista_mesh(path("u.v"));
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    ASSERT_TRUE(back->uniform_type.has_value());
    EXPECT_EQ(*back->uniform_type,
              hex ? mesh::CellType::kHexahedron : mesh::CellType::kTetrahedron);
    expect_same_mesh(m, *back);
    check_vista_mesh_bytes(path("u.v"), m, false);
  }
}

TEST_F(VistaTest, MeshGoesThroughWriteMeshAndReadMesh) {
  const mesh::Mesh m = mixed_mesh();
  ASSERT_TRUE(write_mesh(m, path("via.v")).is_ok());
  auto back = read_mesh(path("via.v"));
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_mesh(m, *back);
}

TEST_F(VistaTest, HexLabelOffsetIsStoredAndReturnedAsStored) {
  const mesh::Mesh m = mixed_mesh();
  MeshWriteOptions options;
  options.vista_hex_label_offset = true;
  ASSERT_TRUE(write_vista_mesh(m, path("off.v"), options).is_ok());
  check_vista_mesh_bytes(path("off.v"), m, true);
  auto back = read_vista_mesh(path("off.v"));
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const int offset = m.cell_type(c) == mesh::CellType::kHexahedron ? 100 : 0;
    ASSERT_EQ(back->labels[c], m.labels[c] + offset);
  }
}

TEST_F(VistaTest, LabelsAboveUbyteAreTooLarge) {
  mesh::Mesh m = mixed_mesh();
  m.labels[0] = 256;
  Status s = write_vista_mesh(m, path("big.v"), {});
  EXPECT_EQ(s.code(), ErrorCode::kTooLarge);
  EXPECT_NE(s.message().find("256"), std::string::npos) << s.message();

  // 200 fits alone but not with vgrid's +100 for hexahedra.
  m = mixed_mesh();
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    if (m.cell_type(c) == mesh::CellType::kHexahedron) m.labels[c] = 200;
  }
  EXPECT_TRUE(write_vista_mesh(m, path("ok.v"), {}).is_ok());
  MeshWriteOptions options;
  options.vista_hex_label_offset = true;
  s = write_vista_mesh(m, path("offset.v"), options);
  EXPECT_EQ(s.code(), ErrorCode::kTooLarge);
  EXPECT_NE(s.message().find("300"), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(path("big.v")));
  EXPECT_FALSE(fs::exists(path("offset.v")));
}

TEST_F(VistaTest, WedgesAndPyramidsAreUnsupported) {
  mesh::Mesh m = mixed_mesh();
  const Index wedge[6] = {0, 1, 2, 3, 4, 5};
  m.add_cell(mesh::CellType::kWedge, wedge, 1);
  EXPECT_EQ(write_vista_mesh(m, path("w.v"), {}).code(), ErrorCode::kUnsupportedFormat);
  mesh::Mesh p;
  p.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1};
  const Index pyramid[5] = {0, 1, 2, 3, 4};
  p.add_cell(mesh::CellType::kPyramid, pyramid, 1);
  EXPECT_EQ(write_vista_mesh(p, path("p.v"), {}).code(), ErrorCode::kUnsupportedFormat);
}

TEST_F(VistaTest, CorruptMeshesAreRefused) {
  const mesh::Mesh m = mixed_mesh();
  ASSERT_TRUE(write_vista_mesh(m, path("good.v"), {}).is_ok());
  const std::string good = read_all(path("good.v"));
  const std::size_t binary = good.find("\f\n") + 2;

  write_bytes(path("half.v"), good.substr(0, good.size() / 2));
  write_bytes(path("short.v"), good.substr(0, good.size() - 1));  // matprops one byte short
  // Node index out of range in the vertex graph: libvistaio would write outside its table.
  std::string bad_index = good;
  bad_index[binary + 28 + 0] = '\x7f';
  write_bytes(path("bad_index.v"), bad_index);
  // A primitive referring to a vertex beyond the vertex graph.
  std::string bad_id = good;
  const std::size_t prims = binary + static_cast<std::size_t>(m.num_points()) * 28;
  bad_id[prims + 12] = '\x7f';
  write_bytes(path("bad_id.v"), bad_id);
  // A huge adjacency count.
  std::string bad_nadj = good;
  bad_nadj[binary + 4] = '\x10';
  write_bytes(path("bad_nadj.v"), bad_nadj);
  // A graph size the data cannot hold.
  std::string bad_size = good;
  const std::size_t size_at = bad_size.find("size: " + std::to_string(m.num_points()));
  ASSERT_NE(size_at, std::string::npos);
  bad_size.replace(size_at, 6 + std::to_string(m.num_points()).size(), "size: 2000000000");
  write_bytes(path("bad_size.v"), bad_size);
  for (const char* name :
       {"half.v", "short.v", "bad_index.v", "bad_id.v", "bad_nadj.v", "bad_size.v"}) {
    auto back = read_vista_mesh(path(name));
    ASSERT_FALSE(back.is_ok()) << name;
    EXPECT_EQ(back.status().code(), ErrorCode::kCorruptFile)
        << name << ": " << back.status().message();
  }
  // An image is not a mesh.
  ASSERT_TRUE(write_label_image(testutil::blank(2, 2, 2), path("image.v")).is_ok());
  auto not_mesh = read_vista_mesh(path("image.v"));
  ASSERT_FALSE(not_mesh.is_ok());
  EXPECT_EQ(not_mesh.status().code(), ErrorCode::kUnsupportedFormat);
  EXPECT_EQ(read_vista_mesh(path("missing.v")).status().code(), ErrorCode::kFileNotFound);
}

#ifdef VOXMESH_TEST_HAS_VISTAIO
// The same mesh written by libvistaio itself (graphs built node by node, VistaIOWriteFile):
// our streamed writer must produce exactly these bytes.
std::string libvistaio_bytes(const mesh::Mesh& m, const std::string& file,
                             const char* frame = "LPS") {
  const int np = static_cast<int>(m.num_points());
  const int nc = static_cast<int>(m.num_cells());
  VistaIOGraph v = VistaIOCreateGraph(np, 5, VistaIOFloatRepn, FALSE);
  for (int i = 0; i < np; ++i) {
    auto* node = static_cast<VistaIONode>(VistaIOCalloc(1, VistaIONodeSize(v)));
    auto* f = reinterpret_cast<VistaIOFloat*>(node->data);
    f[0] = 1.0f;
    for (int k = 0; k < 3; ++k) f[1 + k] = static_cast<float>(m.point(i)[k]);
    VistaIOGraphAddNodeAt(v, node, i + 1);
    VistaIOFree(node);
  }
  VistaIOSetAttr(VistaIOGraphAttrList(v), "convention", nullptr, VistaIOStringRepn, "natural");
  VistaIOSetAttr(VistaIOGraphAttrList(v), "component_interp", nullptr, VistaIOStringRepn, "vertex");
  VistaIOSetAttr(VistaIOGraphAttrList(v), "voxel", nullptr, VistaIOStringRepn,
                 "1.000000 1.000000 1.000000");
  VistaIOSetAttr(VistaIOGraphAttrList(v), "frame", nullptr, VistaIOStringRepn, frame);
  VistaIOGraph p = VistaIOCreateGraph(nc, 9, VistaIOLongRepn, FALSE);
  VistaIOImage labels = VistaIOCreateImage(1, 1, nc, VistaIOUByteRepn);
  for (int c = 0; c < nc; ++c) {
    auto* node = static_cast<VistaIONode>(VistaIOCalloc(1, VistaIONodeSize(p)));
    auto* d = reinterpret_cast<VistaIOLong*>(node->data);
    d[0] = m.cell_size(c);
    for (int k = 0; k < m.cell_size(c); ++k) d[1 + k] = m.cell_nodes(c)[k] + 1;
    VistaIOGraphAddNodeAt(p, node, c + 1);
    VistaIOFree(node);
    VistaIOPixel(labels, 0, 0, c, VistaIOUByte) = static_cast<VistaIOUByte>(m.labels[c]);
  }
  VistaIOSetAttr(VistaIOImageAttrList(labels), "component_repn", nullptr, VistaIOStringRepn,
                 "scalar");
  VistaIOSetAttr(VistaIOImageAttrList(labels), "component_interp", nullptr, VistaIOStringRepn,
                 "element label");
  VistaIOAttrList pa = VistaIOGraphAttrList(p);
  VistaIOSetAttr(pa, "matprops", nullptr, VistaIOImageRepn, labels);
  VistaIOSetAttr(pa, "component_interp", nullptr, VistaIOStringRepn, "primitive");
  VistaIOSetAttr(pa, "primitive_interp", nullptr, VistaIOStringRepn, "volume");
  VistaIOSetAttr(pa, "implicit_links", nullptr, VistaIOStringRepn, "true");
  VistaIOAttrList list = VistaIOCreateAttrList();
  VistaIOAppendAttr(list, "graph", nullptr, VistaIOGraphRepn, v);
  VistaIOAppendAttr(list, "graph", nullptr, VistaIOGraphRepn, p);
  FILE* f = std::fopen(file.c_str(), "wb");
  const bool ok = f != nullptr && VistaIOWriteFile(f, list);
  if (f != nullptr) std::fclose(f);
  VistaIODestroyAttrList(list);
  return ok ? read_all(file) : std::string();
}
#endif

TEST_F(VistaTest, LibvistaioReadsOurMeshDirectly) {
#ifndef VOXMESH_TEST_HAS_VISTAIO
  GTEST_SKIP() << "vistaio.h not on test_io's include path (link test_io to PkgConfig::VISTAIO)";
#else
  const mesh::Mesh m = mixed_mesh();
  ASSERT_TRUE(write_vista_mesh(m, path("lib.v"), {}).is_ok());
  FILE* f = std::fopen(path("lib.v").c_str(), "rb");
  ASSERT_NE(f, nullptr);
  VistaIOAttrList attrs = nullptr;
  VistaIOGraph* graphs = nullptr;
  const int n = VistaIOReadGraphs(f, &attrs, &graphs);
  std::fclose(f);
  ASSERT_EQ(n, 2);
  VistaIOGraph v = graphs[0];
  VistaIOGraph p = graphs[1];
  EXPECT_EQ(VistaIONodeRepn(v), VistaIOFloatRepn);
  EXPECT_EQ(VistaIOGraphNFields(v), 5);
  EXPECT_EQ(VistaIOGraphNSize(v), m.num_points());
  EXPECT_EQ(VistaIONodeRepn(p), VistaIOLongRepn);
  EXPECT_EQ(VistaIOGraphNFields(p), 9);
  EXPECT_EQ(VistaIOGraphNSize(p), m.num_cells());
  for (int i = 1; i <= VistaIOGraphNSize(v); ++i) {
    const auto* x = reinterpret_cast<const VistaIOFloat*>(VistaIOGraphGetNode(v, i)->data);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(x[1 + k], static_cast<float>(m.point(i - 1)[k]));
  }
  VistaIOImage matprops = nullptr;
  ASSERT_EQ(
      VistaIOGetAttr(VistaIOGraphAttrList(p), "matprops", nullptr, VistaIOImageRepn, &matprops),
      VistaIOAttrFound);
  ASSERT_EQ(VistaIOImageNColumns(matprops), m.num_cells());
  for (int c = 1; c <= VistaIOGraphNSize(p); ++c) {
    const auto* d = reinterpret_cast<const VistaIOLong*>(VistaIOGraphGetNode(p, c)->data);
    ASSERT_EQ(d[0], m.cell_size(c - 1));
    for (int k = 0; k < d[0]; ++k) {
      ASSERT_GE(d[1 + k], 1);
      ASSERT_LE(d[1 + k], m.num_points());
      ASSERT_EQ(d[1 + k], m.cell_nodes(c - 1)[k] + 1);
    }
    ASSERT_EQ(VistaIOPixel(matprops, 0, 0, c - 1, VistaIOUByte), m.labels[c - 1]);
  }
  VistaIODestroyGraph(v);
  VistaIODestroyGraph(p);
  VistaIOFree(graphs);
  VistaIODestroyAttrList(attrs);

  const std::string reference = libvistaio_bytes(m, path("reference.v"));
  ASSERT_FALSE(reference.empty());
  EXPECT_TRUE(read_all(path("lib.v")) == reference) << "our bytes differ from libvistaio's";
#endif
}

// A RAS file: libvistaio reads the frame attribute, and the bytes are those libvistaio
// writes for the RAS points with that attribute.
TEST_F(VistaTest, LibvistaioReadsTheFrameAttribute) {
#ifndef VOXMESH_TEST_HAS_VISTAIO
  GTEST_SKIP() << "vistaio.h not on test_io's include path (link test_io to PkgConfig::VISTAIO)";
#else
  const mesh::Mesh m = mixed_mesh();
  MeshWriteOptions options;
  options.frame = image::Convention::kRas;
  ASSERT_TRUE(write_vista_mesh(m, path("ras.v"), options).is_ok());
  FILE* f = std::fopen(path("ras.v").c_str(), "rb");
  ASSERT_NE(f, nullptr);
  VistaIOAttrList attrs = nullptr;
  VistaIOGraph* graphs = nullptr;
  const int n = VistaIOReadGraphs(f, &attrs, &graphs);
  std::fclose(f);
  ASSERT_EQ(n, 2);
  VistaIOString frame = nullptr;
  EXPECT_EQ(
      VistaIOGetAttr(VistaIOGraphAttrList(graphs[0]), "frame", nullptr, VistaIOStringRepn, &frame),
      VistaIOAttrFound);
  EXPECT_STREQ(frame, "RAS");
  VistaIODestroyGraph(graphs[0]);
  VistaIODestroyGraph(graphs[1]);
  VistaIOFree(graphs);
  VistaIODestroyAttrList(attrs);

  mesh::Mesh flipped = m;
  for (std::size_t i = 0; i < flipped.points.size(); i += 3) {
    flipped.points[i] = -flipped.points[i];
    flipped.points[i + 1] = -flipped.points[i + 1];
  }
  const std::string reference = libvistaio_bytes(flipped, path("reference.v"), "RAS");
  ASSERT_FALSE(reference.empty());
  EXPECT_TRUE(read_all(path("ras.v")) == reference) << "our bytes differ from libvistaio's";
#endif
}

TEST_F(VistaTest, SurfaceCellsAreUnsupported) {
  mesh::Mesh m = mixed_mesh();
  const Index triangle[3] = {0, 1, 2};
  m.add_cell(mesh::CellType::kTriangle, triangle, 1);
  const Status s = write_mesh(m, path("tri.v"));
  EXPECT_EQ(s.code(), ErrorCode::kUnsupportedFormat);
  EXPECT_NE(s.message().find("surface cell"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("triangle"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  EXPECT_FALSE(fs::exists(path("tri.v")));
}

TEST_F(VistaTest, SharedRefereeAcceptsOurMeshes) {
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck or its Python modules missing";
  for (bool hex : {false, true}) {
    const mesh::Mesh m = grid_mesh(3, 3, 2, 1.0, [&](int, int, int) { return hex; });
    const std::string file = path(hex ? "hex.v" : "tet.v");
    ASSERT_TRUE(write_vista_mesh(m, file, {}).is_ok());
    const auto run = testutil::run_meshcheck(file);
    EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  }
}

}  // namespace
}  // namespace voxmesh::io
