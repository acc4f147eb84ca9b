// Image headers the readers must not trust: NIfTI frame precedence (sform > qform > pixdim)
// and --frame, every header field validated before a library computes with it (NIfTI,
// NRRD, MetaImage), NaN/Inf voxels refused with their counts in every format, sheared
// grids refused in every format, and headers claiming more data than the file holds
// reported as truncated. NIfTI headers are built byte by byte here, so each test controls
// exactly the field it is about.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "util/process.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh::io {
namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
std::string raw_bytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// A single-file NIfTI-1 (.nii) header, little-endian, with the fields at their offsets of
// the NIfTI-1 standard (nifti1.h). Defaults: 4 x 4 x 4 uint8, pixdim 1, no transform codes.
struct Nifti1 {
  std::string h = std::string(352, '\0');  // 348-byte header + 4-byte extension flag

  Nifti1() {
    i32(0, 348);
    dims({4, 4, 4});
    datatype(2, 8);
    for (int i = 1; i <= 3; ++i) pixdim(i, 1);
    pixdim(0, 1);
    f32(108, 352);  // vox_offset
    std::memcpy(&h[344], "n+1\0", 4);
  }
  bool big_endian = false;  // set before the other fields: they are stored in this order

  void put(int at, const void* v, int n) {
    std::memcpy(&h[at], v, n);
    if (big_endian) std::reverse(h.begin() + at, h.begin() + at + n);
  }
  void i16(int at, std::int16_t v) { put(at, &v, 2); }
  void i32(int at, std::int32_t v) { put(at, &v, 4); }
  void f32(int at, float v) { put(at, &v, 4); }
  // The defaults again, in big-endian byte order.
  void make_big_endian() {
    const std::string magic = h.substr(344, 4);
    *this = Nifti1();
    big_endian = true;
    i32(0, 348);
    dims({4, 4, 4});
    datatype(2, 8);
    for (int i = 0; i <= 3; ++i) pixdim(i, 1);
    f32(108, 352);
    std::memcpy(&h[344], magic.data(), 4);
  }
  void dims(const std::vector<int>& d) {
    i16(40, static_cast<std::int16_t>(d.size()));
    for (std::size_t i = 0; i < d.size(); ++i) i16(42 + 2 * static_cast<int>(i), d[i]);
  }
  void dim(int i, int v) { i16(40 + 2 * i, static_cast<std::int16_t>(v)); }
  void datatype(int code, int bitpix) {
    i16(70, static_cast<std::int16_t>(code));
    i16(72, static_cast<std::int16_t>(bitpix));
  }
  void pixdim(int i, float v) { f32(76 + 4 * i, v); }
  void vox_offset(float v) { f32(108, v); }
  void scaling(float slope, float inter) {
    f32(112, slope);
    f32(116, inter);
  }
  // quaternion b, c, d and offsets x, y, z (RAS mm).
  void qform(int code, float b, float c, float d, float x, float y, float z) {
    i16(252, static_cast<std::int16_t>(code));
    const float v[6] = {b, c, d, x, y, z};
    for (int i = 0; i < 6; ++i) f32(256 + 4 * i, v[i]);
  }
  // rows of the 3 x 4 RAS affine.
  void sform(int code, const std::vector<std::vector<float>>& rows) {
    i16(254, static_cast<std::int16_t>(code));
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) f32(280 + 16 * r + 4 * c, rows[r][c]);
    }
  }
  void srow(int r, int c, float v) { f32(280 + 16 * r + 4 * c, v); }
};

class ImageHeaders : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return dir_.file(name); }
  // `header` followed by 64 uint8 voxels, one of them labelled 1.
  std::string write_nifti(const std::string& name, const Nifti1& header,
                          const std::string& data = std::string()) {
    std::string voxels = data;
    if (voxels.empty()) {
      voxels = std::string(64, '\0');
      voxels[21] = 1;
    }
    write_bytes(path(name), header.h + voxels);
    return path(name);
  }
  testutil::TempDir dir_;
};

void expect_error(const Result<image::LabelImage>& r, ErrorCode code, const std::string& part,
                  const std::string& what) {
  ASSERT_FALSE(r.is_ok()) << what;
  EXPECT_EQ(r.status().code(), code) << what << ": " << r.status().message();
  EXPECT_NE(r.status().message().find(part), std::string::npos)
      << what << ": \"" << r.status().message() << "\" lacks \"" << part << "\"";
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos) << "one line";
}

