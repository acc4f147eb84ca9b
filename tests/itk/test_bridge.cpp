// The ITK bridge: LabelImage/ScalarImage <-> itk::Image round trips with their full
// geometry (anisotropic spacing, oblique and mirrored directions), index <-> physical
// agreement between ImageGeometry and ITK, refusal of images that do not fit, and the IO
// factories that voxmesh::itk registers for ITK's file reader and writer.
#include <gtest/gtest.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageIOFactory.h>
#include <itkNrrdImageIO.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "util/process.h"
#include "util/synthetic.h"
#include "voxmesh/itk/bridge.h"

namespace voxmesh::itk_bridge {
namespace {

struct GeometryCase {
  std::string name;
  std::array<std::int64_t, 3> size;
  Eigen::Vector3d spacing;
  Eigen::Vector3d origin;
  Eigen::Matrix3d direction;
};

Eigen::Matrix3d mirrored_oblique_z() {
  Eigen::Matrix3d m = testutil::oblique_rotation();
  m.col(2) *= -1;
  return m;
}

std::vector<GeometryCase> geometry_cases() {
  return {
      {"AxisAligned",
       {3, 4, 5},
       Eigen::Vector3d::Ones(),
       Eigen::Vector3d::Zero(),
       Eigen::Matrix3d::Identity()},
      {"Anisotropic",
       {4, 3, 2},
       Eigen::Vector3d(0.3, 1.1, 2.7),
       Eigen::Vector3d(-10, 5, 3.25),
       Eigen::Matrix3d::Identity()},
      {"Oblique",
       {5, 4, 3},
       Eigen::Vector3d(0.5, 0.75, 1.5),
       Eigen::Vector3d(12.5, -7, 30),
       testutil::oblique_rotation()},
      {"MirroredX",
       {3, 5, 4},
       Eigen::Vector3d(1.2, 0.9, 0.4),
       Eigen::Vector3d(-3, -4, 100),
       testutil::mirrored_frame()},
      {"MirroredZ",
       {2, 3, 6},
       Eigen::Vector3d(2, 1, 0.25),
       Eigen::Vector3d(0.1, 0.2, 0.3),
       mirrored_oblique_z()},
      {"SingleVoxel",
       {1, 1, 1},
       Eigen::Vector3d(0.7, 0.7, 3),
       Eigen::Vector3d(1, 2, 3),
       testutil::oblique_rotation()},
  };
}

image::ImageGeometry make_geometry(const GeometryCase& c) {
  return image::ImageGeometry::create(c.size, c.spacing, c.origin, c.direction).value();
}

// Every value class: background, small labels, the largest label.
image::LabelImage patterned_labels(const image::ImageGeometry& g) {
  image::LabelImage im(g);
  std::int64_t n = 0;
  for (Label& l : im.labels()) l = static_cast<Label>((n++ * 7919) % (kMaxLabel + 1));
  im.labels().back() = kMaxLabel;
  return im;
}

// A signed-distance-like field: negative, zero, fractional and large values.
image::ScalarImage patterned_field(const image::ImageGeometry& g) {
  image::ScalarImage im(g);
  for (std::int64_t n = 0; n < im.num_voxels(); ++n) {
    im.data()[n] = 0.37f * static_cast<float>(n) - 4.0f;
  }
  im.data()[0] = -1e30f;
  return im;
}

ItkLabelImage::IndexType itk_index(std::int64_t i, std::int64_t j, std::int64_t k) {
  return {{i, j, k}};
}

void expect_same_itk_geometry(const image::ImageGeometry& g, const itk::ImageBase<3>& im) {
  const auto& region = im.GetLargestPossibleRegion();
  EXPECT_EQ(im.GetBufferedRegion(), region);
  for (unsigned a = 0; a < 3; ++a) {
    EXPECT_EQ(region.GetIndex(a), 0);
    EXPECT_EQ(static_cast<std::int64_t>(region.GetSize(a)), g.size()[a]);
    EXPECT_EQ(im.GetSpacing()[a], g.spacing()[a]);
    EXPECT_EQ(im.GetOrigin()[a], g.origin()[a]);
    for (unsigned b = 0; b < 3; ++b) EXPECT_EQ(im.GetDirection()(a, b), g.direction()(a, b));
  }
}

void expect_same_geometry(const image::ImageGeometry& a, const image::ImageGeometry& b,
                          double tolerance = 0) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_LE((a.spacing() - b.spacing()).cwiseAbs().maxCoeff(), tolerance);
  EXPECT_LE((a.origin() - b.origin()).cwiseAbs().maxCoeff(), tolerance);
  EXPECT_LE((a.direction() - b.direction()).cwiseAbs().maxCoeff(), tolerance);
}

class BridgeGeometry : public ::testing::TestWithParam<GeometryCase> {};

TEST_P(BridgeGeometry, LabelImageRoundTrip) {
  const image::LabelImage im = patterned_labels(make_geometry(GetParam()));
  auto itk_image = to_itk(im);
  ASSERT_TRUE(itk_image.is_ok()) << itk_image.status().message();
  expect_same_itk_geometry(im.geometry(), **itk_image);
  const auto& s = im.size();
  for (std::int64_t k = 0; k < s[2]; ++k)
    for (std::int64_t j = 0; j < s[1]; ++j)
      for (std::int64_t i = 0; i < s[0]; ++i) {
        ASSERT_EQ((*itk_image)->GetPixel(itk_index(i, j, k)), im.at(i, j, k)) << i << j << k;
      }

  auto back = from_itk(**itk_image);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_geometry(back->geometry(), im.geometry());
  EXPECT_EQ(back->labels(), im.labels());
  EXPECT_EQ(back->geometry().is_mirrored(), im.geometry().is_mirrored());
}

TEST_P(BridgeGeometry, ScalarImageRoundTrip) {
  const image::ScalarImage im = patterned_field(make_geometry(GetParam()));
  auto itk_image = to_itk(im);
  ASSERT_TRUE(itk_image.is_ok()) << itk_image.status().message();
  expect_same_itk_geometry(im.geometry(), **itk_image);
  const auto& s = im.size();
  for (std::int64_t k = 0; k < s[2]; ++k)
    for (std::int64_t j = 0; j < s[1]; ++j)
      for (std::int64_t i = 0; i < s[0]; ++i) {
        ASSERT_EQ((*itk_image)->GetPixel(itk_index(i, j, k)), im.at(i, j, k)) << i << j << k;
      }

  auto back = from_itk(**itk_image);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_geometry(back->geometry(), im.geometry());
  EXPECT_EQ(back->values(), im.values());
}

// ImageGeometry and ITK put every voxel centre, and every point between them, at the same
// physical point, and map physical points back to the same continuous index.
TEST_P(BridgeGeometry, IndexToPhysicalAgreesWithItk) {
  const image::ImageGeometry g = make_geometry(GetParam());
  auto itk_image = to_itk(image::LabelImage(g));
  ASSERT_TRUE(itk_image.is_ok()) << itk_image.status().message();
  const auto& s = g.size();
  const double scale = 1 + g.origin().cwiseAbs().maxCoeff() + 10 * g.spacing().maxCoeff();
  const std::vector<Eigen::Vector3d> indices = {
      {0, 0, 0},
      {double(s[0] - 1), double(s[1] - 1), double(s[2] - 1)},
      {double(s[0] - 1), 0, 0},
      {0, double(s[1] - 1), double(s[2] - 1)},
      {double(s[0] / 2), double(s[1] / 3), double(s[2] - 1)},
  };
  for (const Eigen::Vector3d& index : indices) {
    ItkLabelImage::PointType p;
    (*itk_image)
        ->TransformIndexToPhysicalPoint(
            itk_index(std::int64_t(index[0]), std::int64_t(index[1]), std::int64_t(index[2])), p);
    const Eigen::Vector3d ours = g.index_to_physical(index);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(ours[a], p[a], 1e-12 * scale) << index.transpose();
  }
  // Voxel corners and points outside the image: continuous indices.
  for (const Eigen::Vector3d& index :
       {Eigen::Vector3d(-0.5, -0.5, -0.5), Eigen::Vector3d(s[0] - 0.5, s[1] - 0.5, s[2] - 0.5),
        Eigen::Vector3d(0.25, -3.75, 7.5)}) {
    itk::ContinuousIndex<double, 3> ci;
    for (int a = 0; a < 3; ++a) ci[a] = index[a];
    ItkLabelImage::PointType p;
    (*itk_image)->TransformContinuousIndexToPhysicalPoint(ci, p);
    const Eigen::Vector3d ours = g.index_to_physical(index);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(ours[a], p[a], 1e-12 * scale) << index.transpose();

    itk::ContinuousIndex<double, 3> back;
    (*itk_image)->TransformPhysicalPointToContinuousIndex(p, back);
    const Eigen::Vector3d our_back = g.physical_to_index(ours);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(our_back[a], back[a], 1e-9) << index.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(Geometries, BridgeGeometry, ::testing::ValuesIn(geometry_cases()),
                         [](const auto& info) { return info.param.name; });

// An ITK region that does not start at index 0 (a crop filter's output): our index
// (i, j, k) is ITK's start + (i, j, k), at the same physical point.
TEST(Bridge, NonZeroStartIndexMovesTheOrigin) {
  auto im = ItkScalarImage::New();
  ItkScalarImage::RegionType region;
  region.SetIndex(itk_index(5, -2, 3));
  region.SetSize({{2, 3, 4}});
  im->SetRegions(region);
  ItkScalarImage::SpacingType spacing;
  spacing[0] = 0.5;
  spacing[1] = 1.25;
  spacing[2] = 2;
  im->SetSpacing(spacing);
  ItkScalarImage::PointType origin;
  origin[0] = 10;
  origin[1] = -20;
  origin[2] = 30;
  im->SetOrigin(origin);
  ItkScalarImage::DirectionType direction;
  const Eigen::Matrix3d d = testutil::mirrored_frame();
  for (unsigned a = 0; a < 3; ++a)
    for (unsigned b = 0; b < 3; ++b) direction(a, b) = d(a, b);
  im->SetDirection(direction);
  im->Allocate();
  float* buffer = im->GetBufferPointer();
  for (int n = 0; n < 24; ++n) buffer[n] = static_cast<float>(n);

  auto ours = from_itk(*im);
  ASSERT_TRUE(ours.is_ok()) << ours.status().message();
  EXPECT_EQ(ours->size(), (std::array<std::int64_t, 3>{2, 3, 4}));
  for (std::int64_t k = 0; k < 4; ++k)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t i = 0; i < 2; ++i) {
        const auto index = itk_index(5 + i, -2 + j, 3 + k);
        EXPECT_EQ(ours->at(i, j, k), im->GetPixel(index));
        ItkScalarImage::PointType p;
        im->TransformIndexToPhysicalPoint(index, p);
        const Eigen::Vector3d q =
            ours->geometry().index_to_physical(Eigen::Vector3d(double(i), double(j), double(k)));
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(q[a], p[a], 1e-12) << i << j << k;
      }
}

// ---- refusals ----------------------------------------------------------------------

TEST(Bridge, RefusesALabelArrayThatDoesNotMatchTheGeometry) {
  image::LabelImage im = patterned_labels(make_geometry(geometry_cases()[2]));
  im.labels().pop_back();
  auto itk_image = to_itk(im);
  ASSERT_FALSE(itk_image.is_ok());
  EXPECT_EQ(itk_image.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(itk_image.status().message().find("holds 59 values for 60 voxels"), std::string::npos)
      << itk_image.status().message();
}

TEST(Bridge, RefusesEmptyImages) {
  auto labels = to_itk(image::LabelImage());
  ASSERT_FALSE(labels.is_ok());
  EXPECT_EQ(labels.status().code(), ErrorCode::kInvalidArgument);
  auto field = to_itk(image::ScalarImage());
  ASSERT_FALSE(field.is_ok());
  EXPECT_EQ(field.status().code(), ErrorCode::kInvalidArgument);
}

TEST(Bridge, RefusesASizeBeyondA64BitIndex) {
  auto im = ItkLabelImage::New();
  ItkLabelImage::RegionType region;
  region.SetSize({{itk::SizeValueType{1} << 63, 1, 1}});
  im->SetLargestPossibleRegion(region);  // never allocated: refused before the buffer
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kTooLarge);
  EXPECT_NE(ours.status().message().find("beyond a 64-bit voxel index"), std::string::npos)
      << ours.status().message();
}

TEST(Bridge, RefusesAVoxelCountThatOverflows) {
  auto im = ItkScalarImage::New();
  ItkScalarImage::RegionType region;
  const itk::SizeValueType big = itk::SizeValueType{1} << 31;
  region.SetSize({{big, big, big}});
  im->SetLargestPossibleRegion(region);
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kTooLarge);
  EXPECT_NE(ours.status().message().find("overflows a 64-bit voxel count"), std::string::npos)
      << ours.status().message();
}

TEST(Bridge, RefusesAZeroSize) {
  auto im = ItkLabelImage::New();
  im->SetRegions(ItkLabelImage::SizeType{{0, 3, 3}});
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kInvalidGeometry);
}

