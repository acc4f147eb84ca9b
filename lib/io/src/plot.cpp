// Line plots rasterised into an RGB buffer and written through vtkPNGWriter (see plot.h).
//
// Drawing model: continuous pixel coordinates, y downwards, pixel (c, r) covering
// [c, c + 1) x [r, r + 1) with its centre at (c + .5, r + .5). Lines and markers are
// anti-aliased by coverage: a line pixel's coverage is its centre's distance to the segment
// against the half width (a one-pixel ramp), a marker's the share of 4 x 4 sub-samples
// inside the shape. Each series is first drawn into a coverage mask (maximum over its
// segments, so joints are not painted twice) and then blended once, clipped to the plot
// area. Text is a 5 x 7 bitmap font (9 rows with descenders) scaled by whole pixels.
#include "voxmesh/io/plot.h"

#include <vtkCommand.h>
#include <vtkErrorCode.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "mesh_writers.h"  // OutputFile
#include "voxmesh/io/atomic_file.h"

namespace voxmesh::io {
namespace {

// ---------------------------------------------------------------------------------------
// Font: one string per glyph, ASCII 32..126, then the multiplication sign (kTimes). Nine
// rows of five columns ('#' = ink), rows separated by a space; rows 0..6 are the cap
// height (row 6 sits on the baseline), rows 7..8 take descenders.
constexpr int kGlyphColumns = 5;
constexpr int kGlyphRows = 9;
constexpr int kCapRows = 7;
constexpr int kAdvance = 6;   // columns per character, one of them spacing
constexpr char kTimes = 127;  // drawn as a small 'x' centred on the x-height

constexpr const char* kGlyphs[96] = {
    "..... ..... ..... ..... ..... ..... ..... ..... .....",  // ' '
    "..#.. ..#.. ..#.. ..#.. ..#.. ..... ..#.. ..... .....",  // '!'
    ".#.#. .#.#. .#.#. ..... ..... ..... ..... ..... .....",  // '"'
    ".#.#. .#.#. ##### .#.#. ##### .#.#. .#.#. ..... .....",  // '#'
    "..#.. .#### #.#.. .###. ..#.# ####. ..#.. ..... .....",  // '$'
    "##... ##..# ...#. ..#.. .#... #..## ...## ..... .....",  // '%'
    ".##.. #..#. #.#.. .#... #.#.# #..#. .##.# ..... .....",  // '&'
    "..#.. ..#.. .#... ..... ..... ..... ..... ..... .....",  // '\''
    "...#. ..#.. .#... .#... .#... ..#.. ...#. ..... .....",  // '('
    ".#... ..#.. ...#. ...#. ...#. ..#.. .#... ..... .....",  // ')'
    "..... ..#.. #.#.# .###. #.#.# ..#.. ..... ..... .....",  // '*'
    "..... ..#.. ..#.. ##### ..#.. ..#.. ..... ..... .....",  // '+'
    "..... ..... ..... ..... ..... .##.. .##.. ..#.. .#...",  // ','
    "..... ..... ..... ##### ..... ..... ..... ..... .....",  // '-'
    "..... ..... ..... ..... ..... .##.. .##.. ..... .....",  // '.'
    "..... ....# ...#. ..#.. .#... #.... ..... ..... .....",  // '/'
    ".###. #...# #..## #.#.# ##..# #...# .###. ..... .....",  // '0'
    "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###. ..... .....",  // '1'
    ".###. #...# ....# ...#. ..#.. .#... ##### ..... .....",  // '2'
    "##### ...#. ..#.. ...#. ....# #...# .###. ..... .....",  // '3'
    "...#. ..##. .#.#. #..#. ##### ...#. ...#. ..... .....",  // '4'
    "##### #.... ####. ....# ....# #...# .###. ..... .....",  // '5'
    "..##. .#... #.... ####. #...# #...# .###. ..... .....",  // '6'
    "##### ....# ...#. ..#.. .#... .#... .#... ..... .....",  // '7'
    ".###. #...# #...# .###. #...# #...# .###. ..... .....",  // '8'
    ".###. #...# #...# .#### ....# ...#. .##.. ..... .....",  // '9'
    "..... .##.. .##.. ..... .##.. .##.. ..... ..... .....",  // ':'
    "..... .##.. .##.. ..... .##.. .##.. ..#.. .#... .....",  // ';'
    "...#. ..#.. .#... #.... .#... ..#.. ...#. ..... .....",  // '<'
    "..... ..... ##### ..... ##### ..... ..... ..... .....",  // '='
    ".#... ..#.. ...#. ....# ...#. ..#.. .#... ..... .....",  // '>'
    ".###. #...# ....# ...#. ..#.. ..... ..#.. ..... .....",  // '?'
    ".###. #...# ....# .##.# #.#.# #.#.# .###. ..... .....",  // '@'
    ".###. #...# #...# ##### #...# #...# #...# ..... .....",  // 'A'
    "####. #...# #...# ####. #...# #...# ####. ..... .....",  // 'B'
    ".###. #...# #.... #.... #.... #...# .###. ..... .....",  // 'C'
    "###.. #..#. #...# #...# #...# #..#. ###.. ..... .....",  // 'D'
    "##### #.... #.... ####. #.... #.... ##### ..... .....",  // 'E'
    "##### #.... #.... ####. #.... #.... #.... ..... .....",  // 'F'
    ".###. #...# #.... #.### #...# #...# .#### ..... .....",  // 'G'
    "#...# #...# #...# ##### #...# #...# #...# ..... .....",  // 'H'
    ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###. ..... .....",  // 'I'
    "..### ...#. ...#. ...#. ...#. #..#. .##.. ..... .....",  // 'J'
    "#...# #..#. #.#.. ##... #.#.. #..#. #...# ..... .....",  // 'K'
    "#.... #.... #.... #.... #.... #.... ##### ..... .....",  // 'L'
    "#...# ##.## #.#.# #.#.# #...# #...# #...# ..... .....",  // 'M'
    "#...# #...# ##..# #.#.# #..## #...# #...# ..... .....",  // 'N'
    ".###. #...# #...# #...# #...# #...# .###. ..... .....",  // 'O'
    "####. #...# #...# ####. #.... #.... #.... ..... .....",  // 'P'
    ".###. #...# #...# #...# #.#.# #..#. .##.# ..... .....",  // 'Q'
    "####. #...# #...# ####. #.#.. #..#. #...# ..... .....",  // 'R'
    ".#### #.... #.... .###. ....# ....# ####. ..... .....",  // 'S'
    "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..... .....",  // 'T'
    "#...# #...# #...# #...# #...# #...# .###. ..... .....",  // 'U'
    "#...# #...# #...# #...# #...# .#.#. ..#.. ..... .....",  // 'V'
    "#...# #...# #...# #.#.# #.#.# #.#.# .#.#. ..... .....",  // 'W'
    "#...# #...# .#.#. ..#.. .#.#. #...# #...# ..... .....",  // 'X'
    "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#.. ..... .....",  // 'Y'
    "##### ....# ...#. ..#.. .#... #.... ##### ..... .....",  // 'Z'
    ".###. .#... .#... .#... .#... .#... .###. ..... .....",  // '['
    "..... #.... .#... ..#.. ...#. ....# ..... ..... .....",  // '\\'
    ".###. ...#. ...#. ...#. ...#. ...#. .###. ..... .....",  // ']'
    "..#.. .#.#. #...# ..... ..... ..... ..... ..... .....",  // '^'
    "..... ..... ..... ..... ..... ..... ..... ##### .....",  // '_'
    ".#... ..#.. ...#. ..... ..... ..... ..... ..... .....",  // '`'
    "..... ..... .###. ....# .#### #...# .#### ..... .....",  // 'a'
    "#.... #.... #.##. ##..# #...# #...# ####. ..... .....",  // 'b'
    "..... ..... .###. #.... #.... #...# .###. ..... .....",  // 'c'
    "....# ....# .##.# #..## #...# #...# .#### ..... .....",  // 'd'
    "..... ..... .###. #...# ##### #.... .###. ..... .....",  // 'e'
    "..##. .#..# .#... ###.. .#... .#... .#... ..... .....",  // 'f'
    "..... ..... .#### #...# #...# #...# .#### ....# .###.",  // 'g'
    "#.... #.... #.##. ##..# #...# #...# #...# ..... .....",  // 'h'
    "..#.. ..... .##.. ..#.. ..#.. ..#.. .###. ..... .....",  // 'i'
    "...#. ..... ..##. ...#. ...#. ...#. ...#. #..#. .##..",  // 'j'
    "#.... #.... #..#. #.#.. ##... #.#.. #..#. ..... .....",  // 'k'
    ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. ...## ..... .....",  // 'l'
    "..... ..... ##.#. #.#.# #.#.# #.#.# #.#.# ..... .....",  // 'm'
    "..... ..... #.##. ##..# #...# #...# #...# ..... .....",  // 'n'
    "..... ..... .###. #...# #...# #...# .###. ..... .....",  // 'o'
    "..... ..... ####. #...# #...# #...# ####. #.... #....",  // 'p'
    "..... ..... .#### #...# #...# #...# .#### ....# ....#",  // 'q'
    "..... ..... #.##. ##..# #.... #.... #.... ..... .....",  // 'r'
    "..... ..... .###. #.... .###. ....# ####. ..... .....",  // 's'
    ".#... .#... ###.. .#... .#... .#..# ..##. ..... .....",  // 't'
    "..... ..... #...# #...# #...# #..## .##.# ..... .....",  // 'u'
    "..... ..... #...# #...# #...# .#.#. ..#.. ..... .....",  // 'v'
    "..... ..... #...# #...# #.#.# #.#.# .#.#. ..... .....",  // 'w'
    "..... ..... #...# .#.#. ..#.. .#.#. #...# ..... .....",  // 'x'
    "..... ..... #...# #...# #...# #...# .#### ....# .###.",  // 'y'
    "..... ..... ##### ...#. ..#.. .#... ##### ..... .....",  // 'z'
    "...#. ..#.. ..#.. .#... ..#.. ..#.. ...#. ..... .....",  // '{'
    "..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#.. ..#.. .....",  // '|'
    ".#... ..#.. ..#.. ...#. ..#.. ..#.. .#... ..... .....",  // '}'
    "..... ..... .#... #.#.# ...#. ..... ..... ..... .....",  // '~'
    "..... ..... ..... .#.#. ..#.. .#.#. ..... ..... .....",  // kTimes
};

// Every glyph: 9 rows of 5 '#' or '.', separated by single spaces.
constexpr bool glyph_table_well_formed() {
  for (const char* art : kGlyphs) {
    for (int i = 0; i < kGlyphRows * (kGlyphColumns + 1) - 1; ++i) {
      const bool separator = i % (kGlyphColumns + 1) == kGlyphColumns;
      if (separator ? art[i] != ' ' : (art[i] != '#' && art[i] != '.')) return false;
    }
    if (art[kGlyphRows * (kGlyphColumns + 1) - 1] != '\0') return false;
  }
  return true;
}
static_assert(glyph_table_well_formed(), "a glyph of the plot font is malformed");

const char* glyph_art(char c) {
  const auto code = static_cast<unsigned char>(c);
  if (code >= 32 && code <= 127) return kGlyphs[code - 32];
  return kGlyphs['?' - 32];
}

bool utf8_continuation(char c) { return (static_cast<unsigned char>(c) & 0xC0) == 0x80; }

bool glyph_ink(const char* art, int row, int column) {
  return art[row * (kGlyphColumns + 1) + column] == '#';
}

// ---------------------------------------------------------------------------------------
// Text: runs of plain and superscript characters (exponents of 10^n labels).
struct TextRun {
  std::string text;
  bool superscript = false;
};
using RichText = std::vector<TextRun>;

RichText plain(std::string text) { return {TextRun{std::move(text), false}}; }

// Superscripts are drawn at about 2/3 of the size, their baseline at 3/7 of the cap height.
int superscript_scale(int scale) { return std::max(1, (2 * scale) / 3); }

// Extent of a text in its own frame: u along the text from 0 to width, v downwards from
// the top of the plain capitals (v = 0) to `bottom`; superscripts may reach above (top < 0).
struct TextBox {
  int width = 0, top = 0, bottom = 0;
  int height() const { return bottom - top; }
};

TextBox measure(const RichText& text, int scale) {
  TextBox box;
  box.bottom = 0;
  int advance = 0, last_gap = 0;
  for (const TextRun& run : text) {
    const int s = run.superscript ? superscript_scale(scale) : scale;
    const int v0 = run.superscript ? 3 * scale - kCapRows * s : 0;
    for (char c : run.text) {
      if (utf8_continuation(c)) continue;  // one '?' per non-ASCII character
      const char* art = glyph_art(c);
      for (int r = 0; r < kGlyphRows; ++r) {
        for (int col = 0; col < kGlyphColumns; ++col) {
          if (!glyph_ink(art, r, col)) continue;
          box.top = std::min(box.top, v0 + r * s);
          box.bottom = std::max(box.bottom, v0 + (r + 1) * s);
        }
      }
      advance += kAdvance * s;
      last_gap = s;
    }
  }
  box.width = std::max(0, advance - last_gap);
  // Blank texts (spaces only) still occupy a line.
  if (box.bottom == 0) box.bottom = kCapRows * scale;
  return box;
}

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kInk{0, 0, 0};
constexpr Rgb kMajorGrid{215, 215, 215};
constexpr Rgb kMinorGrid{238, 238, 238};
constexpr Rgb kLegendFrame{150, 150, 150};

// Okabe & Ito (2008), "Color Universal Design": distinguishable with every common form of
// colour blindness; their yellow is left out (too pale on white).
constexpr Rgb kPalette[7] = {{0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                             {230, 159, 0}, {86, 180, 233}, {70, 70, 70}};

// Pixel rectangle [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

class Canvas {
 public:
  Canvas(int width, int height)
      : width_(width), height_(height), rgb_(static_cast<std::size_t>(width) * height * 3, 255) {}
  int width() const { return width_; }
  int height() const { return height_; }
  PixelRect bounds() const { return {0, 0, width_, height_}; }

  // Mixes `colour` into pixel (x, y) with weight alpha in [0, 1]; outside `clip` (and the
  // image) nothing happens.
  void blend(int x, int y, Rgb colour, double alpha, const PixelRect& clip) {
    if (!clip.contains(x, y) || x < 0 || y < 0 || x >= width_ || y >= height_) return;
    if (alpha <= 0) return;
    alpha = std::min(alpha, 1.0);
    std::uint8_t* p = &rgb_[(static_cast<std::size_t>(y) * width_ + x) * 3];
    const std::uint8_t c[3] = {colour.r, colour.g, colour.b};
    for (int k = 0; k < 3; ++k) {
      p[k] = static_cast<std::uint8_t>(std::lround(p[k] + (c[k] - p[k]) * alpha));
    }
  }
  std::vector<std::uint8_t> take() && { return std::move(rgb_); }

 private:
  int width_, height_;
  std::vector<std::uint8_t> rgb_;
};

// How a text is laid on the image: horizontal, or turned 90 degrees counter-clockwise
// (read from bottom to top, for the y label).
enum class TextDirection { kHorizontal, kUpwards };

// Draws `text` with the top-left corner of its plain capitals' box (u = 0, v = 0) at image
// pixel (x, y) for horizontal text; for upward text u runs up from row y and v to the right
// from column x.
void draw_text(Canvas& canvas, const RichText& text, int scale, int x, int y,
               TextDirection direction, Rgb colour, const PixelRect& clip) {
  int u_start = 0;
  for (const TextRun& run : text) {
    const int s = run.superscript ? superscript_scale(scale) : scale;
    const int v0 = run.superscript ? 3 * scale - kCapRows * s : 0;
    for (char c : run.text) {
      if (utf8_continuation(c)) continue;  // one '?' per non-ASCII character
      const char* art = glyph_art(c);
      for (int r = 0; r < kGlyphRows; ++r) {
        for (int col = 0; col < kGlyphColumns; ++col) {
          if (!glyph_ink(art, r, col)) continue;
          for (int dv = 0; dv < s; ++dv) {
            for (int du = 0; du < s; ++du) {
              const int u = u_start + col * s + du;
              const int v = v0 + r * s + dv;
              if (direction == TextDirection::kHorizontal) {
                canvas.blend(x + u, y + v, colour, 1.0, clip);
              } else {
                canvas.blend(x + v, y - 1 - u, colour, 1.0, clip);
              }
            }
          }
        }
      }
      u_start += kAdvance * s;
    }
  }
}

enum class Align { kStart, kCentre, kEnd };

// Horizontal text placed by its box: `ax` at the box's start/centre/end, `ay` likewise for
// top/middle/bottom.
void place_text(Canvas& canvas, const RichText& text, int scale, double ax, Align hx, double ay,
                Align hy, const PixelRect& clip) {
  const TextBox box = measure(text, scale);
  const double fx = hx == Align::kStart ? 0.0 : hx == Align::kCentre ? 0.5 : 1.0;
  const double fy = hy == Align::kStart ? 0.0 : hy == Align::kCentre ? 0.5 : 1.0;
  const int x = static_cast<int>(std::lround(ax - fx * box.width));
  const int y = static_cast<int>(std::lround(ay - fy * box.height())) - box.top;
  draw_text(canvas, text, scale, x, y, TextDirection::kHorizontal, kInk, clip);
}

// ---------------------------------------------------------------------------------------
// Coverage masks: the maximum coverage per pixel over the shapes of one series.
class Mask {
 public:
  Mask(int width, int height)
      : width_(width), coverage_(static_cast<std::size_t>(width) * height, 0.0f) {}
  void cover(int x, int y, double a, const PixelRect& clip) {
    if (!clip.contains(x, y) || a <= 0) return;
    float& c = coverage_[static_cast<std::size_t>(y) * width_ + x];
    c = std::max(c, static_cast<float>(std::min(a, 1.0)));
  }
  void paint(Canvas& canvas, Rgb colour, const PixelRect& clip) const {
    for (int y = clip.y0; y < clip.y1; ++y)
      for (int x = clip.x0; x < clip.x1; ++x) {
        const float c = coverage_[static_cast<std::size_t>(y) * width_ + x];
        if (c > 0) canvas.blend(x, y, colour, c, clip);
      }
  }

 private:
  int width_;
  std::vector<float> coverage_;
};

struct Point {
  double x = 0, y = 0;
};

double distance_to_segment(Point p, Point a, Point b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double length2 = dx * dx + dy * dy;
  double t = length2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / length2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

// Cuts segment ab to the rectangle [x0, x1] x [y0, y1] (Liang & Barsky 1984, parametric
// form); false when nothing is left. Done before rasterising so that a segment to a point
// far outside the plot area does not scan a huge bounding box.
bool clip_segment(Point& a, Point& b, double x0, double y0, double x1, double y1) {
  double t0 = 0, t1 = 1;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const Point a0 = a;
  a = {a0.x + t0 * dx, a0.y + t0 * dy};
  b = {a0.x + t1 * dx, a0.y + t1 * dy};
  return true;
}

void cover_segment(Mask& mask, Point a, Point b, double width, const PixelRect& clip) {
  const double reach = width / 2 + 1;
  if (!clip_segment(a, b, clip.x0 - reach, clip.y0 - reach, clip.x1 + reach, clip.y1 + reach)) {
    return;
  }
  const int x_min = static_cast<int>(std::floor(std::min(a.x, b.x) - reach));
  const int x_max = static_cast<int>(std::ceil(std::max(a.x, b.x) + reach));
  const int y_min = static_cast<int>(std::floor(std::min(a.y, b.y) - reach));
  const int y_max = static_cast<int>(std::ceil(std::max(a.y, b.y) + reach));
  for (int y = std::max(y_min, clip.y0); y <= std::min(y_max, clip.y1 - 1); ++y) {
    for (int x = std::max(x_min, clip.x0); x <= std::min(x_max, clip.x1 - 1); ++x) {
      const double d = distance_to_segment({x + 0.5, y + 0.5}, a, b);
      mask.cover(x, y, width / 2 + 0.5 - d, clip);
    }
  }
}

constexpr int kMarkerShapes = 7;

// Whether offset (dx, dy) from the centre lies in marker `shape` of radius r.
bool inside_marker(int shape, double dx, double dy, double r) {
  switch (shape) {
    case 0:  // disc
      return dx * dx + dy * dy <= r * r;
    case 1:  // square (of the disc's area)
      return std::abs(dx) <= 0.89 * r && std::abs(dy) <= 0.89 * r;
    case 2:    // triangle pointing up, centroid at the centre
    case 4: {  // triangle pointing down
      const double y = shape == 2 ? dy : -dy;
      const double apex = -1.3 * r, base = 0.65 * r, half_base = 1.13 * r;
      return y <= base && y >= apex && std::abs(dx) <= half_base * (y - apex) / (base - apex);
    }
    case 3:  // diamond
      return std::abs(dx) + std::abs(dy) <= 1.25 * r;
    case 5:  // plus
      return (std::abs(dx) <= 0.38 * r && std::abs(dy) <= 1.15 * r) ||
             (std::abs(dy) <= 0.38 * r && std::abs(dx) <= 1.15 * r);
    default: {  // cross: the plus turned by 45 degrees
      const double h = std::sqrt(0.5), u = (dx + dy) * h, v = (dx - dy) * h;
      return (std::abs(u) <= 0.38 * r && std::abs(v) <= 1.15 * r) ||
             (std::abs(v) <= 0.38 * r && std::abs(u) <= 1.15 * r);
    }
  }
}

void cover_marker(Mask& mask, int shape, Point c, double r, const PixelRect& clip) {
  constexpr int kSub = 4;
  const double reach = 1.35 * r + 1;
  for (int y = static_cast<int>(std::floor(c.y - reach)); y <= c.y + reach; ++y) {
    for (int x = static_cast<int>(std::floor(c.x - reach)); x <= c.x + reach; ++x) {
      int inside = 0;
      for (int j = 0; j < kSub; ++j)
        for (int i = 0; i < kSub; ++i) {
          inside += inside_marker(shape, x + (i + 0.5) / kSub - c.x, y + (j + 0.5) / kSub - c.y, r);
        }
      mask.cover(x, y, static_cast<double>(inside) / (kSub * kSub), clip);
    }
  }
}

// Marker shape of series i: the shape cycle shifts by one after each round of colours, so
// colour and shape together stay distinct for 7 x 7 series.
int marker_shape(std::size_t i) { return static_cast<int>((i + i / 7) % kMarkerShapes); }

// ---------------------------------------------------------------------------------------
// Axes and ticks.

// Value -> axis coordinate: log10 on a log axis. [lo, hi] is the visible range.
struct AxisScale {
  bool log = false;
  double lo = 0, hi = 1;
  double coordinate(double v) const { return log ? std::log10(v) : v; }
};

struct Tick {
  double at = 0;  // axis coordinate
  RichText label;
};
struct TickSet {
  std::vector<Tick> labelled;
  std::vector<double> minor;  // axis coordinates of unlabelled ticks and grid lines
};

std::string format_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s == "-0" || s.rfind("-0.", 0) == 0) {
    // "-0.00" after rounding a tiny negative value: drop the sign.
    if (std::strtod(s.c_str(), nullptr) == 0) s.erase(0, 1);
  }
  return s;
}

RichText decade_label(int exponent) { return {{"10", false}, {std::to_string(exponent), true}}; }

// m x 10^e with m in [1, 10), for values too large or too small for fixed notation.
RichText scientific_label(double v, int significant) {
  int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  double m = v / std::pow(10.0, e);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", significant, m);
  if (std::abs(std::strtod(buf, nullptr)) >= 10) {  // 9.99.. rounded up to 10
    ++e;
    std::snprintf(buf, sizeof buf, "%.*g", significant, v / std::pow(10.0, e));
  }
  const std::string mantissa = buf;
  if (mantissa == "1") return decade_label(e);
  if (mantissa == "-1") return {{"-10", false}, {std::to_string(e), true}};
  return {{mantissa + kTimes + "10", false}, {std::to_string(e), true}};
}

// A tick value on a grid of `step` (a power of ten times 1, 2 or 5).
RichText number_label(double v, double step) {
  if (v == 0) return plain("0");
  const double a = std::abs(v);
  const int step_exponent = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const int e = static_cast<int>(std::floor(std::log10(a)));
  const int digits = e - step_exponent + 1;  // significant digits that tell ticks apart
  // Fixed notation for moderate magnitudes, and for large ones whose ticks differ only in
  // many digits (-123456.25, -123456.3: fixed reads better than -1.2345625 x 10^5).
  const bool fixed = (a >= 1e-3 && a < 1e5) || (a < 1e15 && digits > 4 && step_exponent >= -6);
  if (fixed) return plain(format_fixed(v, std::max(0, -step_exponent)));
  return scientific_label(v, std::clamp(digits, 1, 15));
}

// 1, 2 or 5 times a power of ten, near span / target.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double n = raw / magnitude;
  const double unit = n <= 1 ? 1 : n <= 2 ? 2 : n <= 5 ? 5 : 10;
  return unit * magnitude;
}

// Ticks at multiples of a 1-2-5 step over [from, to] (values); positions through `scale`.
TickSet linear_ticks(const AxisScale& scale, double from, double to, int target) {
  TickSet set;
  const double step = nice_step(to - from, target);
  const double first = std::ceil(from / step - 1e-9);
  // The axis range is at least 1e-9 of its magnitude wide, so k stays far below 2^53 and
  // there are about `target` ticks; the bound is a guard only.
  for (double k = first; k < first + 100; k += 1) {
    const double v = k * step;
    if (v > to + 1e-9 * step) break;
    if (scale.log && v <= 0) continue;
    set.labelled.push_back({scale.coordinate(v), number_label(v, step)});
  }
  return set;
}

// Candidate tick sets for an axis, from the densest to the sparsest; the layout takes the
// first whose labels fit. Log axes label decades (every one, then every 2nd, 3rd, 5th,
// ...); below two decades in range they label 1-2-5 multiples (or 1..9) instead, and
// within a factor too small for any of those, linear ticks of the values.
std::vector<TickSet> tick_candidates(const AxisScale& axis) {
  std::vector<TickSet> out;
  if (!axis.log) {
    for (int target : {8, 6, 5, 4, 3, 2})
      out.push_back(linear_ticks(axis, axis.lo, axis.hi, target));
    return out;
  }
  const int first_decade = static_cast<int>(std::ceil(axis.lo - 1e-12));
  const int last_decade = static_cast<int>(std::floor(axis.hi + 1e-12));
  const int decades = last_decade - first_decade + 1;
  auto in_range = [&](double at) { return at >= axis.lo - 1e-12 && at <= axis.hi + 1e-12; };
  if (decades < 3) {
    // Multiples m x 10^k labelled for m in `label`, the other m in 2..9 as minor ticks.
    auto multiples = [&](std::vector<int> label) {
      TickSet set;
      for (int k = first_decade - 1; k <= last_decade; ++k) {
        for (int m = 1; m <= 9; ++m) {
          const double at = std::log10(m) + k;
          if (!in_range(at)) continue;
          if (std::find(label.begin(), label.end(), m) != label.end()) {
            const double v = m * std::pow(10.0, k);
            // Decades as 10^k only where the other labels need scientific notation too.
            const bool fixed = v >= 1e-3 && v < 1e5;
            set.labelled.push_back(
                {at, m == 1 && !fixed ? decade_label(k) : number_label(v, std::pow(10.0, k))});
          } else {
            set.minor.push_back(at);
          }
        }
      }
      return set;
    };
    for (const std::vector<int>& label : {std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9}, {1, 2, 5}}) {
      TickSet set = multiples(label);
      if (set.labelled.size() >= 2) out.push_back(std::move(set));
    }
    if (out.empty()) {
      const double from = std::pow(10.0, axis.lo), to = std::pow(10.0, axis.hi);
      for (int target : {6, 4, 3, 2}) out.push_back(linear_ticks(axis, from, to, target));
    }
    return out;
  }
  for (int stride : {1, 2, 3, 5, 10, 20, 50, 100}) {
    TickSet set;
    for (int k = first_decade; k <= last_decade; ++k) {
      // Every `stride`-th decade from a multiple of the stride, so 10^0 stays labelled.
      if (((k % stride) + stride) % stride == 0) {
        set.labelled.push_back({static_cast<double>(k), decade_label(k)});
      } else if (k % std::max(1, stride / 5) == 0) {  // minor decades >= 1/5 stride apart
        set.minor.push_back(k);
      }
      // 2..9 between decades while they are at least ~6 pixels apart at 8 decades.
      if (stride == 1 && axis.hi - axis.lo <= 8) {
        for (int m = 2; m <= 9; ++m) {
          if (in_range(std::log10(m) + k)) set.minor.push_back(std::log10(m) + k);
        }
        if (k == first_decade) {
          for (int m = 2; m <= 9; ++m) {
            if (in_range(std::log10(m) + k - 1)) set.minor.push_back(std::log10(m) + k - 1);
          }
        }
      }
    }
    const std::size_t labels = set.labelled.size();
    if (labels >= 1) out.push_back(std::move(set));
    if (labels <= 2) break;
  }
  return out;
}

