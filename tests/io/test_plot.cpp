// Line plots as PNG: read back with VTK's PNG reader (an independent decoder path), the
// series found at their data points, refusals leave no file.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPointData.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "util/process.h"
#include "voxmesh/io/plot.h"

namespace voxmesh::io {
namespace {

// An image read back: rows from the top, RGB.
struct PlotImage {
  int width = 0, height = 0, components = 0;
  std::vector<std::uint8_t> rgb;
  std::array<std::uint8_t, 3> at(int column, int row) const {
    const std::size_t i = (static_cast<std::size_t>(row) * width + column) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

PlotImage read_png(const std::string& path) {
  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  PlotImage out;
  int dims[3];
  image->GetDimensions(dims);
  out.width = dims[0];
  out.height = dims[1];
  out.components = image->GetNumberOfScalarComponents();
  if (out.components != 3 || image->GetScalarType() != VTK_UNSIGNED_CHAR) return out;
  const auto* data = static_cast<const std::uint8_t*>(image->GetScalarPointer());
  out.rgb.resize(static_cast<std::size_t>(out.width) * out.height * 3);
  const std::size_t row_bytes = static_cast<std::size_t>(out.width) * 3;
  for (int r = 0; r < out.height; ++r) {  // VTK rows start at the bottom
    std::copy_n(data + static_cast<std::size_t>(out.height - 1 - r) * row_bytes, row_bytes,
                out.rgb.begin() + static_cast<std::ptrdiff_t>(r * row_bytes));
  }
  return out;
}

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// Error against element count for four meshing methods: what `validate sphere` draws.
LinePlot plot_convergence_sample() {
  LinePlot plot;
  plot.title = "l = 1 energy-norm error, 4-shell sphere";
  plot.x_label = "elements";
  plot.y_label = "relative error";
  plot.series = {
      {"hex", {3.1e4, 2.5e5, 2.0e6}, {0.081, 0.042, 0.021}},
      {"hex-shift", {3.1e4, 2.5e5, 2.0e6}, {0.034, 0.016, 0.0079}},
      {"tet5", {1.55e5, 1.25e6, 1.0e7}, {0.11, 0.052, 0.026}},
      {"tet6", {1.9e5, 1.5e6, 1.2e7}, {0.095, 0.047, 0.023}},
  };
  return plot;
}

// Whether some pixel within `radius` of (column, row) has exactly `colour`.
bool plot_colour_near(const PlotImage& image, double column, double row,
                      std::array<std::uint8_t, 3> colour, int radius = 2) {
  const int c0 = static_cast<int>(std::floor(column)), r0 = static_cast<int>(std::floor(row));
  for (int r = r0 - radius; r <= r0 + radius; ++r) {
    for (int c = c0 - radius; c <= c0 + radius; ++c) {
      if (c < 0 || r < 0 || c >= image.width || r >= image.height) continue;
      if (image.at(c, r) == colour) return true;
    }
  }
  return false;
}

TEST(Plot, WritesAnRgbPngOfTheRequestedSizeOnWhite) {
  testutil::TempDir dir;
  LinePlot plot = plot_convergence_sample();
  plot.width = 640;
  plot.height = 400;
  const std::string path = dir.file("plot.png");
  ASSERT_TRUE(write_line_plot_png(plot, path).is_ok());
  const PlotImage image = read_png(path);
  EXPECT_EQ(image.width, 640);
  EXPECT_EQ(image.height, 400);
  ASSERT_EQ(image.components, 3);
  const std::array<std::uint8_t, 3> white{255, 255, 255};
  EXPECT_EQ(image.at(0, 0), white);
  EXPECT_EQ(image.at(639, 0), white);
  EXPECT_EQ(image.at(639, 399), white);
  EXPECT_EQ(image.at(0, 399), white);
  // The file holds exactly what render_line_plot draws.
  Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
  ASSERT_TRUE(rgb.is_ok());
  EXPECT_TRUE(*rgb == image.rgb);
  // No temporary left beside it.
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"plot.png"});

