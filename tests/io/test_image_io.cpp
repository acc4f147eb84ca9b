// read_label_image / write_label_image through ITK: round trips of labels and geometry
// for every format, voxel types, and one test per way an input file can be bad.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "util/process.h"
#include "util/synthetic.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::io {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class ImageIoTest : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }

  // Files present in the directory (to see that no temporary survives a write).
  std::set<std::string> listing() const {
    const auto names = dir_.listing();
    return {names.begin(), names.end()};
  }

  testutil::TempDir dir_;  // fresh per test, removed afterwards
};

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
std::string raw_bytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// A MetaImage with the data inline (.mha), written by hand so that the test controls
// every header field ITK would otherwise normalise.
std::string mha(const std::string& header_lines, const std::string& data) {
  return "ObjectType = Image\n" + header_lines + "ElementDataFile = LOCAL\n" + data;
}

// A NRRD with raw little-endian data attached.
std::string nrrd(const std::string& header_lines, const std::string& data) {
  return "NRRD0004\n" + header_lines + "encoding: raw\nendian: little\n\n" + data;
}

image::LabelImage patterned(int nx, int ny, int nz, Label max_label, Eigen::Vector3d spacing,
                            Eigen::Matrix3d direction, Eigen::Vector3d origin) {
  auto im = testutil::blank(nx, ny, nz, spacing, direction, origin);
  std::int64_t i = 0;
  for (Label& l : im.labels()) {
    // Every value class: background, small, and (for uint16) the full range to 65535.
    l = static_cast<Label>((i * 7919) % (static_cast<std::int64_t>(max_label) + 1));
    ++i;
  }
  im.labels()[1] = max_label;
  return im;
}

void expect_same_labels(const image::LabelImage& a, const image::LabelImage& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.labels().size(), b.labels().size());
  for (std::size_t i = 0; i < a.labels().size(); ++i) {
    ASSERT_EQ(a.labels()[i], b.labels()[i]) << "voxel " << i;
  }
}

// ---- round trips ------------------------------------------------------------------

enum class Frame { kAxisAligned, kOblique, kMirrored };

struct RoundTripCase {
  std::string ext;
  Frame frame;
  bool wide_labels;  // uint16 values above 255
};

std::string case_name(const ::testing::TestParamInfo<RoundTripCase>& info) {
  std::string ext = info.param.ext.substr(1);
  for (char& c : ext) {
    if (c == '.') c = '_';
  }
  const char* frame = info.param.frame == Frame::kAxisAligned ? "axis"
                      : info.param.frame == Frame::kOblique   ? "oblique"
                                                              : "mirrored";
  return ext + "_" + frame + (info.param.wide_labels ? "_u16" : "_u8");
}

class ImageRoundTrip : public ImageIoTest, public ::testing::WithParamInterface<RoundTripCase> {};

TEST_P(ImageRoundTrip, LabelsAndGeometryPreserved) {
  const RoundTripCase& c = GetParam();
  const Eigen::Matrix3d direction = c.frame == Frame::kAxisAligned ? Eigen::Matrix3d::Identity()
                                    : c.frame == Frame::kOblique   ? testutil::oblique_rotation()
                                                                   : testutil::mirrored_frame();
  // Spacing and origin values a float32 header (NIfTI) holds exactly too.
  const auto src = patterned(7, 5, 4, c.wide_labels ? 65535 : 255, Eigen::Vector3d(0.5, 1.25, 2.0),
                             direction, Eigen::Vector3d(10.5, -20.25, 5.0));
  const std::string file = path("image" + c.ext);
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  auto back = read_label_image(file);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_labels(src, *back);

  const auto& g = back->geometry();
  const auto& s = src.geometry();
  // NIfTI keeps geometry in float32 (pixdim, sform/quaternion), the others as text with
  // full double precision.
  const bool nifti = c.ext == ".nii" || c.ext == ".nii.gz" || c.ext == ".hdr";
  const double tol = nifti ? 1e-5 : 1e-12;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(g.spacing()[a], s.spacing()[a], tol * s.spacing()[a]) << "spacing " << a;
    EXPECT_NEAR(g.origin()[a], s.origin()[a], tol * 30) << "origin " << a;
    for (int b = 0; b < 3; ++b) {
      EXPECT_NEAR(g.direction()(a, b), s.direction()(a, b), tol) << "direction " << a << b;
    }
  }
  EXPECT_EQ(g.is_mirrored(), s.is_mirrored());

  // Nothing but the file and its companion is left behind.
  std::set<std::string> expected{"image" + c.ext};
  if (c.ext == ".hdr") expected.insert("image.img");
  if (c.ext == ".mhd") expected.insert("image.raw");
  if (c.ext == ".nhdr") expected.insert("image.raw");
  EXPECT_EQ(listing(), expected);
}