// The visible range of one axis over every series: the data's range plus 5 % of its span on
// each side (in axis coordinates); a single value gets a range around it.
Status axis_range(const LinePlot& plot, bool x_axis, AxisScale& axis) {
  axis.log = x_axis ? plot.log_x : plot.log_y;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const PlotSeries& s : plot.series) {
    for (double v : x_axis ? s.x : s.y) {
      const double c = axis.coordinate(v);
      lo = std::min(lo, c);
      hi = std::max(hi, c);
    }
  }
  // validate() bounds magnitudes by 1e300, so spans are finite. Values equal to about 9
  // digits are drawn as one value (ticks need distinct numbers; on a log axis 1e-9 decades
  // is a relative difference of 2.3e-9); on a linear axis a range at least 1e-280 wide
  // keeps every tick step a normal double.
  const double span = hi - lo;
  const double tiny =
      axis.log ? 1e-9 : std::max(1e-9 * std::max(std::abs(lo), std::abs(hi)), 1e-280);
  if (!std::isfinite(span)) {
    return Status::error(ErrorCode::kInternal, "plot: an axis range is not finite");
  }
  if (span < tiny) {
    const double centre = (lo + hi) / 2;
    const double half = axis.log ? 0.5 : std::max(std::abs(centre) * 0.1, 1e-280);
    lo = centre - half;
    hi = centre + half;
  } else {
    lo -= 0.05 * span;
    hi += 0.05 * span;
  }
  axis.lo = lo;
  axis.hi = hi;
  return Status::ok();
}

