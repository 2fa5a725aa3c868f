// cdpr workspace: the static wrench-feasible workspace of a cell on a grid of positions at a
// fixed orientation and load, optionally with one cable removed (broken). Output by extension:
//   .svg  slices (one panel per grid level along --slice-axis) with axes in metres, legend;
//   .png  the same slices rasterised (RGB, compressed through libpng);
//   .ply  the feasible points as an ASCII point cloud (green), infeasible ones omitted;
//   .json every grid point with its state and a summary.
// Wrench convention as `cdpr tda`: W t = -(w_g + w_e).

#include <algorithm>
#include <array>
#include <csetjmp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <png.h>

#include "cdpr/tda/wrench_feasible_workspace.hpp"
#include "cli_support.hpp"
#include "command_registry.hpp"

namespace cdpr::tools {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct WorkspaceArgs {
  std::string cell;
  std::optional<double> t_min;
  std::optional<double> t_max;
  std::string orientation;
  std::optional<double> mass;
  double step = 0.1;
  int without = 0;
  std::string wrench;
  std::string model;
  std::string slice_axis;
  std::string out;
  bool json = false;
};

// ---------------------------------------------------------------------------------------------
// Slice layout shared by the SVG and PNG renderers.
struct SliceLayout {
  int normal = 2;     // axis across the slices
  int u = 0, v = 1;   // panel axes (horizontal, vertical)
  std::vector<int> levels;  // grid indices along `normal` that get a panel
};

SliceLayout make_layout(const WorkspaceMap& map, int normal) {
  SliceLayout l;
  l.normal = normal;
  l.u = normal == 0 ? 1 : 0;
  l.v = normal == 2 ? 1 : 2;
  const int n = map.size[static_cast<std::size_t>(normal)];
  const int panels = std::min(n, 12);
  for (int k = 0; k < panels; ++k) {
    const int level = panels == 1 ? 0 : static_cast<int>(std::lround(k * (n - 1.0) / (panels - 1.0)));
    if (l.levels.empty() || l.levels.back() != level) l.levels.push_back(level);
  }
  return l;
}

WorkspaceCell cell_at(const WorkspaceMap& map, const SliceLayout& l, int level, int iu, int iv) {
  std::array<int, 3> idx{};
  idx[static_cast<std::size_t>(l.normal)] = level;
  idx[static_cast<std::size_t>(l.u)] = iu;
  idx[static_cast<std::size_t>(l.v)] = iv;
  return map.at(idx[0], idx[1], idx[2]);
}

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

double nice_tick(double range) {
  const double raw = range / 5.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

std::string summary_line(const CellModel& cell, const WorkspaceMap& map) {
  std::ostringstream s;
  s << "cell " << cell.name << ", t " << fixed(map.check.t_min, 0) << ".." << fixed(map.check.t_max, 0)
    << " N, mass " << fixed(map.check.body.mass, 1) << " kg, rpy (" << fixed(map.orientation_rpy(0) / kDeg, 1)
    << ", " << fixed(map.orientation_rpy(1) / kDeg, 1) << ", " << fixed(map.orientation_rpy(2) / kDeg, 1)
    << ") deg, step " << fixed(map.step, 3) << " m, "
    << (map.removed_cable > 0 ? "without cable " + std::to_string(map.removed_cable) : std::string("all cables"))
    << ": " << map.feasible_count << " of " << map.total() << " points feasible";
  return s.str();
}

// ---------------------------------------------------------------------------------------------
// SVG

void write_svg(const std::filesystem::path& path, const CellModel& cell, const WorkspaceMap& map,
               const SliceLayout& l) {
  const double span_u = std::max(map.step * (map.size[static_cast<std::size_t>(l.u)] - 1), map.step);
  const double span_v = std::max(map.step * (map.size[static_cast<std::size_t>(l.v)] - 1), map.step);
  const double scale = std::clamp(260.0 / std::max(span_u, span_v), 20.0, 2000.0);  // [px/m]
  const double pw = span_u * scale + scale * map.step, ph = span_v * scale + scale * map.step;
  const double margin_l = 60, margin_b = 45, margin_t = 30, gap = 20;
  const int columns = std::min<int>(static_cast<int>(l.levels.size()), std::max(1, static_cast<int>(1100 / (pw + margin_l + gap))));
  const int rows = (static_cast<int>(l.levels.size()) + columns - 1) / columns;
  const double cw = pw + margin_l + gap, ch = ph + margin_b + margin_t;
  const double header = 70;
  const double width = columns * cw + 20, height = header + rows * ch + 20;
  std::ofstream f(path);
  if (!f) throw CommandFailure("--out: cannot write '" + path.string() + "'", 1);
  f << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
    << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n";
  f << "<text x='10' y='20' font-size='15' font-weight='bold'>Wrench-feasible workspace: "
    << cell.name << "</text>\n<text x='10' y='38'>" << summary_line(cell, map) << "</text>\n";
  // Legend.
  f << "<rect x='10' y='48' width='12' height='12' fill='#3a9d3a'/><text x='27' y='58'>feasible</text>"
       "<rect x='90' y='48' width='12' height='12' fill='#e3e3e3' stroke='#999'/><text x='107' y='58'>not feasible</text>"
       "<rect x='190' y='48' width='12' height='12' fill='#d9534f'/><text x='207' y='58'>geometry failure</text>"
       "<text x='320' y='58'>+ exit points A_i (projected), numbered</text>\n";
  const double tick = nice_tick(std::max(span_u, span_v));
  for (std::size_t p = 0; p < l.levels.size(); ++p) {
    const int level = l.levels[p];
    const double ox = 10 + margin_l + static_cast<double>(p % static_cast<std::size_t>(columns)) * cw;
    const double oy = header + margin_t + static_cast<double>(p / static_cast<std::size_t>(columns)) * ch;
    const double u0 = map.origin(l.u) - 0.5 * map.step, v0 = map.origin(l.v) - 0.5 * map.step;
    const auto X = [&](double u) { return ox + (u - u0) * scale; };
    const auto Y = [&](double v) { return oy + ph - (v - v0) * scale; };
    const double level_pos = map.origin(l.normal) + level * map.step;
    f << "<text x='" << ox << "' y='" << oy - 8 << "' font-weight='bold'>" << axis_name(l.normal)
      << " = " << fixed(level_pos, 3) << " m</text>\n";
    f << "<rect x='" << ox << "' y='" << oy << "' width='" << pw << "' height='" << ph
      << "' fill='#e3e3e3' stroke='#333'/>\n";
    for (int iu = 0; iu < map.size[static_cast<std::size_t>(l.u)]; ++iu) {
      for (int iv = 0; iv < map.size[static_cast<std::size_t>(l.v)]; ++iv) {
        const WorkspaceCell c = cell_at(map, l, level, iu, iv);
        if (c == WorkspaceCell::kInfeasible) continue;
        const double u = map.origin(l.u) + iu * map.step, v = map.origin(l.v) + iv * map.step;
        f << "<rect x='" << X(u - 0.5 * map.step) << "' y='" << Y(v + 0.5 * map.step) << "' width='"
          << map.step * scale + 0.3 << "' height='" << map.step * scale + 0.3 << "' fill='"
          << (c == WorkspaceCell::kFeasible ? "#3a9d3a" : "#d9534f") << "'/>\n";
      }
    }
    // Axes ticks and labels.
    const double u_end = u0 + pw / scale, v_end = v0 + ph / scale;
    for (double t = std::ceil(u0 / tick) * tick; t <= u_end + 1e-9; t += tick) {
      f << "<line x1='" << X(t) << "' y1='" << oy + ph << "' x2='" << X(t) << "' y2='" << oy + ph + 5
        << "' stroke='#333'/><text x='" << X(t) << "' y='" << oy + ph + 17
        << "' text-anchor='middle'>" << fixed(t, tick < 0.1 ? 2 : 1) << "</text>\n";
    }
    for (double t = std::ceil(v0 / tick) * tick; t <= v_end + 1e-9; t += tick) {
      f << "<line x1='" << ox - 5 << "' y1='" << Y(t) << "' x2='" << ox << "' y2='" << Y(t)
        << "' stroke='#333'/><text x='" << ox - 8 << "' y='" << Y(t) + 4
        << "' text-anchor='end'>" << fixed(t, tick < 0.1 ? 2 : 1) << "</text>\n";
    }
    f << "<text x='" << ox + pw / 2 << "' y='" << oy + ph + 33 << "' text-anchor='middle'>"
      << axis_name(l.u) << " [m]</text>\n<text x='" << ox - 45 << "' y='" << oy + ph / 2
      << "' text-anchor='middle' transform='rotate(-90 " << ox - 45 << " " << oy + ph / 2 << ")'>"
      << axis_name(l.v) << " [m]</text>\n";
    // Exit points inside the panel's range.
    for (int i = 0; i < kCableCount; ++i) {
      const double u = cell.exit_points(l.u, i), v = cell.exit_points(l.v, i);
      if (u < u0 || u > u_end || v < v0 || v > v_end) continue;
      f << "<text x='" << X(u) << "' y='" << Y(v) + 4 << "' text-anchor='middle' fill='#004'>+"
        << i + 1 << "</text>\n";
    }
    // Scale bar.
    f << "<line x1='" << ox + 5 << "' y1='" << oy + 8 << "' x2='" << ox + 5 + tick * scale << "' y2='"
      << oy + 8 << "' stroke='black' stroke-width='2'/><text x='" << ox + 8 + tick * scale << "' y='"
      << oy + 12 << "'>" << fixed(tick, tick < 0.1 ? 2 : 1) << " m</text>\n";
  }
  f << "</svg>\n";
}

// ---------------------------------------------------------------------------------------------
// PNG: an RGB canvas, a 5 x 7 bitmap font and the libpng writer.

struct Canvas {
  int w = 0, h = 0;
  std::vector<std::uint8_t> rgb;
  Canvas(int width, int height) : w(width), h(height), rgb(static_cast<std::size_t>(width * height * 3), 255) {}
  void set(int x, int y, std::uint32_t c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    const auto k = static_cast<std::size_t>((y * w + x) * 3);
    rgb[k] = static_cast<std::uint8_t>(c >> 16);
    rgb[k + 1] = static_cast<std::uint8_t>(c >> 8);
    rgb[k + 2] = static_cast<std::uint8_t>(c);
  }
  void fill(int x0, int y0, int x1, int y1, std::uint32_t c) {
    for (int y = std::max(0, y0); y < std::min(h, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(w, x1); ++x) set(x, y, c);
  }
  void frame(int x0, int y0, int x1, int y1, std::uint32_t c) {
    fill(x0, y0, x1, y0 + 1, c);
    fill(x0, y1 - 1, x1, y1, c);
    fill(x0, y0, x0 + 1, y1, c);
    fill(x1 - 1, y0, x1, y1, c);
  }
};

// 5 x 7 glyphs, one byte per row (bit 4 = left column).
const std::uint8_t* glyph(char ch) {
  static const std::uint8_t blank[7] = {0, 0, 0, 0, 0, 0, 0};
  struct G { char c; std::uint8_t rows[7]; };
  static const G font[] = {
      {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},
      {'2', {14, 17, 1, 2, 4, 8, 31}},     {'3', {31, 2, 4, 2, 1, 17, 14}},
      {'4', {2, 6, 10, 18, 31, 2, 2}},     {'5', {31, 16, 30, 1, 1, 17, 14}},
      {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},
      {'8', {14, 17, 17, 14, 17, 17, 14}}, {'9', {14, 17, 17, 15, 1, 2, 12}},
      {'.', {0, 0, 0, 0, 0, 12, 12}},      {'-', {0, 0, 0, 31, 0, 0, 0}},
      {'=', {0, 0, 31, 0, 31, 0, 0}},      {'[', {14, 8, 8, 8, 8, 8, 14}},
      {']', {14, 2, 2, 2, 2, 2, 14}},      {',', {0, 0, 0, 0, 12, 4, 8}},
      {':', {0, 12, 12, 0, 12, 12, 0}},    {'(', {2, 4, 8, 8, 8, 4, 2}},
      {')', {8, 4, 2, 2, 2, 4, 8}},        {'+', {0, 4, 4, 31, 4, 4, 0}},
      {'/', {0, 1, 2, 4, 8, 16, 0}},       {'_', {0, 0, 0, 0, 0, 0, 31}},
      {'a', {0, 0, 14, 1, 15, 17, 15}},    {'b', {16, 16, 22, 25, 17, 17, 30}},
      {'c', {0, 0, 14, 16, 16, 17, 14}},   {'d', {1, 1, 13, 19, 17, 17, 15}},
      {'e', {0, 0, 14, 17, 31, 16, 14}},   {'f', {6, 9, 8, 28, 8, 8, 8}},
      {'g', {0, 15, 17, 17, 15, 1, 14}},   {'h', {16, 16, 22, 25, 17, 17, 17}},
      {'i', {4, 0, 12, 4, 4, 4, 14}},      {'j', {2, 0, 6, 2, 2, 18, 12}},
      {'k', {16, 16, 18, 20, 24, 20, 18}}, {'l', {12, 4, 4, 4, 4, 4, 14}},
      {'m', {0, 0, 26, 21, 21, 17, 17}},   {'n', {0, 0, 22, 25, 17, 17, 17}},
      {'o', {0, 0, 14, 17, 17, 17, 14}},   {'p', {0, 0, 30, 17, 30, 16, 16}},
      {'q', {0, 0, 13, 19, 15, 1, 1}},     {'r', {0, 0, 22, 25, 16, 16, 16}},
      {'s', {0, 0, 14, 16, 14, 1, 30}},    {'t', {8, 8, 28, 8, 8, 9, 6}},
      {'u', {0, 0, 17, 17, 17, 19, 13}},   {'v', {0, 0, 17, 17, 17, 10, 4}},
      {'w', {0, 0, 17, 17, 21, 21, 10}},   {'x', {0, 0, 17, 10, 4, 10, 17}},
      {'y', {0, 0, 17, 17, 15, 1, 14}},    {'z', {0, 0, 31, 2, 4, 8, 31}},
      {'A', {14, 17, 17, 31, 17, 17, 17}}, {'N', {17, 17, 25, 21, 19, 17, 17}},
      {'W', {17, 17, 17, 21, 21, 21, 10}},
  };
  for (const G& g : font) {
    if (g.c == ch) return g.rows;
  }
  if (ch >= 'A' && ch <= 'Z') return glyph(static_cast<char>(ch - 'A' + 'a'));
  return blank;
}

void draw_text(Canvas& c, int x, int y, const std::string& text, std::uint32_t color, int size = 1) {
  for (char ch : text) {
    const std::uint8_t* g = glyph(ch);
    for (int r = 0; r < 7; ++r)
      for (int k = 0; k < 5; ++k)
        if (g[r] & (16 >> k)) c.fill(x + k * size, y + r * size, x + (k + 1) * size, y + (r + 1) * size, color);
    x += 6 * size;
  }
}

int text_width(const std::string& s, int size = 1) { return static_cast<int>(s.size()) * 6 * size; }

// The libpng calls of write_png; libpng reports an error by longjmp back here (false). Only
// parameters live across setjmp, none of them modified.
bool write_png_rows(png_structp png, png_infop info, std::FILE* file, const Canvas& c, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png)) != 0) return false;
  png_init_io(png, file);
  png_set_compression_level(png, 9);
  png_set_IHDR(png, info, static_cast<png_uint_32>(c.w), static_cast<png_uint_32>(c.h), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_rows(png, rows, static_cast<png_uint_32>(c.h));
  png_write_end(png, nullptr);
  return true;
}

// Writes the canvas as an 8-bit RGB PNG through libpng (zlib level 9, adaptive row filters).
void write_png(const std::filesystem::path& path, const Canvas& c) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw CommandFailure("--out: cannot write '" + path.string() + "'", 1);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    throw CommandFailure("--out: libpng could not start writing '" + path.string() + "'", 1);
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(c.h));
  for (int y = 0; y < c.h; ++y) {
    rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(&c.rgb[static_cast<std::size_t>(y * c.w * 3)]);
  }
  const bool written = write_png_rows(png, info, file, c, rows.data());
  png_destroy_write_struct(&png, &info);
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) throw CommandFailure("--out: cannot write '" + path.string() + "' (libpng)", 1);
}