  // A sample to look at (the brief asks for a visual check): VOXMESH_PLOT_SAMPLE=path.
  if (const char* sample = std::getenv("VOXMESH_PLOT_SAMPLE")) {
    EXPECT_TRUE(write_line_plot_png(plot_convergence_sample(), sample).is_ok());
  }
}

TEST(Plot, EverySeriesColourSitsAtItsDataPoints) {
  const LinePlot plot = plot_convergence_sample();
  testutil::TempDir dir;
  const std::string path = dir.file("plot.png");
  ASSERT_TRUE(write_line_plot_png(plot, path).is_ok());
  const PlotImage image = read_png(path);
  ASSERT_EQ(image.components, 3);
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    const std::array<std::uint8_t, 3> colour = plot_series_colour(i);
    for (std::size_t k = 0; k < plot.series[i].x.size(); ++k) {
      const Result<PlotPixel> p = plot_pixel(plot, plot.series[i].x[k], plot.series[i].y[k]);
      ASSERT_TRUE(p.is_ok()) << p.status().message();
      EXPECT_TRUE(plot_colour_near(image, p->column, p->row, colour))
          << plot.series[i].name << " point " << k << " at pixel (" << p->column << ", " << p->row
          << ")";
    }
  }
  // Distinct colours for the first seven series.
  for (std::size_t i = 0; i < 7; ++i) {
    for (std::size_t j = i + 1; j < 7; ++j) EXPECT_NE(plot_series_colour(i), plot_series_colour(j));
  }
}

// Pixels of exactly a series colour inside and outside the plot area.
struct PlotColourCount {
  std::size_t inside = 0, outside = 0;
};
PlotColourCount plot_count_series_colours(const LinePlot& plot) {
  PlotColourCount count;
  Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
  Result<PlotArea> area = plot_area(plot);
  if (!rgb.is_ok() || !area.is_ok()) {
    ADD_FAILURE() << rgb.status().message() << area.status().message();
    return count;
  }
  EXPECT_GT(area->left, 0);
  EXPECT_GT(area->top, 0);
  EXPECT_LT(area->right, plot.width);
  EXPECT_LT(area->bottom, plot.height);
  const std::size_t colours = std::min<std::size_t>(plot.series.size(), 7);
  for (int r = 0; r < plot.height; ++r) {
    for (int c = 0; c < plot.width; ++c) {
      const std::size_t i = (static_cast<std::size_t>(r) * plot.width + c) * 3;
      const std::array<std::uint8_t, 3> px{(*rgb)[i], (*rgb)[i + 1], (*rgb)[i + 2]};
      for (std::size_t s = 0; s < colours; ++s) {
        if (px != plot_series_colour(s)) continue;
        const bool in = c >= area->left && c < area->right && r >= area->top && r < area->bottom;
        (in ? count.inside : count.outside) += 1;
      }
    }
  }
  return count;
}

TEST(Plot, SeriesColoursStayInsideThePlotArea) {
  // Points far apart in value, so that lines run along the plot's edges; the legend holds
  // colours too, and must sit inside the frame.
  LinePlot plot = plot_convergence_sample();
  plot.series.push_back({"wide", {1, 1e9}, {1e-6, 10}});
  PlotColourCount count = plot_count_series_colours(plot);
  EXPECT_EQ(count.outside, 0u);
  EXPECT_GT(count.inside, 1000u);

  // More and longer names than the plot area holds (and non-ASCII ones): the legend is cut
  // at the frame rather than drawn over the axes.
  plot = plot_convergence_sample();
  plot.width = 300;
  plot.height = 240;
  for (int i = 0; i < 30; ++i) {
    plot.series.push_back({"method " + std::to_string(i) + " with a long name, 1 \xc2\xb5m",
                           {1e3 * (i + 1), 1e4 * (i + 1)},
                           {1e-3 * (i + 1), 1e-2}});
  }
  count = plot_count_series_colours(plot);
  EXPECT_EQ(count.outside, 0u);
  EXPECT_GT(count.inside, 100u);
}

TEST(Plot, ExtremeAndNearlyEqualValuesStillDraw) {
  const std::vector<std::pair<std::vector<double>, bool>> cases = {
      {{1, 1 + 1e-15}, true},           {{1e-300, 1e300}, true},   {{2e-300, 3e-300}, true},
      {{-1e300, 1e300}, false},         {{0, 1e-305}, false},      {{1e16, 1e16 + 2}, false},
      {{-5e-281, 5e-281}, false},       {{0.3, 0.3 + 1e-8}, true}, {{123456789, 987654321}, true},
      {{-123456.5, -123456.25}, false}, {{1e-12, 3e-12}, false},
  };
  for (const auto& [values, log] : cases) {
    LinePlot plot;
    plot.log_x = plot.log_y = log;
    plot.series = {{"s", values, values}};
    const Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
    ASSERT_TRUE(rgb.is_ok()) << values[0] << " " << values[1] << ": " << rgb.status().message();
    PlotImage image{plot.width, plot.height, 3, *rgb};
    for (double v : values) {
      const PlotPixel p = plot_pixel(plot, v, v).value();
      EXPECT_TRUE(plot_colour_near(image, p.column, p.row, plot_series_colour(0)))
          << values[0] << " " << values[1] << " at " << v;
    }
  }
}

TEST(Plot, PointsAreJoinedInOrderOfX) {
  // Given out of order: (1e3, 1), (1e5, 1), (1e4, 1e-2). Sorted by x they make a V; in the
  // given order they would make a horizontal line from 1e3 to 1e5 at y = 1.
  LinePlot plot;
  plot.series = {{"v", {1e3, 1e5, 1e4}, {1, 1, 1e-2}}};
  Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
  ASSERT_TRUE(rgb.is_ok());
  PlotImage image;
  image.width = plot.width;
  image.height = plot.height;
  image.rgb = *rgb;
  const auto colour = plot_series_colour(0);
  auto mid = [&](double x0, double y0, double x1, double y1) {
    const PlotPixel a = plot_pixel(plot, x0, y0).value(), b = plot_pixel(plot, x1, y1).value();
    return PlotPixel{(a.column + b.column) / 2, (a.row + b.row) / 2};
  };
  const PlotPixel down = mid(1e3, 1, 1e4, 1e-2), up = mid(1e4, 1e-2, 1e5, 1);
  const PlotPixel straight = mid(1e3, 1, 1e5, 1);
  EXPECT_TRUE(plot_colour_near(image, down.column, down.row, colour, 1));
  EXPECT_TRUE(plot_colour_near(image, up.column, up.row, colour, 1));
  EXPECT_FALSE(plot_colour_near(image, straight.column, straight.row, colour, 3));
}

TEST(Plot, LinearAxesTakeNegativeValuesAndSinglePoints) {
  LinePlot plot;
  plot.log_x = false;
  plot.log_y = false;
  plot.series = {{"line", {-3, 0, 2.5}, {-1e-3, 4e-3, 2e-3}}, {"one", {1}, {0}}};
  Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
  ASSERT_TRUE(rgb.is_ok()) << rgb.status().message();
  PlotImage image{plot.width, plot.height, 3, *rgb};
  for (std::size_t s = 0; s < plot.series.size(); ++s) {
    for (std::size_t k = 0; k < plot.series[s].x.size(); ++k) {
      const PlotPixel p = plot_pixel(plot, plot.series[s].x[k], plot.series[s].y[k]).value();
      EXPECT_TRUE(plot_colour_near(image, p.column, p.row, plot_series_colour(s)));
    }
  }
  // All values equal on both axes: still a range around them.
  plot.series = {{"", {5, 5}, {7, 7}}};
  EXPECT_TRUE(render_line_plot(plot).is_ok());
  plot.log_x = plot.log_y = true;
  EXPECT_TRUE(render_line_plot(plot).is_ok());
}

TEST(Plot, ValuesAtOrBelowZeroOnALogAxisAreRefusedAndNothingIsWritten) {
  testutil::TempDir dir;
  const std::string path = dir.file("plot.png");
  LinePlot plot = plot_convergence_sample();
  plot.series[1].y[2] = 0;
  Status st = write_line_plot_png(plot, path);
  EXPECT_EQ(st.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(st.message().find("logarithmic y axis"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("hex-shift"), std::string::npos) << st.message();
  plot = plot_convergence_sample();
  plot.series[0].x[0] = -1;
  EXPECT_EQ(write_line_plot_png(plot, path).code(), ErrorCode::kInvalidArgument);
  plot.log_x = false;  // the same value is fine on a linear axis
  EXPECT_TRUE(render_line_plot(plot).is_ok());
  EXPECT_FALSE(file_exists(path));
  EXPECT_TRUE(dir.listing().empty());
}

TEST(Plot, InvalidPlotsAreRefusedWithOneError) {
  auto code = [](const LinePlot& p) { return p.validate().code(); };
  LinePlot plot = plot_convergence_sample();
  EXPECT_EQ(code(plot), ErrorCode::kOk);
  plot.series.clear();
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  plot = plot_convergence_sample();
  plot.series[2].y.pop_back();
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  plot = plot_convergence_sample();
  plot.series[2].x.clear();
  plot.series[2].y.clear();
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  plot = plot_convergence_sample();
  plot.series[3].y[1] = std::nan("");
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  plot.log_y = false;
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);  // not finite on any axis
  plot = plot_convergence_sample();
  plot.width = 199;
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  plot.width = 900;
  plot.height = 9000;
  EXPECT_EQ(code(plot), ErrorCode::kInvalidArgument);
  // plot_pixel refuses what the axes cannot show.
  EXPECT_EQ(plot_pixel(plot_convergence_sample(), 0, 1).status().code(),
            ErrorCode::kInvalidArgument);
  // The smallest image still has room for its labels.
  plot = plot_convergence_sample();
  plot.width = plot.height = 200;
  EXPECT_TRUE(render_line_plot(plot).is_ok());
}

TEST(Plot, AnUnwritablePathIsAnIoErrorAndLeavesNoFile) {
  testutil::TempDir dir;
  const LinePlot plot = plot_convergence_sample();
  const std::string missing = dir.file("no/such/dir/plot.png");
  const Status st = write_line_plot_png(plot, missing);
  EXPECT_EQ(st.code(), ErrorCode::kIoError) << st.message();
  EXPECT_NE(st.message().find("no/such/dir/plot.png"), std::string::npos) << st.message();
  EXPECT_FALSE(file_exists(missing));
  EXPECT_TRUE(dir.listing().empty());
  // A directory where the file should go.
  const std::string sub = dir.file("sub");
  ASSERT_EQ(::mkdir(sub.c_str(), 0755), 0);
  const Status on_directory = write_line_plot_png(plot, sub);
  EXPECT_EQ(on_directory.code(), ErrorCode::kIoError);
  EXPECT_NE(on_directory.message().find("directory"), std::string::npos) << on_directory.message();
  // A read-only directory (root may write there anyway).
  if (::geteuid() != 0) {
    ASSERT_EQ(::chmod(sub.c_str(), 0555), 0);
    EXPECT_EQ(write_line_plot_png(plot, sub + "/plot.png").code(), ErrorCode::kIoError);
    EXPECT_FALSE(file_exists(sub + "/plot.png"));
    ::chmod(sub.c_str(), 0755);
  }
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"sub"});
}

}  // namespace
}  // namespace voxmesh::io