// ---------------------------------------------------------------------------------------
// Layout: sizes in pixels, all proportional to the text scale.
struct Layout {
  int scale = 1;        // font pixels per glyph pixel
  int title_scale = 1;  // the title's
  int pad = 0;          // space around blocks
  int tick_length = 0;
  int label_gap = 0;  // between a tick and its label
  PixelRect area;     // the plot area; the frame is drawn just outside it
  AxisScale x, y;
  TickSet x_ticks, y_ticks;
  double line_width = 1;
  double marker_radius = 1;

  double column(double x_value) const {
    return area.x0 + (x.coordinate(x_value) - x.lo) / (x.hi - x.lo) * (area.x1 - area.x0);
  }
  double row(double y_value) const {
    return area.y1 - (y.coordinate(y_value) - y.lo) / (y.hi - y.lo) * (area.y1 - area.y0);
  }
  double column_at(double coordinate) const {
    return area.x0 + (coordinate - x.lo) / (x.hi - x.lo) * (area.x1 - area.x0);
  }
  double row_at(double coordinate) const {
    return area.y1 - (coordinate - y.lo) / (y.hi - y.lo) * (area.y1 - area.y0);
  }
};

// Whether the x tick labels of `set`, centred under their ticks, keep a gap of one and a
// half characters between neighbours and stay inside the image.
bool x_labels_fit(const TickSet& set, const Layout& layout, int image_width) {
  double previous_end = -std::numeric_limits<double>::infinity();
  const double gap = 1.5 * kAdvance * layout.scale;
  for (const Tick& t : set.labelled) {
    const double w = measure(t.label, layout.scale).width;
    const double c = layout.column_at(t.at);
    if (c - w / 2 < 0 || c + w / 2 > image_width) return false;
    if (c - w / 2 < previous_end + gap) return false;
    previous_end = c + w / 2;
  }
  return true;
}