void render_png(const std::filesystem::path& path, const CellModel& cell, const WorkspaceMap& map,
                const SliceLayout& l) {
  const double span_u = std::max(map.step * map.size[static_cast<std::size_t>(l.u)], map.step);
  const double span_v = std::max(map.step * map.size[static_cast<std::size_t>(l.v)], map.step);
  const double scale = std::clamp(260.0 / std::max(span_u, span_v), 20.0, 2000.0);  // [px/m]
  const int pw = static_cast<int>(std::ceil(span_u * scale)), ph = static_cast<int>(std::ceil(span_v * scale));
  const int ml = 60, mb = 40, mt = 26, gap = 20;
  const int cw = pw + ml + gap, ch = ph + mb + mt;
  const std::string summary = summary_line(cell, map);
  const int columns = std::max(1, std::min<int>(static_cast<int>(l.levels.size()), 1100 / cw));
  const int rows = (static_cast<int>(l.levels.size()) + columns - 1) / columns;
  const int header = 70;
  Canvas c(std::max(columns * cw + 20, text_width(summary) + 20), header + rows * ch + 20);
  const std::uint32_t black = 0x000000, grey = 0xe3e3e3, green = 0x3a9d3a, red = 0xd9534f, dark = 0x333333;
  draw_text(c, 10, 8, "wrench-feasible workspace: " + cell.name, black, 2);
  draw_text(c, 10, 30, summary, black);
  c.fill(10, 48, 22, 60, green);
  draw_text(c, 27, 51, "feasible", black);
  c.fill(90, 48, 102, 60, grey);
  c.frame(90, 48, 102, 60, 0x999999);
  draw_text(c, 107, 51, "not feasible", black);
  c.fill(200, 48, 212, 60, red);
  draw_text(c, 217, 51, "geometry failure", black);
  draw_text(c, 330, 51, "+n: exit point A_n", 0x000044);
  const double tick = nice_tick(std::max(span_u, span_v));
  for (std::size_t p = 0; p < l.levels.size(); ++p) {
    const int level = l.levels[p];
    const int ox = 10 + ml + static_cast<int>(p % static_cast<std::size_t>(columns)) * cw;
    const int oy = header + mt + static_cast<int>(p / static_cast<std::size_t>(columns)) * ch;
    const double u0 = map.origin(l.u) - 0.5 * map.step, v0 = map.origin(l.v) - 0.5 * map.step;
    const auto X = [&](double u) { return ox + static_cast<int>(std::lround((u - u0) * scale)); };
    const auto Y = [&](double v) { return oy + ph - static_cast<int>(std::lround((v - v0) * scale)); };
    draw_text(c, ox, oy - 12,
              std::string(axis_name(l.normal)) + " = " + fixed(map.origin(l.normal) + level * map.step, 3) + " m", black);
    c.fill(ox, oy, ox + pw, oy + ph, grey);
    for (int iu = 0; iu < map.size[static_cast<std::size_t>(l.u)]; ++iu) {
      for (int iv = 0; iv < map.size[static_cast<std::size_t>(l.v)]; ++iv) {
        const WorkspaceCell wc = cell_at(map, l, level, iu, iv);
        if (wc == WorkspaceCell::kInfeasible) continue;
        const double u = map.origin(l.u) + iu * map.step, v = map.origin(l.v) + iv * map.step;
        c.fill(X(u - 0.5 * map.step), Y(v + 0.5 * map.step), X(u + 0.5 * map.step), Y(v - 0.5 * map.step),
               wc == WorkspaceCell::kFeasible ? green : red);
      }
    }
    c.frame(ox, oy, ox + pw, oy + ph, dark);
    const double u_end = u0 + pw / scale, v_end = v0 + ph / scale;
    const int digits = tick < 0.1 ? 2 : 1;
    for (double t = std::ceil(u0 / tick) * tick; t <= u_end + 1e-9; t += tick) {
      c.fill(X(t), oy + ph, X(t) + 1, oy + ph + 5, dark);
      const std::string s = fixed(t, digits);
      draw_text(c, X(t) - text_width(s) / 2, oy + ph + 8, s, black);
    }
    for (double t = std::ceil(v0 / tick) * tick; t <= v_end + 1e-9; t += tick) {
      c.fill(ox - 5, Y(t), ox, Y(t) + 1, dark);
      const std::string s = fixed(t, digits);
      draw_text(c, ox - 8 - text_width(s), Y(t) - 3, s, black);
    }
    const std::string ul = std::string(axis_name(l.u)) + " [m]", vl = std::string(axis_name(l.v)) + " [m]";
    draw_text(c, ox + pw / 2 - text_width(ul) / 2, oy + ph + 22, ul, black);
    draw_text(c, ox - ml + 2, oy - 12 + 0 * ph, vl, black);
    for (int i = 0; i < kCableCount; ++i) {
      const double u = cell.exit_points(l.u, i), v = cell.exit_points(l.v, i);
      if (u < u0 || u > u_end || v < v0 || v > v_end) continue;
      draw_text(c, X(u) - 3, Y(v) - 3, "+" + std::to_string(i + 1), 0x000044);
    }
    // Scale bar.
    const int bar = static_cast<int>(std::lround(tick * scale));
    c.fill(ox + 5, oy + 6, ox + 5 + bar, oy + 8, black);
    draw_text(c, ox + 9 + bar, oy + 4, fixed(tick, digits) + " m", black);
  }
  write_png(path, c);
}