TEST(Bridge, RefusesAPartlyBufferedImage) {
  auto im = ItkLabelImage::New();
  ItkLabelImage::RegionType whole;
  whole.SetSize({{4, 4, 4}});
  ItkLabelImage::RegionType piece;
  piece.SetSize({{4, 4, 2}});
  piece.SetIndex(itk_index(0, 0, 2));
  im->SetLargestPossibleRegion(whole);
  im->SetBufferedRegion(piece);
  im->Allocate();
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(ours.status().message().find("buffers 4 x 4 x 2 pixels at (0, 0, 2) of its 4 x 4 x 4"),
            std::string::npos)
      << ours.status().message();
}

TEST(Bridge, RefusesAnUnallocatedImage) {
  auto im = ItkScalarImage::New();
  im->SetRegions(ItkLabelImage::SizeType{{4, 4, 4}});
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(ours.status().message().find("not allocated"), std::string::npos)
      << ours.status().message();
}

TEST(Bridge, RefusesANegativeSpacing) {
  auto im = ItkLabelImage::New();
  im->SetRegions(ItkLabelImage::SizeType{{2, 2, 2}});
  ItkLabelImage::SpacingType spacing(1.0);
  spacing[1] = -1;
  im->SetSpacing(spacing);
  im->Allocate();
  auto ours = from_itk(*im);
  ASSERT_FALSE(ours.is_ok());
  EXPECT_EQ(ours.status().code(), ErrorCode::kInvalidGeometry);
}