// The same for y tick labels stacked beside their ticks: a gap of half a line.
bool y_labels_fit(const TickSet& set, const Layout& layout) {
  double previous_top = std::numeric_limits<double>::infinity();
  const double gap = 0.5 * kCapRows * layout.scale;
  for (const Tick& t : set.labelled) {  // increasing values: rising on the image
    const double h = measure(t.label, layout.scale).height();
    const double r = layout.row_at(t.at);
    if (r + h / 2 > previous_top - gap) return false;
    previous_top = r - h / 2;
  }
  return true;
}

const TickSet& first_fitting(const std::vector<TickSet>& candidates,
                             const std::function<bool(const TickSet&)>& fits) {
  for (const TickSet& set : candidates) {
    if (fits(set)) return set;
  }
  return candidates.back();
}

int widest_label(const std::vector<TickSet>& candidates, int scale) {
  int w = 0;
  for (const TickSet& set : candidates)
    for (const Tick& t : set.labelled) w = std::max(w, measure(t.label, scale).width);
  return w;
}

int tallest_label(const std::vector<TickSet>& candidates, int scale) {
  int h = 0;
  for (const TickSet& set : candidates)
    for (const Tick& t : set.labelled) h = std::max(h, measure(t.label, scale).height());
  return h;
}

Result<Layout> make_layout(const LinePlot& plot) {
  Layout L;
  // 2 at the default 900 x 600: 10 x 14 pixel capitals.
  L.scale =
      std::clamp(static_cast<int>(std::lround(std::min(plot.width, plot.height) / 300.0)), 1, 8);
  L.pad = 5 * L.scale;
  L.title_scale = L.scale + 1;
  if (measure(plain(plot.title), L.title_scale).width > plot.width - 2 * L.pad) {
    L.title_scale = L.scale;
  }
  L.tick_length = 3 * L.scale;
  L.label_gap = 2 * L.scale;
  L.line_width = 1.25 * L.scale;
  L.marker_radius = 2.0 * L.scale + 1;
  VOXMESH_RETURN_IF_ERROR(axis_range(plot, true, L.x));
  VOXMESH_RETURN_IF_ERROR(axis_range(plot, false, L.y));
  const std::vector<TickSet> x_candidates = tick_candidates(L.x);
  const std::vector<TickSet> y_candidates = tick_candidates(L.y);
  if (x_candidates.empty() || y_candidates.empty()) {
    return Status::error(ErrorCode::kInternal, "plot: no ticks for an axis range");
  }

  // Vertical margins first (they do not depend on which ticks are labelled), then the y
  // ticks for that height, the left margin for their labels, and the x ticks last.
  const int title_h = plot.title.empty() ? 0 : measure(plain(plot.title), L.title_scale).height();
  const int x_label_h = plot.x_label.empty() ? 0 : measure(plain(plot.x_label), L.scale).height();
  const int y_label_h = plot.y_label.empty() ? 0 : measure(plain(plot.y_label), L.scale).height();
  const int y_tick_h = tallest_label(y_candidates, L.scale);
  const int top = L.pad + std::max(title_h > 0 ? title_h + L.pad : 0, y_tick_h / 2);
  const int bottom = L.tick_length + L.label_gap + tallest_label(x_candidates, L.scale) +
                     (x_label_h > 0 ? L.pad + x_label_h : 0) + L.pad;
  L.area.y0 = top;
  L.area.y1 = plot.height - bottom;
  L.area.x0 = 0;
  L.area.x1 = plot.width;  // provisional, for row_at only
  const int min_side = 40;
  if (L.area.y1 - L.area.y0 < min_side) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "plot: " + std::to_string(plot.height) +
                             " pixels are too few in height for the title, labels and plot");
  }
  L.y_ticks = first_fitting(y_candidates, [&](const TickSet& s) { return y_labels_fit(s, L); });
  int y_tick_w = 0;
  for (const Tick& t : L.y_ticks.labelled) {
    y_tick_w = std::max(y_tick_w, measure(t.label, L.scale).width);
  }
  L.area.x0 =
      L.pad + (y_label_h > 0 ? y_label_h + L.pad : 0) + y_tick_w + L.label_gap + L.tick_length;
  // Room on the right for half of a last x label centred at the right edge.
  L.area.x1 = plot.width - std::max(L.pad, widest_label(x_candidates, L.scale) / 2 + 1);
  if (L.area.x1 - L.area.x0 < min_side) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "plot: " + std::to_string(plot.width) +
                             " pixels are too few in width for the labels and plot");
  }
  L.x_ticks =
      first_fitting(x_candidates, [&](const TickSet& s) { return x_labels_fit(s, L, plot.width); });
  return L;
}