// ---- frame precedence ------------------------------------------------------------

// The example: qform diag(2,2,2) (code 1); sform the same shifted 50 mm in x
// (code 2). nibabel, FSL and SimNIBS place it by the sform.
Nifti1 qform_and_shifted_sform() {
  Nifti1 n;
  for (int i = 1; i <= 3; ++i) n.pixdim(i, 2);
  n.qform(1, 0, 0, 0, 0, 0, 0);
  n.sform(2, {{2, 0, 0, 50}, {0, 2, 0, 0}, {0, 0, 2, 0}});
  return n;
}

TEST_F(ImageHeaders, SformWinsOverQformAndTheDisagreementIsReported) {
  const std::string file = write_nifti("qs.nii", qform_and_shifted_sform());
  ImageReadReport report;
  auto im = read_label_image(file, {}, &report);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(report.frame, FrameSource::kSform);
  // RAS x = 50 -> LPS x = -50; axes x and y negated.
  EXPECT_EQ(im->geometry().origin(), Eigen::Vector3d(-50, 0, 0));
  EXPECT_EQ(im->geometry().spacing(), Eigen::Vector3d(2, 2, 2));
  EXPECT_EQ(im->geometry().direction(), Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("disagree by up to 50 mm and 0 degrees"), std::string::npos)
      << report.warnings[0];

  ReadImageOptions sform;
  sform.frame = NiftiFrame::kSform;
  auto s = read_label_image(file, sform, &report);
  ASSERT_TRUE(s.is_ok());
  EXPECT_EQ(s->geometry().origin(), Eigen::Vector3d(-50, 0, 0));

  ReadImageOptions qform;
  qform.frame = NiftiFrame::kQform;
  auto q = read_label_image(file, qform, &report);
  ASSERT_TRUE(q.is_ok()) << q.status().message();
  EXPECT_EQ(report.frame, FrameSource::kQform);
  EXPECT_EQ(q->geometry().origin(), Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(q->labels(), im->labels());
}

TEST_F(ImageHeaders, AgreeingTransformsGiveNoWarningAndRotatedQformsDisagreeInDegrees) {
  Nifti1 same;
  same.qform(1, 0, 0, 0, 10, 20, 30);
  same.sform(1, {{1, 0, 0, 10}, {0, 1, 0, 20}, {0, 0, 1, 30}});
  ImageReadReport report;
  ASSERT_TRUE(read_label_image(write_nifti("same.nii", same), {}, &report).is_ok());
  EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];

  // qform rotated 90 degrees about z (b = c = 0, d = sin 45).
  Nifti1 rotated = same;
  rotated.qform(1, 0, 0, static_cast<float>(std::sqrt(0.5)), 10, 20, 30);
  ASSERT_TRUE(read_label_image(write_nifti("rot.nii", rotated), {}, &report).is_ok());
  EXPECT_EQ(report.frame, FrameSource::kSform);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("and 90 degrees"), std::string::npos) << report.warnings[0];
}

TEST_F(ImageHeaders, QformIsUsedWithoutSformAndPixdimWithoutEither) {
  Nifti1 q;
  q.pixdim(1, 0.5);
  q.pixdim(2, 0.75);
  q.pixdim(3, 1.25);
  q.pixdim(0, -1);  // qfac -1 mirrors the third axis
  q.qform(1, 0, 0, 0, 5, 6, 7);
  ImageReadReport report;
  auto im = read_label_image(write_nifti("q.nii", q), {}, &report);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(report.frame, FrameSource::kQform);
  EXPECT_EQ(im->geometry().origin(), Eigen::Vector3d(-5, -6, 7));
  EXPECT_EQ(im->geometry().direction(), Eigen::Vector3d(-1, -1, -1).asDiagonal().toDenseMatrix());
  EXPECT_NEAR(im->geometry().spacing()[1], 0.75, 1e-7);

  Nifti1 none;
  none.pixdim(1, 3);
  auto p = read_label_image(write_nifti("p.nii", none), {}, &report);
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  EXPECT_EQ(report.frame, FrameSource::kPixdim);
  EXPECT_EQ(p->geometry().spacing(), Eigen::Vector3d(3, 1, 1));
  EXPECT_EQ(p->geometry().origin(), Eigen::Vector3d::Zero());
}