// ---------------------------------------------------------------------------------------------

void write_ply(const std::filesystem::path& path, const WorkspaceMap& map) {
  std::ofstream f(path);
  if (!f) throw CommandFailure("--out: cannot write '" + path.string() + "'", 1);
  f << "ply\nformat ascii 1.0\ncomment cdpr wrench-feasible workspace, positions of P in metres\n"
    << "element vertex " << map.feasible_count
    << "\nproperty float x\nproperty float y\nproperty float z\n"
       "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (int iz = 0; iz < map.size[2]; ++iz)
    for (int iy = 0; iy < map.size[1]; ++iy)
      for (int ix = 0; ix < map.size[0]; ++ix) {
        if (map.at(ix, iy, iz) != WorkspaceCell::kFeasible) continue;
        const Vec3 p = map.position(ix, iy, iz);
        f << p.x() << ' ' << p.y() << ' ' << p.z() << " 58 157 58\n";
      }
}

nlohmann::json summary_json(const CellModel& cell, const WorkspaceMap& map) {
  nlohmann::json j;
  j["cell"] = cell.name;
  j["model"] = map.check.model == KinematicModel::kPoints ? "points" : "pulleys";
  j["t_min"] = map.check.t_min;
  j["t_max"] = map.check.t_max;
  j["mass"] = map.check.body.mass;
  j["external_wrench"] = vector_json(map.check.external);
  j["orientation"] = {map.orientation_rpy(0) / kDeg, map.orientation_rpy(1) / kDeg, map.orientation_rpy(2) / kDeg};
  j["step"] = map.step;
  j["origin"] = vector_json(map.origin);
  j["size"] = map.size;
  j["removed_cable"] = map.removed_cable > 0 ? nlohmann::json(map.removed_cable) : nlohmann::json(nullptr);
  j["feasible_count"] = map.feasible_count;
  j["total"] = map.total();
  return j;
}