// ---------------------------------------------------------------------------------------
// Drawing.

// Points of a series in pixels, sorted by x (stable, so equal x keep their order).
std::vector<Point> series_pixels(const PlotSeries& s, const Layout& L) {
  std::vector<std::size_t> order(s.x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return s.x[a] < s.x[b]; });
  std::vector<Point> out;
  out.reserve(order.size());
  for (std::size_t i : order) out.push_back({L.column(s.x[i]), L.row(s.y[i])});
  return out;
}

struct LegendBox {
  PixelRect box;
  int row_height = 0, sample_length = 0, inner_pad = 0;
};

// The legend's size, placed in the corner of the plot area that hides the least data:
// marker pixels count 25 times as much as line pixels. Ties go to upper right, upper left,
// lower left, lower right, in that order.
LegendBox place_legend(const LinePlot& plot, const Layout& L,
                       const std::vector<std::vector<Point>>& pixels) {
  LegendBox legend;
  const int s = L.scale;
  legend.inner_pad = 3 * s;
  legend.row_height =
      std::max(kGlyphRows * s, static_cast<int>(std::ceil(2 * L.marker_radius))) + 2 * s;
  legend.sample_length = 14 * s;
  int text_w = 0, rows = 0;
  for (const PlotSeries& series : plot.series) {
    if (series.name.empty()) continue;
    text_w = std::max(text_w, measure(plain(series.name), s).width);
    ++rows;
  }
  const int w = 2 * legend.inner_pad + legend.sample_length + 4 * s + text_w;
  const int h = 2 * legend.inner_pad + rows * legend.row_height;
  const int inset = 4 * s;
  const PixelRect corners[4] = {
      {L.area.x1 - inset - w, L.area.y0 + inset, L.area.x1 - inset, L.area.y0 + inset + h},
      {L.area.x0 + inset, L.area.y0 + inset, L.area.x0 + inset + w, L.area.y0 + inset + h},
      {L.area.x0 + inset, L.area.y1 - inset - h, L.area.x0 + inset + w, L.area.y1 - inset},
      {L.area.x1 - inset - w, L.area.y1 - inset - h, L.area.x1 - inset, L.area.y1 - inset}};
  double best_cost = std::numeric_limits<double>::infinity();
  for (const PixelRect& c : corners) {
    const double margin = L.marker_radius + 2;
    auto near_box = [&](Point p) {
      return p.x >= c.x0 - margin && p.x <= c.x1 + margin && p.y >= c.y0 - margin &&
             p.y <= c.y1 + margin;
    };
    double cost = 0;
    for (const std::vector<Point>& line : pixels) {
      for (std::size_t i = 0; i < line.size(); ++i) {
        if (near_box(line[i])) cost += 25;
        if (i + 1 == line.size()) break;
        const Point a = line[i], b = line[i + 1];
        const double length = std::hypot(b.x - a.x, b.y - a.y);
        const int steps = static_cast<int>(std::min(length, 1e5)) + 1;
        for (int k = 0; k <= steps; ++k) {
          const double t = static_cast<double>(k) / steps;
          if (near_box({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)})) cost += 1;
        }
      }
    }
    if (cost < best_cost) {
      best_cost = cost;
      legend.box = c;
    }
  }
  return legend;
}