TEST_F(ImageHeaders, ChosenFrameWithCodeZeroIsRefused) {
  Nifti1 only_q;
  only_q.qform(1, 0, 0, 0, 0, 0, 0);
  Nifti1 only_s;
  only_s.sform(1, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}});
  ReadImageOptions sform, qform;
  sform.frame = NiftiFrame::kSform;
  qform.frame = NiftiFrame::kQform;
  expect_error(read_label_image(write_nifti("q.nii", only_q), sform), ErrorCode::kInvalidArgument,
               "sform_code 0", "--frame sform without sform");
  expect_error(read_label_image(write_nifti("s.nii", only_s), qform), ErrorCode::kInvalidArgument,
               "qform_code 0", "--frame qform without qform");
}

TEST_F(ImageHeaders, FrameOnOtherFormatsIsAWarning) {
  image::LabelImage im = image::LabelImage(
      image::ImageGeometry::axis_aligned({2, 2, 2}, Eigen::Vector3d::Ones()).value(),
      std::vector<Label>(8, 1));
  for (const char* name : {"a.nrrd", "a.mha", "a.v"}) {
    ASSERT_TRUE(write_label_image(im, path(name)).is_ok()) << name;
    ReadImageOptions qform;
    qform.frame = NiftiFrame::kQform;
    ImageReadReport report;
    ASSERT_TRUE(read_label_image(path(name), qform, &report).is_ok()) << name;
    EXPECT_EQ(report.frame, FrameSource::kHeader);
    ASSERT_EQ(report.warnings.size(), 1u) << name;
    EXPECT_NE(report.warnings[0].find("NIfTI files only"), std::string::npos);
  }
}

// Our own writer: NIfTI-1 with sform = qform, read back exactly (and without warning) for
// oblique and mirrored frames.
TEST_F(ImageHeaders, WrittenNiftiCarriesAgreeingSformAndQform) {
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix3d mirrored = rot;
  mirrored.col(1) *= -1;
  for (const Eigen::Matrix3d& d : {rot, mirrored}) {
    auto g = image::ImageGeometry::create({3, 4, 5}, Eigen::Vector3d(0.5, 1, 2),
                                          Eigen::Vector3d(-10, 20, 30), d);
    ASSERT_TRUE(g.is_ok());
    std::vector<Label> labels(60);
    for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = static_cast<Label>(i * 997);
    const image::LabelImage im(*g, labels);
    for (const char* name : {"w.nii", "w.nii.gz", "w.hdr"}) {
      ASSERT_TRUE(write_label_image(im, path(name)).is_ok()) << name;
      ImageReadReport report;
      auto back = read_label_image(path(name), {}, &report);
      ASSERT_TRUE(back.is_ok()) << name << ": " << back.status().message();
      EXPECT_EQ(report.frame, FrameSource::kSform);
      EXPECT_TRUE(report.warnings.empty()) << report.warnings[0];
      EXPECT_EQ(back->labels(), labels);
      EXPECT_LT((back->geometry().index_to_physical_matrix() - g->index_to_physical_matrix())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-6);
      EXPECT_LT((back->geometry().origin() - g->origin()).norm(), 1e-5);
      // And by the qform alone.
      ReadImageOptions qform;
      qform.frame = NiftiFrame::kQform;
      auto q = read_label_image(path(name), qform);
      ASSERT_TRUE(q.is_ok()) << q.status().message();
      EXPECT_LT((q->geometry().index_to_physical_matrix() - g->index_to_physical_matrix())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-6);
    }
  }
}