void write_json(const std::filesystem::path& path, const CellModel& cell, const WorkspaceMap& map) {
  nlohmann::json j = summary_json(cell, map);
  nlohmann::json points = nlohmann::json::array();
  for (int iz = 0; iz < map.size[2]; ++iz)
    for (int iy = 0; iy < map.size[1]; ++iy)
      for (int ix = 0; ix < map.size[0]; ++ix) {
        const Vec3 p = map.position(ix, iy, iz);
        points.push_back({p.x(), p.y(), p.z(), static_cast<int>(map.at(ix, iy, iz))});
      }
  j["point_format"] = "[x, y, z, state] in m; state 1 feasible, 0 not feasible, 2 geometry failure";
  j["points"] = std::move(points);
  std::ofstream f(path);
  if (!f) throw CommandFailure("--out: cannot write '" + path.string() + "'", 1);
  f << j.dump() << "\n";
}

void run(const WorkspaceArgs& a) {
  const std::filesystem::path out(a.out);
  std::string ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext != ".png" && ext != ".svg" && ext != ".ply" && ext != ".json") {
    throw CommandFailure("--out: '" + a.out + "' has extension '" + ext + "', expected .png, .svg, .ply or .json", 2);
  }
  if (!(a.step > 0.0)) throw CommandFailure("--step: " + std::to_string(a.step) + ", expected > 0 m", 2);
  if (a.without < 0 || a.without > kCableCount) {
    throw CommandFailure("--without-cable: " + std::to_string(a.without) + ", expected 1..8", 2);
  }
  int slice_axis = -1;
  if (!a.slice_axis.empty()) {
    if (a.slice_axis == "x") slice_axis = 0;
    else if (a.slice_axis == "y") slice_axis = 1;
    else if (a.slice_axis == "z") slice_axis = 2;
    else throw CommandFailure("--slice-axis: '" + a.slice_axis + "', expected x, y or z", 2);
  }
  const CellModel cell = load_cell_argument(a.cell);
  WorkspaceOptions o;
  o.t_min = a.t_min;
  o.t_max = a.t_max;
  o.mass = a.mass;
  o.step = a.step;
  o.removed_cable = a.without;
  if (!a.orientation.empty()) {
    const auto v = parse_numbers(a.orientation, 3, "--orientation");
    o.orientation_rpy = Vec3(v[0], v[1], v[2]) * kDeg;
  }
  if (!a.wrench.empty()) o.external = parse_vec6(a.wrench, "--wrench");
  if (!a.model.empty()) o.model = parse_model(a.model);
  WorkspaceMap map;
  try {
    map = compute_wrench_feasible_workspace(cell, o);
  } catch (const std::invalid_argument& e) {
    throw CommandFailure(e.what(), 2);
  }
  if (slice_axis < 0) {  // default: across the smallest extent of the box (ROWC: y)
    slice_axis = 2;
    for (int k = 0; k < 3; ++k) {
      if (map.size[static_cast<std::size_t>(k)] < map.size[static_cast<std::size_t>(slice_axis)]) slice_axis = k;
    }
  }
  const SliceLayout layout = make_layout(map, slice_axis);
  if (ext == ".svg") write_svg(out, cell, map, layout);
  else if (ext == ".png") render_png(out, cell, map, layout);
  else if (ext == ".ply") write_ply(out, map);
  else write_json(out, cell, map);
  if (a.json) {
    nlohmann::json j = summary_json(cell, map);
    j["out"] = out.string();
    j["slice_axis"] = axis_name(slice_axis);
    print_json(j);
  } else {
    std::printf("%s\nwritten %s\n", summary_line(cell, map).c_str(), out.string().c_str());
  }
}