void draw_grid_and_axes(Canvas& canvas, const Layout& L) {
  const PixelRect& a = L.area;
  auto vertical = [&](double column, Rgb colour, int from, int to, const PixelRect& clip) {
    const int c = static_cast<int>(std::floor(column));
    for (int r = from; r < to; ++r) canvas.blend(c, r, colour, 1.0, clip);
  };
  auto horizontal = [&](double row, Rgb colour, int from, int to, const PixelRect& clip) {
    const int r = static_cast<int>(std::floor(row));
    for (int c = from; c < to; ++c) canvas.blend(c, r, colour, 1.0, clip);
  };
  for (double at : L.x_ticks.minor) vertical(L.column_at(at), kMinorGrid, a.y0, a.y1, a);
  for (double at : L.y_ticks.minor) horizontal(L.row_at(at), kMinorGrid, a.x0, a.x1, a);
  for (const Tick& t : L.x_ticks.labelled) vertical(L.column_at(t.at), kMajorGrid, a.y0, a.y1, a);
  for (const Tick& t : L.y_ticks.labelled) horizontal(L.row_at(t.at), kMajorGrid, a.x0, a.x1, a);

  // Ticks outside the frame, the minor ones half as long.
  const PixelRect all = canvas.bounds();
  const PixelRect below{a.x0, a.y1 + 1, a.x1, a.y1 + 1 + L.tick_length};
  const PixelRect left{a.x0 - 1 - L.tick_length, a.y0, a.x0 - 1, a.y1};
  for (double at : L.x_ticks.minor) {
    vertical(L.column_at(at), kInk, a.y1 + 1, a.y1 + 1 + L.tick_length / 2, below);
  }
  for (const Tick& t : L.x_ticks.labelled) {
    vertical(L.column_at(t.at), kInk, a.y1 + 1, a.y1 + 1 + L.tick_length, below);
  }
  for (double at : L.y_ticks.minor) {
    horizontal(L.row_at(at), kInk, a.x0 - 1 - L.tick_length / 2, a.x0 - 1, left);
  }
  for (const Tick& t : L.y_ticks.labelled) {
    horizontal(L.row_at(t.at), kInk, a.x0 - 1 - L.tick_length, a.x0 - 1, left);
  }
  // The frame: one pixel just outside the plot area.
  horizontal(a.y0 - 1, kInk, a.x0 - 1, a.x1 + 1, all);
  horizontal(a.y1, kInk, a.x0 - 1, a.x1 + 1, all);
  vertical(a.x0 - 1, kInk, a.y0 - 1, a.y1 + 1, all);
  vertical(a.x1, kInk, a.y0 - 1, a.y1 + 1, all);

  const int label_top = a.y1 + 1 + L.tick_length + L.label_gap;
  for (const Tick& t : L.x_ticks.labelled) {
    place_text(canvas, t.label, L.scale, L.column_at(t.at), Align::kCentre, label_top,
               Align::kStart, all);
  }
  const int label_right = a.x0 - 1 - L.tick_length - L.label_gap;
  for (const Tick& t : L.y_ticks.labelled) {
    place_text(canvas, t.label, L.scale, label_right, Align::kEnd, L.row_at(t.at), Align::kCentre,
               all);
  }
}