// Big-endian files (header and voxels) and Analyze 7.5 pairs (no magic, .hdr + .img,
// placed by pixdim) read like little-endian NIfTI.
TEST_F(ImageHeaders, BigEndianNiftiAndAnalyzePairsAreRead) {
  std::vector<std::uint16_t> values(64);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint16_t>(i * 1000);
  std::string be;
  for (std::uint16_t v : values) {
    be += static_cast<char>(v >> 8);
    be += static_cast<char>(v & 0xff);
  }
  Nifti1 n;
  n.make_big_endian();
  n.datatype(512, 16);  // uint16
  n.pixdim(2, 0.5);
  n.qform(1, 0, 0, 1, 3, 4, 5);  // 180 degrees about z: a = 0
  ImageReadReport report;
  auto im = read_label_image(write_nifti("be.nii", n, be), {}, &report);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(report.frame, FrameSource::kQform);
  EXPECT_EQ(std::vector<std::uint16_t>(im->labels().begin(), im->labels().end()), values);
  EXPECT_EQ(im->geometry().spacing(), Eigen::Vector3d(1, 0.5, 1));
  // RAS rotation diag(-1,-1,1), then LPS negates x and y: identity; origin (-3,-4,5).
  EXPECT_LT((im->geometry().direction() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_EQ(im->geometry().origin(), Eigen::Vector3d(-3, -4, 5));

  Nifti1 analyze;
  std::memset(&analyze.h[344], 0, 4);  // no magic: Analyze 7.5
  analyze.vox_offset(0);
  analyze.pixdim(3, 2);
  analyze.qform(1, 0.5f, 0.5f, 0.5f, 9, 9, 9);  // ignored: Analyze has no transform codes
  write_bytes(path("a.hdr"), analyze.h.substr(0, 348));
  std::string voxels(64, '\0');
  voxels[5] = 7;
  write_bytes(path("a.img"), voxels);
  for (const char* name : {"a.hdr", "a.img"}) {
    auto a = read_label_image(path(name), {}, &report);
    ASSERT_TRUE(a.is_ok()) << name << ": " << a.status().message();
    EXPECT_EQ(report.frame, FrameSource::kPixdim);
    EXPECT_EQ(a->labels()[5], 7);
    EXPECT_EQ(a->geometry().spacing(), Eigen::Vector3d(1, 1, 2));
    EXPECT_EQ(a->geometry().origin(), Eigen::Vector3d::Zero());
  }
}

// ---- header fields ------------------------------------------------------------------

struct BadField {
  std::string name;
  std::function<void(Nifti1&)> edit;
  ErrorCode code;
  std::string message;  // part of the expected message: the field
};

std::vector<BadField> bad_fields() {
  auto qform = [](Nifti1& n) { n.qform(1, 0, 0, 0, 0, 0, 0); };
  auto sform = [](Nifti1& n) { n.sform(1, {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}); };
  const auto G = ErrorCode::kInvalidGeometry;
  const auto C = ErrorCode::kCorruptFile;
  return {
      {"zero_pixdim_qform", [&](Nifti1& n) { qform(n), n.pixdim(1, 0); }, G, "pixdim[1]"},
      {"nan_pixdim_qform", [&](Nifti1& n) { qform(n), n.pixdim(2, kNan); }, G, "pixdim[2]"},
      {"negative_pixdim_qform", [&](Nifti1& n) { qform(n), n.pixdim(3, -1); }, G, "pixdim[3]"},
      {"zero_pixdim_no_codes", [](Nifti1& n) { n.pixdim(2, 0); }, G, "pixdim[2]"},
      {"nan_pixdim_no_codes", [](Nifti1& n) { n.pixdim(1, kNan); }, G, "pixdim[1]"},
      {"inf_pixdim_no_codes", [](Nifti1& n) { n.pixdim(3, kInf); }, G, "pixdim[3]"},
      {"quaternion_too_long", [](Nifti1& n) { n.qform(1, 0.8f, 0.8f, 0.1f, 0, 0, 0); }, G,
       "quatern_b/c/d"},
      {"nan_quaternion", [](Nifti1& n) { n.qform(1, 0, kNan, 0, 0, 0, 0); }, G, "quatern_c"},
      {"inf_qoffset", [](Nifti1& n) { n.qform(1, 0, 0, 0, 0, kInf, 0); }, G, "qoffset_y"},
      {"nan_qfac", [&](Nifti1& n) { qform(n), n.pixdim(0, kNan); }, G, "pixdim[0] (qfac)"},
      {"nan_srow_x", [&](Nifti1& n) { sform(n), n.srow(0, 3, kNan); }, G, "srow_x[3]"},
      {"inf_srow_z", [&](Nifti1& n) { sform(n), n.srow(2, 1, -kInf); }, G, "srow_z[1]"},
      {"nan_srow_y", [&](Nifti1& n) { sform(n), n.srow(1, 1, kNan); }, G, "srow_y[1]"},
      {"singular_sform", [&](Nifti1& n) { sform(n), n.srow(2, 2, 0); }, G, "sform"},
      {"dim0_zero", [](Nifti1& n) { n.dim(0, 0); }, C, "dim[0]"},
      {"dim0_too_big", [](Nifti1& n) { n.dim(0, 9); }, C, "dim[0]"},
      {"dim_zero", [](Nifti1& n) { n.dim(2, 0); }, C, "dim[2]"},
      {"dim_negative", [](Nifti1& n) { n.dim(3, -4); }, C, "dim[3]"},
      {"bitpix_mismatch", [](Nifti1& n) { n.datatype(2, 16); }, C, "bitpix"},
      {"complex_datatype", [](Nifti1& n) { n.datatype(32, 64); }, ErrorCode::kUnsupportedFormat,
       "voxel type 32"},
      {"nan_vox_offset", [](Nifti1& n) { n.vox_offset(kNan); }, C, "vox_offset"},
      {"vox_offset_in_header", [](Nifti1& n) { n.vox_offset(100); }, C, "vox_offset"},
      {"negative_vox_offset", [](Nifti1& n) { n.vox_offset(-352); }, C, "vox_offset"},
      {"nan_scl_slope", [](Nifti1& n) { n.scaling(kNan, 0); }, C, "scl_slope"},
      {"inf_scl_inter", [](Nifti1& n) { n.scaling(1, kInf); }, C, "scl_inter"},
  };
}

class NiftiBadField : public ImageHeaders, public ::testing::WithParamInterface<BadField> {};

TEST_P(NiftiBadField, IsRefusedNamingTheField) {
  Nifti1 n;
  GetParam().edit(n);
  for (const char* ext : {".nii", ".nii.gz"}) {
    std::string file = write_nifti(GetParam().name + ".nii", n);
    if (std::string(ext) == ".nii.gz") {
      // The same bytes gzip-compressed.
      const auto gz = testutil::run_process({"gzip", "-kf", file});
      ASSERT_EQ(gz.exit_code, 0) << gz.err;
      file += ".gz";
    }
    expect_error(read_label_image(file), GetParam().code, GetParam().message, file);
  }
}

INSTANTIATE_TEST_SUITE_P(Fields, NiftiBadField, ::testing::ValuesIn(bad_fields()),
                         [](const ::testing::TestParamInfo<BadField>& i) { return i.param.name; });

// A transform that is not used does not need valid fields: a file placed by its sform
// may leave pixdim at 0 (only column norms count), and the broken unused qform is a
// warning.
TEST_F(ImageHeaders, FieldsOfUnusedTransformsDoNotMatter) {
  Nifti1 n;
  n.pixdim(1, 0);
  n.sform(1, {{2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}});
  ImageReadReport report;
  auto im = read_label_image(write_nifti("s.nii", n), {}, &report);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  EXPECT_EQ(im->geometry().spacing(), Eigen::Vector3d(2, 2, 2));
  n.qform(1, 0, kNan, 0, 0, 0, 0);
  im = read_label_image(write_nifti("s2.nii", n), {}, &report);
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("the qform (not used) is invalid"), std::string::npos)
      << report.warnings[0];
}

struct BadText {
  std::string name;  // file name (extension picks the format)
  std::string bytes;
  std::string field;
};

TEST_F(ImageHeaders, NonFiniteNrrdAndMetaImageGeometryIsRefusedNamingTheField) {
  const std::string data(8, '\1');
  auto nrrd = [&](const std::string& lines) {
    return "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n" + lines +
           "encoding: raw\nendian: little\n\n" + data;
  };
  auto mha = [&](const std::string& lines) {
    return "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n" + lines +
           "ElementDataFile = LOCAL\n" + data;
  };
  const std::string space = "space: left-posterior-superior\n";
  const std::vector<BadText> cases = {
      {"dir.nrrd", nrrd(space + "space directions: (nan,0,0) (0,1,0) (0,0,1)\n"),
       "space directions"},
      {"dirinf.nrrd", nrrd(space + "space directions: (1,0,0) (0,inf,0) (0,0,1)\n"),
       "space directions"},
      {"origin.nrrd",
       nrrd(space + "space directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: (0,-inf,0)\n"),
       "space origin"},
      {"spacings.nrrd", nrrd("spacings: 1 NaN 1\n"), "spacings"},
      {"huge.nrrd", nrrd("spacings: 1 1e999 1\n"), "spacings"},
      {"spacing.mha", mha("ElementSpacing = 1 nan 1\n"), "ElementSpacing"},
      {"offset.mha", mha("Offset = 0 0 inf\n"), "Offset"},
      {"matrix.mha", mha("TransformMatrix = 1 0 0 0 nan 0 0 0 1\n"), "TransformMatrix"},
      {"origin.mha", mha("Origin = -inf 0 0\n"), "Origin"},
  };
  for (const auto& c : cases) {
    write_bytes(path(c.name), c.bytes);
    expect_error(read_label_image(path(c.name)), ErrorCode::kInvalidGeometry, "\"" + c.field + "\"",
                 c.name);
  }
}

// ---- NaN and Inf voxels ----------------------------------------------------------

TEST_F(ImageHeaders, NonFiniteVoxelsAreRefusedWithTheirCountsInEveryFormat) {
  std::vector<float> v(8, 1.0f);
  v[2] = kNan;
  v[5] = kInf;
  v[6] = -kInf;
  v[7] = kNan;
  const std::string expected = "2 NaN and 2 +/-Inf voxels (the first at voxel 2)";

  Nifti1 n;
  n.dims({2, 2, 2});
  n.datatype(16, 32);
  write_nifti("f.nii", n, raw_bytes(v));
  Nifti1 scaled = n;  // scl_slope keeps NaN NaN and Inf Inf
  scaled.scaling(2, 1);
  write_nifti("scaled.nii", scaled, raw_bytes(v));
  std::vector<double> d(v.begin(), v.end());
  Nifti1 f64 = n;
  f64.datatype(64, 64);
  write_nifti("d.nii", f64, raw_bytes(d));
  write_bytes(path("f.nrrd"),
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
              "endian: little\n\n" +
                  raw_bytes(v));
  write_bytes(path("f.mha"),
              "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_FLOAT\n"
              "ElementDataFile = LOCAL\n" +
                  raw_bytes(v));
  // Vista stores floats big-endian.
  std::string be = raw_bytes(v);
  for (std::size_t i = 0; i < be.size(); i += 4)
    std::swap(be[i], be[i + 3]), std::swap(be[i + 1], be[i + 2]);
  write_bytes(path("f.v"),
              "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 32\n\t\tnbands: 2\n"
              "\t\tnrows: 2\n\t\tncolumns: 2\n\t\trepn: float\n\t}\n}\n\f\n" +
                  be);
  for (const char* name : {"f.nii", "scaled.nii", "d.nii", "f.nrrd", "f.mha", "f.v"}) {
    expect_error(read_label_image(path(name)), ErrorCode::kCorruptFile, expected, name);
  }
}

// ---- shear ------------------------------------------------------------------------

TEST_F(ImageHeaders, ShearedGridsAreRefusedInEveryFormat) {
  const std::string data(8, '\1');
  Nifti1 n;
  n.dims({2, 2, 2});
  // Axis 1 leans 30 degrees towards axis 0: columns (1,0,0) and (sin 30, cos 30, 0).
  n.sform(1, {{1, 0.5f, 0, 0}, {0, 0.8660254f, 0, 0}, {0, 0, 1, 0}});
  write_nifti("shear.nii", n, data);
  Nifti1 with_q = n;
  with_q.qform(1, 0, 0, 0, 0, 0, 0);
  write_nifti("shear_q.nii", with_q, data);
  write_bytes(path("shear.nrrd"),
              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
              "space: left-posterior-superior\n"
              "space directions: (1,0,0) (0.5,0.8660254,0) (0,0,1)\nencoding: raw\n\n" +
                  data);
  write_bytes(path("shear.mha"),
              "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
              "TransformMatrix = 1 0 0 0.5 0.8660254 0 0 0 1\nElementDataFile = LOCAL\n" +
                  data);
  for (const char* name : {"shear.nii", "shear_q.nii", "shear.nrrd", "shear.mha"}) {
    expect_error(read_label_image(path(name)), ErrorCode::kInvalidGeometry,
                 "sheared: image axes 0 and 1 are 60", name);
  }
  // The NIfTI with a valid qform points at it.
  auto r = read_label_image(path("shear_q.nii"));
  EXPECT_NE(r.status().message().find("--frame qform"), std::string::npos);
  ReadImageOptions qform;
  qform.frame = NiftiFrame::kQform;
  EXPECT_TRUE(read_label_image(path("shear_q.nii"), qform).is_ok());
}

// A rotation stored in float32 is not orthonormal to double precision; it is accepted and
// made exactly orthonormal, so voxel volumes are exact spacing products.
TEST_F(ImageHeaders, Float32RotationsPassAndBecomeOrthonormal) {
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(3, -1, 2).normalized()).toRotationMatrix();
  Nifti1 n;
  std::vector<std::vector<float>> rows(3, std::vector<float>(4, 0));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rows[r][c] = static_cast<float>(rot(r, c) * (c + 1) * 0.7);
  }
  n.sform(1, rows);
  auto im = read_label_image(write_nifti("rot.nii", n));
  ASSERT_TRUE(im.is_ok()) << im.status().message();
  const Eigen::Matrix3d& d = im->geometry().direction();
  EXPECT_LT((d.transpose() * d - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(std::abs(im->geometry().index_to_physical_matrix().determinant()),
              im->geometry().voxel_volume(), 1e-12);
  EXPECT_NEAR(im->geometry().voxel_volume(), 0.7 * 1.4 * 2.1, 1e-6);
}

// ---- truncated, not out of memory -------------------------------------------------

TEST_F(ImageHeaders, HeadersClaimingFarMoreDataThanTheFileHoldsAreTruncated) {
  // 4096 x 4096 x 1000 float64: 134 GB, beyond memory, but within the voxel limit; each
  // file holds a few bytes.
  Nifti1 n;
  n.dims({4096, 4096, 1000});
  n.datatype(64, 64);
  write_nifti("big.nii", n, std::string(16, '\0'));
  write_nifti("big_gz.nii", n, std::string(16, '\0'));
  ASSERT_EQ(testutil::run_process({"gzip", "-f", path("big_gz.nii")}).exit_code, 0);
  const std::string nrrd_head =
      "NRRD0004\ntype: double\ndimension: 3\nsizes: 4096 4096 1000\nendian: little\n";
  write_bytes(path("big.nrrd"), nrrd_head + "encoding: raw\n\n" + std::string(16, '\0'));
  write_bytes(path("big.nhdr"), nrrd_head + "encoding: raw\ndata file: big.raw\n");
  write_bytes(path("big.raw"), std::string(16, '\0'));
  write_bytes(path("big_gzip.nrrd"), nrrd_head + "encoding: gzip\n\n" + std::string(64, '\0'));
  write_bytes(path("big.mha"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4096 4096 1000\n"
              "ElementType = MET_DOUBLE\nElementDataFile = LOCAL\n" +
                  std::string(16, '\0'));
  write_bytes(path("big.mhd"),
              "ObjectType = Image\nNDims = 3\nDimSize = 4096 4096 1000\n"
              "ElementType = MET_DOUBLE\nElementDataFile = big.raw\n");
  // Vista: a block declared as long as the image needs, but the file ends early.
  write_bytes(path("big.v"),
              "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 16\n\t\tnbands: 1000\n"
              "\t\tnrows: 4096\n\t\tncolumns: 4096\n\t\trepn: double\n\t}\n}\n\f\n" +
                  std::string(16, '\0'));
  write_bytes(path("big_block.v"),
              "V-data 2 {\n\timage: image {\n\t\tdata: 0\n\t\tlength: 134217728000\n"
              "\t\tnbands: 1000\n\t\tnrows: 4096\n\t\tncolumns: 4096\n\t\trepn: double\n\t}\n}\n"
              "\f\n" +
                  std::string(16, '\0'));
  for (const char* name : {"big.nii", "big_gz.nii.gz", "big.nrrd", "big.nhdr", "big_gzip.nrrd",
                           "big.mha", "big.mhd", "big.v", "big_block.v"}) {
    expect_error(read_label_image(path(name)), ErrorCode::kCorruptFile, "truncated", name);
  }
}

}  // namespace
}  // namespace voxmesh::io
