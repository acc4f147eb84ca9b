// Line plots as PNG files, without a plotting library: what `voxmesh validate sphere --plot`
// draws (error against element count, one line per meshing method).
//
// Debian has no C++ plotting library, and VTK's charts need an OpenGL context a headless
// machine lacks, so the plot is rasterised here (anti-aliased lines and markers, a built-in
// 5x7 bitmap font for ASCII 32..126) into an RGB buffer that VTK's PNG writer stores.
//
// Layout (pixels, y downwards):
//
//   +--------------------------------------------------+
//   |                     title                        |
//   |      +-------------------------------+           |
//   | 10^0 |-  grid        +---------+     |           |
//   |   y  |               | legend  |     |           |
//   | label|               +---------+     |           |
//   |10^-2 |-      series: line + markers   |           |
//   |      +-------------------------------+           |
//   |        10^3      10^4      10^5                  |
//   |                    x label                       |
//   +--------------------------------------------------+
//
// The axis ranges cover every data point with a margin of 5 % of the span on each side
// (of the decades on a log axis). The legend sits in the corner of the plot area that
// hides the fewest data points.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"

namespace voxmesh::io {

// One line of the plot: the points (x[i], y[i]), joined in order of increasing x.
struct PlotSeries {
  // Legend text (ASCII; other bytes are drawn as '?'). An empty name leaves the series out
  // of the legend.
  std::string name;
  std::vector<double> x, y;  // same length >= 1, finite, magnitudes <= 1e300
};

struct LinePlot {
  // Texts drawn above the plot, below the x axis and (rotated) left of the y axis; each may
  // be empty. ASCII; other bytes are drawn as '?'.
  std::string title, x_label, y_label;
  // Logarithmic axes (base 10) need every value on that axis >= 1e-300.
  bool log_x = true, log_y = true;
  // At least one. Series i is drawn in plot_series_colour(i) with marker shape i % 7
  // (shapes change again after 7 colours, so 49 series stay distinct).
  std::vector<PlotSeries> series;
  int width = 900, height = 600;  // pixels, each in [200, 8192]

  // kInvalidArgument naming the first problem: image size, no series, a series without
  // points or with x and y of different lengths, a non-finite value or one beyond +-1e300,
  // a value <= 0 (or below 1e-300) on a log axis.
  Status validate() const;
};

// Writes `plot` as an 8-bit RGB PNG of width x height pixels: white background, axes with
// ticks and tick labels, grid lines, one colour and marker per series joined by lines
// (clipped to the plot area), a legend of the named series, the title and the axis labels.
// Ticks: on a log axis the decades (10^n; every 2nd, 5th, ... when they would crowd), or,
// when fewer than three decades fall in the range, 1-2-5 multiples in plain numbers
// (0.01 0.02 0.05 0.1); on a linear axis 1-2-5 steps. Labels that would overlap are thinned.
//
// Atomic (AtomicFile): no file appears under `path` unless the whole PNG was written.
// plot.validate()'s error or kInvalidArgument when the image is too small for its labels
// (nothing written), or kIoError when the file cannot be written.
Status write_line_plot_png(const LinePlot& plot, const std::string& path);

// The same image as write_line_plot_png writes, as rows from the top, each `width` RGB
// triples (size 3 * width * height). Errors as write_line_plot_png's (but no kIoError).
Result<std::vector<std::uint8_t>> render_line_plot(const LinePlot& plot);

// Where the data point (x, y) lands in the image of `plot`: column and row as continuous
// pixel coordinates from the top-left corner (the pixel column floor(column), row
// floor(row) contains it; pixel centres are at .5). The point may lie outside the plot
// area (then it is clipped when drawn). plot.validate()'s error when the plot is invalid;
// kInvalidArgument for a non-finite value or a value <= 0 on a log axis.
struct PlotPixel {
  double column = 0, row = 0;
};
Result<PlotPixel> plot_pixel(const LinePlot& plot, double x, double y);

// The plot area of `plot`'s image in pixels: columns [left, right), rows [top, bottom).
// Every line, marker and the legend lie inside it (clipped); the frame is drawn on the
// pixels just outside. plot.validate()'s error when the plot is invalid.
struct PlotArea {
  int left = 0, top = 0, right = 0, bottom = 0;
};
Result<PlotArea> plot_area(const LinePlot& plot);

// The RGB colour of series `index` (a colour-blind safe palette of 7, repeating).
std::array<std::uint8_t, 3> plot_series_colour(std::size_t index);

}  // namespace voxmesh::io