void draw_titles(Canvas& canvas, const LinePlot& plot, const Layout& L) {
  const PixelRect& a = L.area;
  const PixelRect all = canvas.bounds();
  if (!plot.title.empty()) {
    const RichText text = plain(plot.title);
    const int w = measure(text, L.title_scale).width;
    // Centred over the plot area, moved left if it would leave the image.
    const double centre = std::clamp((a.x0 + a.x1) / 2.0, w / 2.0 + L.pad,
                                     std::max(w / 2.0 + L.pad, plot.width - w / 2.0 - L.pad));
    place_text(canvas, text, L.title_scale, centre, Align::kCentre, L.pad, Align::kStart, all);
  }
  if (!plot.x_label.empty()) {
    place_text(canvas, plain(plot.x_label), L.scale, (a.x0 + a.x1) / 2.0, Align::kCentre,
               plot.height - L.pad, Align::kEnd, all);
  }
  if (!plot.y_label.empty()) {
    const RichText text = plain(plot.y_label);
    const TextBox box = measure(text, L.scale);
    // Upward text: u runs up the image from row y, v rightwards from column x.
    const int x = L.pad - box.top;
    const int y = static_cast<int>(std::lround((a.y0 + a.y1) / 2.0 + box.width / 2.0));
    draw_text(canvas, text, L.scale, x, std::min(y, plot.height), TextDirection::kUpwards, kInk,
              all);
  }
}

// Clipped to the plot area: a legend too large for it (many or long names) is cut rather
// than drawn over the axes.
void draw_legend(Canvas& canvas, const LinePlot& plot, const Layout& L, const LegendBox& legend) {
  const PixelRect& b = legend.box;
  const PixelRect all = L.area;
  for (int y = b.y0; y < b.y1; ++y)
    for (int x = b.x0; x < b.x1; ++x) canvas.blend(x, y, kWhite, 1.0, all);
  for (int x = b.x0; x < b.x1; ++x) {
    canvas.blend(x, b.y0, kLegendFrame, 1.0, all);
    canvas.blend(x, b.y1 - 1, kLegendFrame, 1.0, all);
  }
  for (int y = b.y0; y < b.y1; ++y) {
    canvas.blend(b.x0, y, kLegendFrame, 1.0, all);
    canvas.blend(b.x1 - 1, y, kLegendFrame, 1.0, all);
  }
  int row = 0;
  for (std::size_t i = 0; i < plot.series.size(); ++i) {
    if (plot.series[i].name.empty()) continue;
    const double centre_y = b.y0 + legend.inner_pad + (row + 0.5) * legend.row_height;
    const double x0 = b.x0 + legend.inner_pad;
    const double x1 = x0 + legend.sample_length;
    Mask mask(canvas.width(), canvas.height());
    cover_segment(mask, {x0, centre_y}, {x1, centre_y}, L.line_width, all);
    cover_marker(mask, marker_shape(i), {(x0 + x1) / 2, centre_y}, L.marker_radius, all);
    mask.paint(canvas, kPalette[i % 7], all);
    place_text(canvas, plain(plot.series[i].name), L.scale, x1 + 4 * L.scale, Align::kStart,
               centre_y, Align::kCentre, all);
    ++row;
  }
}

std::vector<std::uint8_t> draw(const LinePlot& plot, const Layout& L) {
  Canvas canvas(plot.width, plot.height);
  draw_grid_and_axes(canvas, L);
  std::vector<std::vector<Point>> pixels;
  for (const PlotSeries& s : plot.series) pixels.push_back(series_pixels(s, L));
  // Every line first, then every marker, so no line hides a data point.
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    Mask mask(plot.width, plot.height);
    for (std::size_t k = 0; k + 1 < pixels[i].size(); ++k) {
      cover_segment(mask, pixels[i][k], pixels[i][k + 1], L.line_width, L.area);
    }
    mask.paint(canvas, kPalette[i % 7], L.area);
  }
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    Mask mask(plot.width, plot.height);
    for (const Point& p : pixels[i]) {
      cover_marker(mask, marker_shape(i), p, L.marker_radius, L.area);
    }
    mask.paint(canvas, kPalette[i % 7], L.area);
  }
  const bool any_name = std::any_of(plot.series.begin(), plot.series.end(),
                                    [](const PlotSeries& s) { return !s.name.empty(); });
  if (any_name) draw_legend(canvas, plot, L, place_legend(plot, L, pixels));
  draw_titles(canvas, plot, L);
  return std::move(canvas).take();
}