// ---- IO factories and file headers -------------------------------------------------

// voxmesh::itk hands on ITK's generated factory registration: ImageFileReader/Writer find
// the NRRD and MetaImage IOs by extension without being told.
TEST(BridgeFactories, ImageIosAreRegistered) {
  const std::vector<std::pair<std::string, std::string>> expected = {{"a.nrrd", "NrrdImageIO"},
                                                                     {"a.nhdr", "NrrdImageIO"},
                                                                     {"a.mha", "MetaImageIO"},
                                                                     {"a.mhd", "MetaImageIO"}};
  for (const auto& [name, io_class] : expected) {
    auto io = itk::ImageIOFactory::CreateImageIO(name.c_str(), itk::IOFileModeEnum::WriteMode);
    ASSERT_TRUE(io) << name;
    EXPECT_EQ(io->GetNameOfClass(), io_class) << name;
  }
}

// ITK's NIfTI IO is not built in: its bundled niftiio would clash with nifticlib, which
// reads and writes NIfTI for voxmesh (the no_itk_niftiio test checks the binaries).
TEST(BridgeFactories, ItkNiftiIoIsNotRegistered) {
  for (const char* name : {"a.nii", "a.nii.gz", "a.hdr"}) {
    auto io = itk::ImageIOFactory::CreateImageIO(name, itk::IOFileModeEnum::WriteMode);
    EXPECT_FALSE(io) << name << ": " << (io ? io->GetNameOfClass() : "");
  }
}