std::vector<RoundTripCase> round_trip_cases() {
  std::vector<RoundTripCase> out;
  for (const char* ext : {".nii", ".nii.gz", ".hdr", ".nrrd", ".nhdr", ".mha", ".mhd", ".v"}) {
    for (Frame f : {Frame::kAxisAligned, Frame::kOblique, Frame::kMirrored}) {
      for (bool wide : {false, true}) out.push_back({ext, f, wide});
    }
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllFormats, ImageRoundTrip, ::testing::ValuesIn(round_trip_cases()),
                         case_name);

TEST_F(ImageIoTest, TextHeadersKeepGeometryToDoublePrecision) {
  // NRRD and MetaImage carry doubles as text; NRRD stores direction x spacing, so ITK's
  // division on reading may move the last bit. Vista (our attributes) is bit-exact.
  const auto src = patterned(3, 4, 5, 9, Eigen::Vector3d(0.3646, 0.7, 1.0 / 3.0),
                             testutil::oblique_rotation(), Eigen::Vector3d(-91.1, 126.3, -73.7));
  for (const char* ext : {".nrrd", ".nhdr", ".mha", ".mhd", ".v"}) {
    const std::string file = path(std::string("exact") + ext);
    ASSERT_TRUE(write_label_image(src, file).is_ok()) << ext;
    auto back = read_label_image(file);
    ASSERT_TRUE(back.is_ok()) << back.status().message();
    const double tol = std::string(ext) == ".v" ? 0.0 : 1e-14;
    const auto& g = back->geometry();
    const auto& s = src.geometry();
    EXPECT_LE((g.spacing() - s.spacing()).cwiseAbs().maxCoeff(), tol) << ext;
    EXPECT_LE((g.origin() - s.origin()).cwiseAbs().maxCoeff(), tol * 100) << ext;
    EXPECT_LE((g.direction() - s.direction()).cwiseAbs().maxCoeff(), tol) << ext;
  }
}

TEST_F(ImageIoTest, UppercaseExtensionIsRecognised) {
  const auto src = patterned(3, 3, 3, 5, Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(),
                             Eigen::Vector3d::Zero());
  const std::string file = path("UPPER.NII.GZ");
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  auto back = read_label_image(file);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_labels(src, *back);
}

// ---- voxel types ------------------------------------------------------------------

TEST_F(ImageIoTest, EveryIntegerTypeIsAccepted) {
  const std::vector<std::pair<const char*, int>> types = {
      {"MET_UCHAR", 1}, {"MET_CHAR", 1}, {"MET_USHORT", 2},     {"MET_SHORT", 2},
      {"MET_UINT", 4},  {"MET_INT", 4},  {"MET_ULONG_LONG", 8}, {"MET_LONG_LONG", 8}};
  for (const auto& [type, bytes] : types) {
    // Values 0..7: representable in every type, little-endian.
    std::string data;
    for (int v = 0; v < 8; ++v) {
      std::string value(static_cast<std::size_t>(bytes), '\0');
      value[0] = static_cast<char>(v);
      data += value;
    }
    const std::string file = path(std::string("int_") + type + ".mha");
    write_bytes(file, mha("NDims = 3\nDimSize = 2 2 2\nElementType = " + std::string(type) +
                              "\nBinaryDataByteOrderMSB = False\n",
                          data));
    auto im = read_label_image(file);
    ASSERT_TRUE(im.is_ok()) << type << ": " << im.status().message();
    for (int v = 0; v < 8; ++v) EXPECT_EQ(im->labels()[v], v) << type;
  }
}

TEST_F(ImageIoTest, FloatWithIntegralValuesIsAccepted) {
  const std::vector<float> f = {0, 1, 2, 3, 300, 65535, 7, 0};
  write_bytes(path("f.nrrd"), nrrd("type: float\ndimension: 3\nsizes: 2 2 2\n", raw_bytes(f)));
  auto im = read_label_image(path("f.nrrd"));
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->labels()[4], 300);
  EXPECT_EQ(im->labels()[5], 65535);

  const std::vector<double> d = {0, 1, 2, 3, 4, 5, 6, 1000};
  write_bytes(path("d.mha"),
              mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_DOUBLE\n", raw_bytes(d)));
  auto imd = read_label_image(path("d.mha"));
  ASSERT_TRUE(imd.is_ok()) << imd.status().message();
  EXPECT_EQ(imd->labels()[7], 1000);
}

TEST_F(ImageIoTest, FloatWithFractionsIsRefused) {
  const std::vector<float> f = {0, 1, 2, 0.5f, 4, 5, 6, 7};
  write_bytes(path("f.nrrd"), nrrd("type: float\ndimension: 3\nsizes: 2 2 2\n", raw_bytes(f)));
  auto im = read_label_image(path("f.nrrd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile);
  EXPECT_NE(im.status().message().find("not integers (found 0.5"), std::string::npos)
      << im.status().message();
}

TEST_F(ImageIoTest, NegativeValueIsRefusedAndNamed) {
  const std::vector<std::int16_t> v = {0, 1, 2, -3, 4, 5, 6, 7};
  write_bytes(path("neg.nrrd"), nrrd("type: short\ndimension: 3\nsizes: 2 2 2\n", raw_bytes(v)));
  auto im = read_label_image(path("neg.nrrd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile);
  EXPECT_NE(im.status().message().find("-3"), std::string::npos) << im.status().message();
}

TEST_F(ImageIoTest, ValueAbove65535IsRefusedAndNamed) {
  const std::vector<std::int32_t> v = {0, 1, 2, 70000, 4, 5, 6, 7};
  write_bytes(path("big.nrrd"), nrrd("type: int\ndimension: 3\nsizes: 2 2 2\n", raw_bytes(v)));
  auto im = read_label_image(path("big.nrrd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_NE(im.status().message().find("70000"), std::string::npos) << im.status().message();
}

TEST_F(ImageIoTest, TwoDimensionalImageBecomesOneSlice) {
  const std::vector<std::uint8_t> v = {1, 2, 3, 4, 5, 6};
  write_bytes(path("flat.mha"), mha("NDims = 2\nDimSize = 3 2\nElementType = MET_UCHAR\n"
                                    "ElementSpacing = 0.5 0.25\n",
                                    raw_bytes(v)));
  auto im = read_label_image(path("flat.mha"));
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->size(), (std::array<std::int64_t, 3>{3, 2, 1}));
  EXPECT_EQ(im->geometry().spacing()[1], 0.25);
  EXPECT_EQ(im->at(2, 1, 0), 6);
}

TEST_F(ImageIoTest, FourDimensionalWithOneVolumeIsAccepted) {
  const std::vector<std::uint8_t> v = {1, 2, 3, 4, 5, 6, 7, 8};
  write_bytes(path("t1.mha"),
              mha("NDims = 4\nDimSize = 2 2 2 1\nElementType = MET_UCHAR\n", raw_bytes(v)));
  auto im = read_label_image(path("t1.mha"));
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->size(), (std::array<std::int64_t, 3>{2, 2, 2}));
  EXPECT_EQ(im->labels()[7], 8);
}

TEST_F(ImageIoTest, FourDimensionalTimeSeriesIsRefused) {
  const std::vector<std::uint8_t> v(16, 1);
  write_bytes(path("t2.mha"),
              mha("NDims = 4\nDimSize = 2 2 2 2\nElementType = MET_UCHAR\n", raw_bytes(v)));
  auto im = read_label_image(path("t2.mha"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kUnsupportedFormat);
}

TEST_F(ImageIoTest, VectorPixelsAreRefused) {
  const std::vector<std::uint8_t> v(24, 1);
  write_bytes(path("rgb.mha"), mha("NDims = 3\nDimSize = 2 2 2\nElementNumberOfChannels = 3\n"
                                   "ElementType = MET_UCHAR\n",
                                   raw_bytes(v)));
  auto im = read_label_image(path("rgb.mha"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kUnsupportedFormat);
  EXPECT_NE(im.status().message().find("3 components"), std::string::npos);
}

// ---- bad inputs -------------------------------------------------------------------

TEST_F(ImageIoTest, MissingFile) {
  auto im = read_label_image(path("nothing.nii.gz"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kFileNotFound);
  EXPECT_NE(im.status().message().find("nothing.nii.gz"), std::string::npos);
}

TEST_F(ImageIoTest, UnknownExtension) {
  write_bytes(path("labels.xyz"), "whatever");
  for (const char* name : {"labels.xyz", "labels", "labels.gz"}) {
    auto im = read_label_image(path(name));
    ASSERT_FALSE(im.is_ok());
    EXPECT_EQ(im.status().code(), ErrorCode::kUnsupportedFormat) << name;
  }
  const auto src = testutil::blank(2, 2, 2);
  EXPECT_EQ(write_label_image(src, path("out.xyz")).code(), ErrorCode::kUnsupportedFormat);
}

TEST_F(ImageIoTest, TextFileNamedNiftiIsCorrupt) {
  write_bytes(path("notes.nii.gz"), "these are not the voxels you are looking for\n");
  write_bytes(path("notes.nii"), std::string(400, 'x'));
  for (const char* name : {"notes.nii.gz", "notes.nii"}) {
    auto im = read_label_image(path(name));
    ASSERT_FALSE(im.is_ok());
    EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << name << ": " << im.status().message();
  }
}

TEST_F(ImageIoTest, TruncatedGzipNiftiIsCorrupt) {
  // Incompressible labels, so that half of the file is half of the data.
  auto src = testutil::blank(40, 40, 40);
  std::uint32_t state = 12345;
  for (Label& l : src.labels()) {
    state = state * 1664525u + 1013904223u;
    l = static_cast<Label>(state >> 24);
  }
  const std::string file = path("cut.nii.gz");
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  fs::resize_file(file, fs::file_size(file) / 2);
  auto im = read_label_image(file);
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, TruncatedUncompressedNiftiIsCorrupt) {
  const auto src = patterned(20, 20, 20, 200, Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(),
                             Eigen::Vector3d::Zero());
  const std::string file = path("cut.nii");
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  fs::resize_file(file, fs::file_size(file) - 100);
  auto im = read_label_image(file);
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, TruncatedNrrdRawDataIsCorrupt) {
  const std::vector<std::uint8_t> v(100, 1);  // 1000 declared
  write_bytes(path("short.nrrd"),
              nrrd("type: uchar\ndimension: 3\nsizes: 10 10 10\n", raw_bytes(v)));
  auto im = read_label_image(path("short.nrrd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, TruncatedGzipNrrdIsCorrupt) {
  auto src = testutil::blank(40, 40, 40);
  std::uint32_t state = 777;
  for (Label& l : src.labels()) {
    state = state * 1664525u + 1013904223u;
    l = static_cast<Label>(state >> 24);
  }
  const std::string file = path("cut.nrrd");
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  fs::resize_file(file, fs::file_size(file) / 2);
  auto im = read_label_image(file);
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, DetachedNrrdWithShortDataIsCorrupt) {
  write_bytes(path("short.nhdr"),
              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\n"
              "encoding: raw\ndata file: short.raw\n\n");
  write_bytes(path("short.raw"), std::string(10, '\1'));
  auto im = read_label_image(path("short.nhdr"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, TruncatedCompressedMhaIsCorrupt) {
  auto src = testutil::blank(40, 40, 40);
  std::uint32_t state = 99;
  for (Label& l : src.labels()) {
    state = state * 1664525u + 1013904223u;
    l = static_cast<Label>(state >> 24);
  }
  const std::string file = path("cut.mha");
  ASSERT_TRUE(write_label_image(src, file).is_ok());
  fs::resize_file(file, fs::file_size(file) * 2 / 3);
  auto im = read_label_image(file);
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, AnalyzePairWithShortImgIsCorrupt) {
  const auto src = patterned(10, 10, 10, 200, Eigen::Vector3d::Ones(), Eigen::Matrix3d::Identity(),
                             Eigen::Vector3d::Zero());
  ASSERT_TRUE(write_label_image(src, path("pair.hdr")).is_ok());
  fs::resize_file(path("pair.img"), 500);
  auto im = read_label_image(path("pair.hdr"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
  fs::remove(path("pair.img"));
  im = read_label_image(path("pair.hdr"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, MhdWithMissingRawIsCorrupt) {
  write_bytes(path("lost.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\n"
              "ElementType = MET_UCHAR\nElementDataFile = lost.raw\n");
  auto im = read_label_image(path("lost.mhd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, MhdWithShortRawIsCorrupt) {
  write_bytes(path("short.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\n"
              "ElementType = MET_UCHAR\nElementDataFile = short.raw\n");
  write_bytes(path("short.raw"), std::string(10, '\1'));
  auto im = read_label_image(path("short.mhd"));
  ASSERT_FALSE(im.is_ok());
  EXPECT_EQ(im.status().code(), ErrorCode::kCorruptFile) << im.status().message();
}

TEST_F(ImageIoTest, ZeroSpacingIsRefused) {
  const std::vector<std::uint8_t> v(8, 1);
  write_bytes(path("zero.nrrd"),
              nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 0 1 1\n", raw_bytes(v)));
  write_bytes(path("zero.mha"), mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                                    "ElementSpacing = 1 0 1\n",
                                    raw_bytes(v)));
  write_bytes(path("zero_dirs.nrrd"),
              nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nspace: left-posterior-superior\n"
                   "space directions: (1,0,0) (0,0,0) (0,0,1)\n",
                   raw_bytes(v)));
  for (const char* name : {"zero.nrrd", "zero.mha", "zero_dirs.nrrd"}) {
    auto im = read_label_image(path(name));
    ASSERT_FALSE(im.is_ok()) << name;
    // ITK may refuse the header itself; either way a clean Status.
    EXPECT_TRUE(im.status().code() == ErrorCode::kInvalidGeometry ||
                im.status().code() == ErrorCode::kCorruptFile)
        << name << ": " << im.status().message();
    EXPECT_FALSE(im.status().message().empty());
  }
}

TEST_F(ImageIoTest, SingularDirectionIsRefused) {
  const std::vector<std::uint8_t> v(8, 1);
  write_bytes(path("singular.mha"), mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                                        "TransformMatrix = 1 0 0 1 0 0 0 0 1\n",
                                        raw_bytes(v)));
  write_bytes(path("singular.nrrd"),
              nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nspace: left-posterior-superior\n"
                   "space directions: (1,0,0) (2,0,0) (0,0,1)\n",
                   raw_bytes(v)));
  for (const char* name : {"singular.mha", "singular.nrrd"}) {
    auto im = read_label_image(path(name));
    ASSERT_FALSE(im.is_ok()) << name;
    EXPECT_EQ(im.status().code(), ErrorCode::kInvalidGeometry)
        << name << ": " << im.status().message();
  }
}

TEST_F(ImageIoTest, AbsurdDimensionsAreTooLargeBeforeAllocating) {
  // No data at all: if the reader allocated first it would need 2 PB (or crash).
  write_bytes(path("huge.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\n"
              "ElementType = MET_UCHAR\nElementDataFile = huge.raw\n");
  write_bytes(path("overflow.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4294967295 4294967295 4294967295\n"
              "ElementType = MET_USHORT\nElementDataFile = overflow.raw\n");
  // Within the voxel limit but beyond any machine's memory, with all its data present (a
  // sparse file: nothing is written), so that it is not refused as truncated.
  write_bytes(path("memory.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4096 4096 1000\n"
              "ElementType = MET_DOUBLE\nElementDataFile = memory.raw\n");
  write_bytes(path("memory.raw"), "");
  std::filesystem::resize_file(path("memory.raw"), std::uintmax_t{4096} * 4096 * 1000 * 8);
  for (const char* name : {"huge.mhd", "overflow.mhd", "memory.mhd"}) {
    const auto start = std::chrono::steady_clock::now();
    auto im = read_label_image(path(name));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_FALSE(im.is_ok()) << name;
    EXPECT_EQ(im.status().code(), ErrorCode::kTooLarge) << name << ": " << im.status().message();
    EXPECT_LT(seconds, 5.0) << name;
  }
}

TEST_F(ImageIoTest, WriteIntoMissingDirectoryFailsCleanly) {
  const auto src = testutil::blank(2, 2, 2);
  for (const char* ext : {".nii.gz", ".nrrd", ".mhd", ".v"}) {
    const Status s = write_label_image(src, path(std::string("no/such/dir/out") + ext));
    EXPECT_EQ(s.code(), ErrorCode::kIoError) << ext << ": " << s.message();
  }
  EXPECT_TRUE(listing().empty());
}

TEST_F(ImageIoTest, FailedWriteKeepsThePreviousFile) {
  // A write that cannot finish (the target name is taken by a directory) must leave no
  // temporary behind and must not damage what is there.
  const auto src = testutil::blank(2, 2, 2);
  fs::create_directories(path("taken.nrrd"));
  EXPECT_FALSE(write_label_image(src, path("taken.nrrd")).is_ok());
  EXPECT_EQ(listing(), std::set<std::string>{"taken.nrrd"});
  EXPECT_TRUE(fs::is_directory(path("taken.nrrd")));
}

// ---- real data --------------------------------------------------------------------

TEST(ImageIoRealData, KneeNrrdWithObliqueDirections) {
  const std::string file = testutil::shared_real("knee/pymskt_right_knee_labels.nrrd");
  if (file.empty()) GTEST_SKIP() << "shared real data not present";
  auto im = read_label_image(file);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->size(), (std::array<std::int64_t, 3>{384, 384, 160}));
  EXPECT_FALSE(im->geometry().direction().isIdentity(1e-6));
  EXPECT_NEAR(std::abs(im->geometry().direction().determinant()), 1.0, 1e-6);
  const auto counts = image::label_counts(*im);
  for (Label l = 1; l <= 10; ++l) EXPECT_TRUE(counts.count(l)) << "label " << l;
  EXPECT_EQ(counts.rbegin()->first, 10);
}

TEST(ImageIoRealData, Colin27Nifti) {
  const std::string file = testutil::shared_real("head/colin27_mcx_labels.nii.gz");
  if (file.empty()) GTEST_SKIP() << "shared real data not present";
  auto im = read_label_image(file);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->size(), (std::array<std::int64_t, 3>{181, 217, 181}));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(im->geometry().spacing()[a], 1.0, 1e-6);
  const auto counts = image::label_counts(*im);
  for (Label l = 1; l <= 6; ++l) EXPECT_TRUE(counts.count(l)) << "label " << l;
}

}  // namespace
}  // namespace voxmesh::io