std::string series_name(const LinePlot& plot, std::size_t i) {
  std::string out = "plot series " + std::to_string(i);
  if (!plot.series[i].name.empty()) out += " ('" + plot.series[i].name + "')";
  return out;
}

std::string number_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Collects VTK's first error message (instead of vtkOutputWindow printing it).
class PlotMessageCapture : public vtkCommand {
 public:
  static PlotMessageCapture* New() { return new PlotMessageCapture; }
  void Execute(vtkObject* /*caller*/, unsigned long event, void* call_data) override {
    if (event != vtkCommand::ErrorEvent || !error_.empty() || call_data == nullptr) return;
    error_ = static_cast<const char*>(call_data);
    // "ERROR: In <file>, line <n>\n<Class> (0x...): <text>\n": keep <text>.
    while (!error_.empty() && (error_.back() == '\n' || error_.back() == ' ')) error_.pop_back();
    const std::size_t object = error_.rfind("): ");
    if (object != std::string::npos) error_ = error_.substr(object + 3);
  }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
};

}  // namespace

std::array<std::uint8_t, 3> plot_series_colour(std::size_t index) {
  const Rgb c = kPalette[index % 7];
  return {c.r, c.g, c.b};
}

Status LinePlot::validate() const {
  auto invalid = [](std::string message) {
    return Status::error(ErrorCode::kInvalidArgument, std::move(message));
  };
  if (width < 200 || width > 8192 || height < 200 || height > 8192) {
    return invalid("plot: image size " + std::to_string(width) + " x " + std::to_string(height) +
                   " pixels is outside [200, 8192] per side");
  }
  if (series.empty()) return invalid("plot: no series to draw");
  for (std::size_t i = 0; i < series.size(); ++i) {
    const PlotSeries& s = series[i];
    if (s.x.size() != s.y.size()) {
      return invalid(series_name(*this, i) + ": " + std::to_string(s.x.size()) + " x values but " +
                     std::to_string(s.y.size()) + " y values");
    }
    if (s.x.empty()) return invalid(series_name(*this, i) + ": no points");
    for (int axis = 0; axis < 2; ++axis) {
      const std::vector<double>& values = axis == 0 ? s.x : s.y;
      const char* name = axis == 0 ? "x" : "y";
      const bool log = axis == 0 ? log_x : log_y;
      for (std::size_t k = 0; k < values.size(); ++k) {
        const std::string at = series_name(*this, i) + ": " + name + "[" + std::to_string(k) +
                               "] = " + number_text(values[k]);
        if (!std::isfinite(values[k])) return invalid(at + " is not finite");
        if (std::abs(values[k]) > 1e300) return invalid(at + " is beyond +-1e300");
        if (log && values[k] <= 0) {
          return invalid(at + " cannot be drawn on a logarithmic " + name +
                         " axis (values must be > 0)");
        }
        if (log && values[k] < 1e-300) return invalid(at + " is below 1e-300 on a log axis");
      }
    }
  }
  return Status::ok();
}

Result<std::vector<std::uint8_t>> render_line_plot(const LinePlot& plot) {
  VOXMESH_RETURN_IF_ERROR(plot.validate());
  Result<Layout> layout = make_layout(plot);
  if (!layout) return layout.status();
  return draw(plot, *layout);
}

Result<PlotPixel> plot_pixel(const LinePlot& plot, double x, double y) {
  VOXMESH_RETURN_IF_ERROR(plot.validate());
  if (!std::isfinite(x) || !std::isfinite(y) || (plot.log_x && x <= 0) || (plot.log_y && y <= 0)) {
    return Status::error(ErrorCode::kInvalidArgument, "plot_pixel: (" + number_text(x) + ", " +
                                                          number_text(y) +
                                                          ") cannot be placed on the plot's axes");
  }
  Result<Layout> layout = make_layout(plot);
  if (!layout) return layout.status();
  return PlotPixel{layout->column(x), layout->row(y)};
}

Result<PlotArea> plot_area(const LinePlot& plot) {
  VOXMESH_RETURN_IF_ERROR(plot.validate());
  Result<Layout> layout = make_layout(plot);
  if (!layout) return layout.status();
  const PixelRect& a = layout->area;
  return PlotArea{a.x0, a.y0, a.x1, a.y1};
}

Status write_line_plot_png(const LinePlot& plot, const std::string& path) {
  Result<std::vector<std::uint8_t>> rgb = render_line_plot(plot);
  if (!rgb) return rgb.status();
  AtomicFile atomic(path);
  VOXMESH_RETURN_IF_ERROR(atomic.ready());

  // VTK images start at the bottom row; ours at the top.
  vtkNew<vtkImageData> image;
  image->SetDimensions(plot.width, plot.height, 1);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* out = static_cast<std::uint8_t*>(image->GetScalarPointer());
  const std::size_t row_bytes = static_cast<std::size_t>(plot.width) * 3;
  for (int r = 0; r < plot.height; ++r) {
    std::memcpy(out + static_cast<std::size_t>(plot.height - 1 - r) * row_bytes,
                rgb->data() + static_cast<std::size_t>(r) * row_bytes, row_bytes);
  }
  // Encoded in memory and written by us: VTK 9.1's writer leaks libpng's structs when it
  // cannot open its file, and our own write names the errno (disk full, permissions).
  vtkNew<vtkPNGWriter> writer;
  vtkNew<PlotMessageCapture> capture;
  writer->AddObserver(vtkCommand::ErrorEvent, capture);
  writer->AddObserver(vtkCommand::WarningEvent, capture);
  writer->SetInputData(image);
  writer->WriteToMemoryOn();
  writer->Write();
  vtkUnsignedCharArray* png = writer->GetResult();
  if (writer->GetErrorCode() != vtkErrorCode::NoError || !capture->error().empty() ||
      png == nullptr || png->GetNumberOfValues() == 0) {
    return Status::error(ErrorCode::kIoError,
                         "cannot encode " + path + " as PNG" +
                             (capture->error().empty() ? "" : ": " + capture->error()));
  }
  OutputFile file;
  VOXMESH_RETURN_IF_ERROR(file.open(atomic.temp_path(), path));
  file.raw(png->GetPointer(0), static_cast<std::size_t>(png->GetNumberOfValues()));
  VOXMESH_RETURN_IF_ERROR(file.close());
  return atomic.commit();
}

}  // namespace voxmesh::io