class BridgeFiles : public ::testing::TestWithParam<std::string> {
 protected:
  testutil::TempDir dir_;
};

// Through files, with the IO ITK's factories choose: labels exact, geometry within what
// the format stores (NIfTI keeps float32).
TEST_P(BridgeFiles, LabelImageRoundTripThroughItkFiles) {
  const image::LabelImage im = patterned_labels(make_geometry(geometry_cases()[3]));
  const std::string path = dir_.file("labels" + GetParam());
  auto itk_image = to_itk(im);
  ASSERT_TRUE(itk_image.is_ok()) << itk_image.status().message();
  auto writer = itk::ImageFileWriter<ItkLabelImage>::New();
  writer->SetFileName(path);
  writer->SetInput(*itk_image);
  ASSERT_NO_THROW(writer->Update());

  auto reader = itk::ImageFileReader<ItkLabelImage>::New();
  reader->SetFileName(path);
  ASSERT_NO_THROW(reader->Update());
  auto back = from_itk(*reader->GetOutput());
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  expect_same_geometry(back->geometry(), im.geometry(), 1e-5);
  EXPECT_EQ(back->labels(), im.labels());
}

INSTANTIATE_TEST_SUITE_P(Formats, BridgeFiles, ::testing::Values(".nrrd", ".mha"),
                         [](const auto& info) { return info.param.substr(1, 3); });

TEST(BridgeHeader, GeometryOfAHeaderIsThatOfTheImage) {
  testutil::TempDir dir;
  const image::ScalarImage im = patterned_field(make_geometry(geometry_cases()[4]));
  auto itk_image = to_itk(im);
  ASSERT_TRUE(itk_image.is_ok()) << itk_image.status().message();
  auto writer = itk::ImageFileWriter<ItkScalarImage>::New();
  writer->SetFileName(dir.file("field.nrrd"));
  writer->SetInput(*itk_image);
  ASSERT_NO_THROW(writer->Update());

  auto io = itk::NrrdImageIO::New();
  io->SetFileName(dir.file("field.nrrd"));
  ASSERT_NO_THROW(io->ReadImageInformation());
  auto g = geometry_of_header(*io);
  ASSERT_TRUE(g.is_ok()) << g.status().message();
  expect_same_geometry(*g, im.geometry(), 1e-9);
}

}  // namespace
}  // namespace voxmesh::itk_bridge