void setup(CLI::App& cmd) {
  auto a = std::make_shared<WorkspaceArgs>();
  cmd.footer(
      "A position is feasible when tensions t_min <= t <= t_max exist with W t = -(w_g + w_e)\n"
      "(gravity of --mass, default the cell's platform, plus --wrench). With --without-cable i the\n"
      "remaining 7 cables are checked exactly (1-D null space, interval intersection).\n"
      "The grid covers the cell's workspace box. Output format by the extension of --out.");
  cmd.add_option("--cell", a->cell, "cell file or reference cell name (romp, rowc)")->required();
  cmd.add_option("--tmin", a->t_min, "minimum tension [N] (default: cell)");
  cmd.add_option("--tmax", a->t_max, "maximum tension [N] (default: cell)");
  cmd.add_option("--orientation", a->orientation, "roll,pitch,yaw [deg] of every pose (default 0,0,0)");
  cmd.add_option("--mass", a->mass, "total moving mass [kg] (default: the cell's platform)");
  cmd.add_option("--wrench", a->wrench, "external wrench fx,fy,fz,mx,my,mz [N, N·m] (default 0)");
  cmd.add_option("--step", a->step, "grid step [m] (default 0.1)");
  cmd.add_option("--without-cable", a->without, "remove (break) cable i, 1..8");
  cmd.add_option("--model", a->model, "points | pulleys (default: the cell's model)");
  cmd.add_option("--slice-axis", a->slice_axis, "x | y | z: axis across the image slices (default: smallest extent)");
  cmd.add_option("--out", a->out, "output file: .png, .svg, .ply or .json")->required();
  cmd.add_flag("--json", a->json, "print the summary as JSON");
  cmd.callback([a] { run(*a); });
}

const CommandRegistration registration{"workspace", "Wrench-feasible workspace analysis", &setup};

}  // namespace
}  // namespace cdpr::tools
