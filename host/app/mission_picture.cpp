#include "khep/app/mission_picture.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>

#include "khep/app/internal/bitmap_font.hpp"
#include "khep/app/localisability_files.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/io/atomic_file.hpp"
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/mapping/png_render.hpp"
#include "khep/pose.hpp"

namespace khep::app {
namespace {

// host/app/mission_palette.txt, built in by CMake.
constexpr const char* kPaletteText =
#include "mission_palette.inc"
    ;

constexpr double kPxPerM = 400;        // 4 px a centimetre
constexpr double kMaxMapPx = 1600;     // the main map's longest side at most
constexpr double kZoomPx = 300;        // the nest zoom's side
constexpr double kZoomHalfM = 0.125;   // metres from the nest centre to the zoom's edge
constexpr double kExtentSlackM = 0.5;  // how far tracks may widen a known map's extent
constexpr int kMargin = 12;
constexpr int kTextScale = 2;           // font pixels a glyph pixel
constexpr int kLineHeight = 20;         // one line of scale-2 text
constexpr double kLabelOffsetPx = 22;   // a drop-off's number from its marker
constexpr size_t kMaxTableRows = 12;    // drop-offs listed in the table
constexpr size_t kMaxLineBytes = 4096;  // longer lines of a read file are skipped

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};
constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kGrey{110, 110, 110};

struct Style {
  Rgb colour;
  std::optional<Rgb> fill;  // none: hollow
  std::string symbol;
  double width_px = 1;
  double size_px = 0;
  std::string legend;  // "-": not in the legend
};

Rgb ParseColour(const std::string& s) {
  Rgb c;
  if (s.size() == 7 && s[0] == '#') {
    const unsigned long v = std::strtoul(s.c_str() + 1, nullptr, 16);
    c.r = static_cast<uint8_t>(v >> 16);
    c.g = static_cast<uint8_t>(v >> 8);
    c.b = static_cast<uint8_t>(v);
  }
  return c;
}

class Palette {
 public:
  Palette() {
    std::istringstream in(kPaletteText);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream f(line);
      std::string key, colour, fill;
      Style s;
      if (!(f >> key >> colour >> fill >> s.symbol >> s.width_px >> s.size_px)) continue;
      s.colour = ParseColour(colour);
      if (fill != "none") s.fill = ParseColour(fill);
      std::getline(f >> std::ws, s.legend);
      styles_[key] = s;
    }
  }
  // A key the palette lacks is a programmer error; it draws black.
  const Style& operator[](const std::string& key) const {
    static const Style missing;
    auto it = styles_.find(key);
    return it == styles_.end() ? missing : it->second;
  }

 private:
  std::map<std::string, Style> styles_;
};

const Palette& ThePalette() {
  static const Palette p;
  return p;
}

std::string Hex(Rgb c) {
  char b[8];
  std::snprintf(b, sizeof(b), "#%02x%02x%02x", c.r, c.g, c.b);
  return b;
}

std::string Num(double v, const char* fmt = "%.2f") {
  char b[48];
  std::snprintf(b, sizeof(b), fmt, v);
  if (std::strcmp(b, "-0.00") == 0 || std::strcmp(b, "-0.0") == 0) return b + 1;
  return b;
}

// ---------------------------------------------------------------------------
// Painters: the same drawing calls become pixels or SVG elements. Pixel
// coordinates: x right, y down, (0, 0) the top-left corner of the picture.

struct Px {
  double x = 0, y = 0;
};
struct PxRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

class PainterInterface {
 public:
  virtual ~PainterInterface() = default;
  virtual void Begin(int width, int height) = 0;
  virtual void End() = 0;
  // Filled rectangles of one colour (map cells), as one element.
  virtual void Rects(const std::vector<PxRect>& rects, Rgb colour, const std::string& attrs) = 0;
  virtual void StrokeRect(const PxRect& r, Rgb colour, double width) = 0;
  virtual void Polyline(const std::vector<Px>& pts, Rgb colour, double width,
                        const std::string& attrs) = 0;
  virtual void Ring(Px centre, double radius, Rgb colour, double width,
                    const std::string& attrs) = 0;
  virtual void Polygon(const std::vector<Px>& pts, Rgb colour, std::optional<Rgb> fill,
                       double width) = 0;
  // Text whose top-left corner is at `at`, glyphs kGlyphAdvance * scale apart;
  // halo: a white rim a pixel wide around the glyphs, so a label stays
  // readable over the tracks.
  virtual void Text(Px at, const std::string& text, Rgb colour, int scale, bool halo) = 0;
  virtual void PushClip(const PxRect& r) = 0;
  virtual void PopClip() = 0;
  // A group of elements (SVG <g attrs>): a drop-off, the nest, a layer.
  virtual void BeginGroup(const std::string& attrs) = 0;
  virtual void EndGroup() = 0;
};

class RasterPainter final : public PainterInterface {
 public:
  RgbPicture picture;

  void Begin(int width, int height) override {
    picture.width = width;
    picture.height = height;
    picture.rgb.assign(static_cast<size_t>(width) * height * 3, 255);
    clips_.assign(1, Clip{0, 0, width, height});
  }
  void End() override {}
  void Rects(const std::vector<PxRect>& rects, Rgb c, const std::string&) override {
    for (const PxRect& r : rects) {
      const int x0 = static_cast<int>(std::lround(r.x0)), x1 = static_cast<int>(std::lround(r.x1));
      const int y0 = static_cast<int>(std::lround(r.y0)), y1 = static_cast<int>(std::lround(r.y1));
      for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) Set(x, y, c);
      }
    }
  }
  void StrokeRect(const PxRect& r, Rgb c, double width) override {
    const std::vector<Px> pts = {
        {r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}, {r.x0, r.y0}};
    Polyline(pts, c, width, "");
  }
  void Polyline(const std::vector<Px>& pts, Rgb c, double width, const std::string&) override {
    if (pts.size() == 1) Segment(pts[0], pts[0], c, width);
    for (size_t i = 1; i < pts.size(); i++) Segment(pts[i - 1], pts[i], c, width);
  }
  void Ring(Px o, double radius, Rgb c, double width, const std::string&) override {
    const double hw = width / 2, reach = radius + hw + 1;
    for (int y = static_cast<int>(std::floor(o.y - reach)); y <= o.y + reach; y++) {
      for (int x = static_cast<int>(std::floor(o.x - reach)); x <= o.x + reach; x++) {
        const double d = std::hypot(x + 0.5 - o.x, y + 0.5 - o.y);
        if (std::fabs(d - radius) <= hw) Set(x, y, c);
      }
    }
  }
  void Polygon(const std::vector<Px>& pts, Rgb c, std::optional<Rgb> fill, double width) override {
    if (pts.size() < 3) return;
    if (fill) {
      double x0 = pts[0].x, x1 = x0, y0 = pts[0].y, y1 = y0;
      for (const Px& p : pts) {
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
        y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      }
      for (int y = static_cast<int>(std::floor(y0)); y <= y1; y++) {
        for (int x = static_cast<int>(std::floor(x0)); x <= x1; x++) {
          if (Inside(pts, x + 0.5, y + 0.5)) Set(x, y, *fill);
        }
      }
    }
    std::vector<Px> ring = pts;
    ring.push_back(pts[0]);
    Polyline(ring, c, width, "");
  }
  void Text(Px at, const std::string& text, Rgb c, int scale, bool halo) override {
    if (halo) {
      for (int dy = -1; dy <= 1; dy++) {
        for (int dx = -1; dx <= 1; dx++) {
          if (dx || dy) Text({at.x + dx, at.y + dy}, text, kWhite, scale, false);
        }
      }
    }
    int x = static_cast<int>(std::lround(at.x));
    const int y = static_cast<int>(std::lround(at.y));
    for (char ch : text) {
      const uint8_t* rows = internal::GlyphRows(ch);
      for (int r = 0; r < internal::kGlyphHeight; r++) {
        for (int col = 0; col < internal::kGlyphWidth; col++) {
          if (!((rows[r] >> (internal::kGlyphWidth - 1 - col)) & 1)) continue;
          for (int dy = 0; dy < scale; dy++) {
            for (int dx = 0; dx < scale; dx++) Set(x + col * scale + dx, y + r * scale + dy, c);
          }
        }
      }
      x += internal::kGlyphAdvance * scale;
    }
  }
  void PushClip(const PxRect& r) override {
    const Clip& top = clips_.back();
    Clip c{std::max(top.x0, static_cast<int>(std::lround(r.x0))),
           std::max(top.y0, static_cast<int>(std::lround(r.y0))),
           std::min(top.x1, static_cast<int>(std::lround(r.x1))),
           std::min(top.y1, static_cast<int>(std::lround(r.y1)))};
    clips_.push_back(c);
  }
  void PopClip() override {
    if (clips_.size() > 1) clips_.pop_back();
  }
  void BeginGroup(const std::string&) override {}
  void EndGroup() override {}

 private:
  struct Clip {
    int x0, y0, x1, y1;  // [x0, x1) x [y0, y1)
  };
  std::vector<Clip> clips_;

  void Set(int x, int y, Rgb c) {
    const Clip& k = clips_.back();
    if (x < k.x0 || y < k.y0 || x >= k.x1 || y >= k.y1) return;
    uint8_t* p = &picture.rgb[(static_cast<size_t>(y) * picture.width + x) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  // Every pixel whose centre is within width/2 of the segment a-b.
  void Segment(Px a, Px b, Rgb c, double width) {
    const double hw = std::max(0.5, width / 2);
    const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
    const int x0 = static_cast<int>(std::floor(std::min(a.x, b.x) - hw));
    const int x1 = static_cast<int>(std::ceil(std::max(a.x, b.x) + hw));
    const int y0 = static_cast<int>(std::floor(std::min(a.y, b.y) - hw));
    const int y1 = static_cast<int>(std::ceil(std::max(a.y, b.y) + hw));
    for (int y = y0; y <= y1; y++) {
      for (int x = x0; x <= x1; x++) {
        const double px = x + 0.5 - a.x, py = y + 0.5 - a.y;
        double t = len2 > 0 ? (px * dx + py * dy) / len2 : 0;
        t = std::clamp(t, 0.0, 1.0);
        if (std::hypot(px - t * dx, py - t * dy) <= hw) Set(x, y, c);
      }
    }
  }
  static bool Inside(const std::vector<Px>& pts, double x, double y) {
    bool in = false;
    for (size_t i = 0, j = pts.size() - 1; i < pts.size(); j = i++) {
      if ((pts[i].y > y) != (pts[j].y > y) &&
          x < (pts[j].x - pts[i].x) * (y - pts[i].y) / (pts[j].y - pts[i].y) + pts[i].x)
        in = !in;
    }
    return in;
  }
};

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

class SvgPainter final : public PainterInterface {
 public:
  std::string text;

  void Begin(int width, int height) override {
    text += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    text += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) +
            "\" height=\"" + std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) +
            " " + std::to_string(height) +
            "\" font-family=\"DejaVu Sans Mono, monospace\">\n"
            "<rect x=\"0\" y=\"0\" width=\"" +
            std::to_string(width) + "\" height=\"" + std::to_string(height) +
            "\" fill=\"#ffffff\"/>\n";
  }
  void End() override { text += "</svg>\n"; }
  void Rects(const std::vector<PxRect>& rects, Rgb c, const std::string& attrs) override {
    if (rects.empty()) return;
    text += "<path" + Attrs(attrs) + " fill=\"" + Hex(c) + "\" d=\"";
    for (const PxRect& r : rects) {
      text += "M" + Num(r.x0) + " " + Num(r.y0) + "h" + Num(r.x1 - r.x0) + "v" + Num(r.y1 - r.y0) +
              "h" + Num(r.x0 - r.x1) + "z";
    }
    text += "\"/>\n";
  }
  void StrokeRect(const PxRect& r, Rgb c, double width) override {
    text += "<rect x=\"" + Num(r.x0) + "\" y=\"" + Num(r.y0) + "\" width=\"" + Num(r.x1 - r.x0) +
            "\" height=\"" + Num(r.y1 - r.y0) + "\" fill=\"none\" stroke=\"" + Hex(c) +
            "\" stroke-width=\"" + Num(width, "%.1f") + "\"/>\n";
  }
  void Polyline(const std::vector<Px>& pts, Rgb c, double width,
                const std::string& attrs) override {
    if (pts.empty()) return;
    text += "<polyline" + Attrs(attrs) + " fill=\"none\" stroke=\"" + Hex(c) +
            "\" stroke-width=\"" + Num(width, "%.1f") +
            "\" stroke-linejoin=\"round\" stroke-linecap=\"round\" points=\"";
    for (size_t i = 0; i < pts.size(); i++) {
      if (i) text += ' ';
      text += Num(pts[i].x) + "," + Num(pts[i].y);
    }
    text += "\"/>\n";
  }
  void Ring(Px o, double radius, Rgb c, double width, const std::string& attrs) override {
    text += "<circle" + Attrs(attrs) + " cx=\"" + Num(o.x) + "\" cy=\"" + Num(o.y) + "\" r=\"" +
            Num(radius) + "\" fill=\"none\" stroke=\"" + Hex(c) + "\" stroke-width=\"" +
            Num(width, "%.1f") + "\"/>\n";
  }
  void Polygon(const std::vector<Px>& pts, Rgb c, std::optional<Rgb> fill, double width) override {
    text += "<polygon fill=\"" + (fill ? Hex(*fill) : std::string("none")) + "\" stroke=\"" +
            Hex(c) + "\" stroke-width=\"" + Num(width, "%.1f") + "\" points=\"";
    for (size_t i = 0; i < pts.size(); i++) {
      if (i) text += ' ';
      text += Num(pts[i].x) + "," + Num(pts[i].y);
    }
    text += "\"/>\n";
  }
  void Text(Px at, const std::string& s, Rgb c, int scale, bool halo) override {
    // DejaVu Sans Mono advances 0.602 em: 10 px a scale step matches the
    // bitmap font's 6; the baseline sits at the bitmap's bottom row.
    text += "<text x=\"" + Num(at.x) + "\" y=\"" + Num(at.y + internal::kGlyphHeight * scale) +
            "\" font-size=\"" + std::to_string(10 * scale) + "\" fill=\"" + Hex(c) + "\"" +
            (halo ? " stroke=\"#ffffff\" stroke-width=\"3\" paint-order=\"stroke\"" : "") +
            " xml:space=\"preserve\">" + Escape(s) + "</text>\n";
  }
  void PushClip(const PxRect& r) override {
    const std::string id = "clip" + std::to_string(++clips_);
    text += "<clipPath id=\"" + id + "\"><rect x=\"" + Num(r.x0) + "\" y=\"" + Num(r.y0) +
            "\" width=\"" + Num(r.x1 - r.x0) + "\" height=\"" + Num(r.y1 - r.y0) +
            "\"/></clipPath>\n<g clip-path=\"url(#" + id + ")\">\n";
  }
  void PopClip() override { text += "</g>\n"; }
  void BeginGroup(const std::string& attrs) override { text += "<g" + Attrs(attrs) + ">\n"; }
  void EndGroup() override { text += "</g>\n"; }

 private:
  int clips_ = 0;
  static std::string Attrs(const std::string& a) { return a.empty() ? a : " " + a; }
};

// ---------------------------------------------------------------------------
// Drawing.

// Map frame to picture pixels for one panel.
struct View {
  double left_px = 0, top_px = 0;
  double px_per_m = kPxPerM;
  double x_min_m = 0, y_max_m = 0;
  double width_px = 0, height_px = 0;
  Px operator()(double x_m, double y_m) const {
    return {left_px + (x_m - x_min_m) * px_per_m, top_px + (y_max_m - y_m) * px_per_m};
  }
  PxRect rect() const { return {left_px, top_px, left_px + width_px, top_px + height_px}; }
};

struct Extent {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool set = false;
  void Add(double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    if (!set) {
      x0 = x1 = x;
      y0 = y1 = y;
      set = true;
      return;
    }
    x0 = std::min(x0, x), x1 = std::max(x1, x);
    y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  void AddMap(const mapping::MapImage& m) {
    Add(m.origin_x_m, m.origin_y_m);
    Add(m.origin_x_m + m.width * m.resolution_m, m.origin_y_m + m.height * m.resolution_m);
  }
};

Extent PictureExtent(const MissionPicture& p) {
  Extent e;
  if (p.known_map) e.AddMap(*p.known_map);
  const Extent map_only = e;
  if (!p.known_map && p.built_map) e.AddMap(*p.built_map);
  Extent things;
  for (const auto* track : {&p.estimate_track, &p.true_track}) {
    for (const PicturePoint& q : *track) things.Add(q.x_m, q.y_m);
  }
  if (p.has_nest) {
    things.Add(p.nest_x_m - p.nest_radius_m, p.nest_y_m - p.nest_radius_m);
    things.Add(p.nest_x_m + p.nest_radius_m, p.nest_y_m + p.nest_radius_m);
  }
  if (p.has_start) things.Add(p.start_x_m, p.start_y_m);
  for (const PictureLamp& l : p.lamps) things.Add(l.x_m, l.y_m);
  for (const PictureDropOff& d : p.drop_offs) things.Add(d.est_x_m, d.est_y_m);
  if (things.set) {
    if (map_only.set) {
      // A lost estimate may leave the arena: show a little of where it went,
      // never so much that the arena shrinks to nothing.
      things.x0 = std::max(things.x0, map_only.x0 - kExtentSlackM);
      things.y0 = std::max(things.y0, map_only.y0 - kExtentSlackM);
      things.x1 = std::min(things.x1, map_only.x1 + kExtentSlackM);
      things.y1 = std::min(things.y1, map_only.y1 + kExtentSlackM);
    } else {
      things.x0 -= 0.05, things.y0 -= 0.05, things.x1 += 0.05, things.y1 += 0.05;
    }
    e.Add(things.x0, things.y0);
    e.Add(things.x1, things.y1);
  }
  if (!e.set) {
    e.Add(-0.5, -0.5);
    e.Add(0.5, 0.5);
  }
  if (e.x1 - e.x0 < 0.2) e.x0 -= 0.1, e.x1 += 0.1;
  if (e.y1 - e.y0 < 0.2) e.y0 -= 0.1, e.y1 += 0.1;
  return e;
}

enum class CellKind { kFree, kOccupied, kUnknown };
CellKind KindOf(uint8_t v) {
  if (v <= 19) return CellKind::kFree;
  if (v >= 65 && v <= 100) return CellKind::kOccupied;
  return CellKind::kUnknown;
}

// The cells of one kind as row runs, in the view's pixels, only those that
// meet the view's rectangle.
std::vector<PxRect> CellRects(const mapping::MapImage& m, CellKind kind, const View& v) {
  std::vector<PxRect> out;
  if (m.width <= 0 || m.height <= 0 ||
      m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    return out;
  const PxRect box = v.rect();
  const double cell_px = m.resolution_m * v.px_per_m;
  for (int iy = 0; iy < m.height; iy++) {
    const double y_top = m.origin_y_m + (iy + 1) * m.resolution_m;
    const Px top = v(m.origin_x_m, y_top);
    if (top.y > box.y1 || top.y + cell_px < box.y0) continue;
    for (int ix = 0; ix < m.width;) {
      if (KindOf(m.cells[static_cast<size_t>(iy) * m.width + ix]) != kind) {
        ix++;
        continue;
      }
      int end = ix + 1;
      while (end < m.width && KindOf(m.cells[static_cast<size_t>(iy) * m.width + end]) == kind)
        end++;
      const Px a = v(m.origin_x_m + ix * m.resolution_m, y_top);
      const double x1 = a.x + (end - ix) * cell_px;
      if (x1 >= box.x0 && a.x <= box.x1) out.push_back({a.x, a.y, x1, a.y + cell_px});
      ix = end;
    }
  }
  return out;
}

// The cells holding exactly `value`, as CellRects gives them.
std::vector<PxRect> ValueRects(const mapping::MapImage& m, uint8_t value, const View& v) {
  mapping::MapImage k = m;
  for (uint8_t& c : k.cells) c = c == value ? 0 : 255;  // the wanted cells as free ones
  return CellRects(k, CellKind::kFree, v);
}

std::vector<Px> SymbolOutline(const std::string& symbol, Px c, double size, double heading_rad) {
  std::vector<Px> pts;
  const double r = size / 2;
  if (symbol == "star") {
    for (int k = 0; k < 10; k++) {
      const double a = -kPi / 2 + k * kPi / 5;
      const double rr = (k % 2) ? r * 0.45 : r;
      pts.push_back({c.x + rr * std::cos(a), c.y + rr * std::sin(a)});
    }
  } else if (symbol == "diamond") {
    pts = {{c.x, c.y - r}, {c.x + r, c.y}, {c.x, c.y + r}, {c.x - r, c.y}};
  } else if (symbol == "triangle") {
    // Pointing along the heading (map frame: CCW from +x; pixels: y down).
    for (double a : {0.0, 2.5, -2.5}) {
      const double rr = a == 0.0 ? r : r * 0.8;
      pts.push_back({c.x + rr * std::cos(heading_rad + a), c.y - rr * std::sin(heading_rad + a)});
    }
  }
  return pts;
}

// One symbol of a palette style at c (heading: the triangle's direction).
// halo: x and + get a white rim, so they show over tracks of their colour.
void DrawSymbol(PainterInterface* p, const Style& s, Px c, double heading_rad = kPi / 2,
                double ring_radius_px = 0, bool halo = false) {
  const double r = s.size_px / 2;
  if (halo && (s.symbol == "x" || s.symbol == "plus")) {
    Style rim = s;
    rim.colour = kWhite;
    rim.width_px = s.width_px + 3;
    DrawSymbol(p, rim, c, heading_rad, ring_radius_px, false);
  }
  if (s.symbol == "x") {
    p->Polyline({{c.x - r, c.y - r}, {c.x + r, c.y + r}}, s.colour, s.width_px, "");
    p->Polyline({{c.x - r, c.y + r}, {c.x + r, c.y - r}}, s.colour, s.width_px, "");
  } else if (s.symbol == "plus") {
    p->Polyline({{c.x - r, c.y}, {c.x + r, c.y}}, s.colour, s.width_px, "");
    p->Polyline({{c.x, c.y - r}, {c.x, c.y + r}}, s.colour, s.width_px, "");
  } else if (s.symbol == "circle") {
    p->Ring(c, ring_radius_px, s.colour, s.width_px, "");
  } else {
    p->Polygon(SymbolOutline(s.symbol, c, s.size_px, heading_rad), s.colour, s.fill, s.width_px);
  }
}

std::string DataM(const char* name, double v) {
  return std::string(" data-") + name + "=\"" + Num(v, "%.4f") + "\"";
}

double TrueNestErrorM(const MissionPicture& p, const PictureDropOff& d) {
  return std::hypot(d.true_x_m - p.nest_x_m, d.true_y_m - p.nest_y_m);
}

// The error a drop-off is judged by: the true distance to the nest centre
// when the simulator's pose is known, else khepd's own estimate of it.
double DropOffErrorM(const MissionPicture& p, const PictureDropOff& d) {
  return d.has_truth ? TrueNestErrorM(p, d) : d.est_nest_error_m;
}

std::vector<Px> TrackPx(const std::vector<PicturePoint>& t, const View& v) {
  std::vector<Px> out;
  out.reserve(t.size());
  for (const PicturePoint& q : t) out.push_back(v(q.x_m, q.y_m));
  return out;
}

// The map and everything on it, in view v. main: the main map (elements
// carry ids and metre coordinates), else the nest zoom.
void DrawLayers(PainterInterface* p, const MissionPicture& pic, const View& v, bool main) {
  const Palette& pal = ThePalette();
  auto id = [main](const std::string& name) {
    return main ? "id=\"" + name + "\"" : "class=\"" + name + "\"";
  };
  p->PushClip(v.rect());
  p->Rects({v.rect()}, pal["unknown"].colour, id("unknown"));
  if (pic.known_map) {
    p->Rects(CellRects(*pic.known_map, CellKind::kFree, v), pal["free"].colour, id("free"));
  } else if (pic.built_map) {
    p->Rects(CellRects(*pic.built_map, CellKind::kFree, v), pal["free"].colour, id("free"));
  }
  if (pic.sight) {
    p->Rects(ValueRects(*pic.sight, 1, v), pal["sight_wall"].colour, id("sight_wall"));
    p->Rects(ValueRects(*pic.sight, 2, v), pal["sight_pinned"].colour, id("sight_pinned"));
  }
  if (pic.built_map) {
    p->Rects(CellRects(*pic.built_map, CellKind::kOccupied, v), pal["built_wall"].colour,
             id("built_wall"));
  }
  if (pic.known_map) {
    p->Rects(CellRects(*pic.known_map, CellKind::kOccupied, v), pal["wall"].colour, id("wall"));
  }
  if (pic.has_nest) {
    const Style& s = pal["nest"];
    p->BeginGroup(id("nest") + DataM("x-m", pic.nest_x_m) + DataM("y-m", pic.nest_y_m) +
                  DataM("radius-m", pic.nest_radius_m));
    const Px c = v(pic.nest_x_m, pic.nest_y_m);
    p->Ring(c, pic.nest_radius_m * v.px_per_m, s.colour, s.width_px, "");
    p->Polyline({{c.x - 4, c.y}, {c.x + 4, c.y}}, s.colour, 1, "");
    p->Polyline({{c.x, c.y - 4}, {c.x, c.y + 4}}, s.colour, 1, "");
    p->EndGroup();
  }
  for (const PictureLamp& l : pic.lamps) {
    const Style& s = pal[l.picked_up ? "lamp_picked" : "lamp"];
    p->BeginGroup(std::string("class=\"") + (l.picked_up ? "lamp_picked" : "lamp") + "\"" +
                  DataM("x-m", l.x_m) + DataM("y-m", l.y_m));
    DrawSymbol(p, s, v(l.x_m, l.y_m));
    p->EndGroup();
  }
  for (const PictureSite& f : pic.sites) {
    const Style& s = pal[f.collected ? "site_collected" : "site"];
    p->BeginGroup(std::string("class=\"") + (f.collected ? "site_collected" : "site") + "\"" +
                  DataM("x-m", f.x_m) + DataM("y-m", f.y_m));
    DrawSymbol(p, s, v(f.x_m, f.y_m));
    p->EndGroup();
    if (f.landmark) {
      const Style& ls = pal["landmark"];
      p->BeginGroup(std::string("class=\"landmark\"") + DataM("x-m", f.landmark_x_m) +
                    DataM("y-m", f.landmark_y_m) + DataM("sd-m", f.landmark_sd_m));
      const double r_m = std::max(2 * f.landmark_sd_m, 0.01);
      p->Ring(v(f.landmark_x_m, f.landmark_y_m), r_m * v.px_per_m, ls.colour, ls.width_px, "");
      p->EndGroup();
    }
  }
  if (!pic.true_track.empty()) {
    const Style& s = pal["true_track"];
    p->Polyline(TrackPx(pic.true_track, v), s.colour, s.width_px, id("true_track"));
  }
  if (!pic.estimate_track.empty()) {
    const Style& s = pal["estimate_track"];
    p->Polyline(TrackPx(pic.estimate_track, v), s.colour, s.width_px, id("estimate_track"));
  }
  if (pic.has_start) {
    p->BeginGroup(id("start") + DataM("x-m", pic.start_x_m) + DataM("y-m", pic.start_y_m) +
                  DataM("theta-rad", pic.start_theta_rad));
    DrawSymbol(p, pal["start"], v(pic.start_x_m, pic.start_y_m), pic.start_theta_rad);
    p->EndGroup();
  }
  const double zoom_r = kZoomHalfM;
  for (size_t i = 0; i < pic.drop_offs.size(); i++) {
    const PictureDropOff& d = pic.drop_offs[i];
    std::string attrs = "class=\"dropoff\" data-n=\"" + std::to_string(i + 1) + "\"" +
                        DataM("t-s", d.t_s) + DataM("est-x-m", d.est_x_m) +
                        DataM("est-y-m", d.est_y_m);
    if (d.has_truth) attrs += DataM("true-x-m", d.true_x_m) + DataM("true-y-m", d.true_y_m);
    attrs += " data-error-mm=\"" + Num(DropOffErrorM(pic, d) * 1e3, "%.1f") + "\"";
    p->BeginGroup(attrs);
    const Px e = v(d.est_x_m, d.est_y_m);
    Px label_at = e;
    if (d.has_truth) {
      const Px t = v(d.true_x_m, d.true_y_m);
      p->Polyline({e, t}, kGrey, 1, "");
      DrawSymbol(p, pal["dropoff_true"], t, kPi / 2, 0, true);
      label_at = t;
    }
    DrawSymbol(p, pal["dropoff_est"], e, kPi / 2, 0, true);
    // Numbers in the zoom; on the main map only for drop-offs outside it.
    const bool in_zoom = pic.has_nest && std::fabs(d.est_x_m - pic.nest_x_m) < zoom_r &&
                         std::fabs(d.est_y_m - pic.nest_y_m) < zoom_r;
    if (!main || !in_zoom) {
      // Around the marker in eight directions by number, so that close
      // drop-offs' numbers do not all fall on one place.
      const double a = static_cast<double>(i % 8) * kPi / 4 + kPi / 8;
      const std::string n = std::to_string(i + 1);
      const double w = static_cast<double>(n.size()) * internal::kGlyphAdvance * kTextScale;
      p->Text({label_at.x + kLabelOffsetPx * std::cos(a) - w / 2,
               label_at.y - kLabelOffsetPx * std::sin(a) - internal::kGlyphHeight},
              n, kBlack, kTextScale, true);
    }
    p->EndGroup();
  }
  p->PopClip();
  p->StrokeRect(v.rect(), kBlack, 1);
}

// 0.05 m, 0.1 m, 0.25 m, 0.5 m, 1 m ...: the largest at most max_m.
double NiceLength(double max_m) {
  static const double kSteps[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10, 20, 50};
  double best = kSteps[0];
  for (double s : kSteps) {
    if (s <= max_m) best = s;
  }
  return best;
}

void DrawScaleBar(PainterInterface* p, Px at, double px_per_m, double max_px) {
  const double len_m = NiceLength(max_px / px_per_m);
  const double len_px = len_m * px_per_m;
  p->BeginGroup("class=\"scale_bar\"" + DataM("length-m", len_m));
  p->Rects({{at.x, at.y + 6, at.x + len_px, at.y + 10}}, kBlack, "");
  for (double x : {at.x, at.x + len_px / 2, at.x + len_px}) {
    p->Polyline({{x, at.y + 2}, {x, at.y + 14}}, kBlack, 1.5, "");
  }
  std::string label = Num(len_m, "%g") + " m";
  p->Text({at.x + len_px + 8, at.y + 1}, label, kBlack, kTextScale, false);
  p->EndGroup();
}

// The palette keys of the layers drawn, in palette order: the legend's entries.
std::vector<std::string> LegendKeys(const MissionPicture& pic) {
  bool lamp = false, lamp_picked = false, site = false, site_collected = false;
  for (const PictureLamp& l : pic.lamps) (l.picked_up ? lamp_picked : lamp) = true;
  bool landmark = false;
  for (const PictureSite& s : pic.sites) {
    (s.collected ? site_collected : site) = true;
    landmark = landmark || s.landmark;
  }
  bool truth_at_drop = false;
  for (const PictureDropOff& d : pic.drop_offs) truth_at_drop |= d.has_truth;
  const std::vector<std::pair<const char*, bool>> layers = {
      {"wall", pic.known_map.has_value()},
      {"sight_wall", pic.sight.has_value()},
      {"sight_pinned", pic.sight.has_value()},
      {"built_wall", pic.built_map.has_value()},
      {"nest", pic.has_nest},
      {"lamp", lamp},
      {"lamp_picked", lamp_picked},
      {"site", site},
      {"site_collected", site_collected},
      {"landmark", landmark},
      {"true_track", !pic.true_track.empty()},
      {"estimate_track", !pic.estimate_track.empty()},
      {"start", pic.has_start},
      {"dropoff_true", truth_at_drop},
      {"dropoff_est", !pic.drop_offs.empty()},
  };
  std::vector<std::string> keys;
  for (const auto& [key, shown] : layers) {
    if (shown && ThePalette()[key].legend != "-") keys.push_back(key);
  }
  return keys;
}

void DrawLegend(PainterInterface* p, const std::vector<std::string>& keys, Px at) {
  const Palette& pal = ThePalette();
  p->BeginGroup("id=\"legend\"");
  double y = at.y;
  for (const std::string& key : keys) {
    const Style& s = pal[key];
    const Px c{at.x + 14, y + 7};
    if (s.symbol == "cells") {
      p->Rects({{at.x + 2, y, at.x + 26, y + 14}}, s.colour, "");
    } else if (s.symbol == "line") {
      p->Polyline({{at.x + 2, c.y}, {at.x + 26, c.y}}, s.colour, s.width_px, "");
    } else {
      DrawSymbol(p, s, c, kPi / 2, 7);
    }
    p->Text({at.x + 36, y}, s.legend, kBlack, kTextScale, false);
    y += kLineHeight;
  }
  p->EndGroup();
}

std::string TitleLine(const MissionPicture& p) {
  std::string t = p.world.empty() ? std::string("khepd run (no world)") : p.world;
  t += ": " + p.mode;
  if (!p.seed.empty()) t += ", seed " + p.seed;
  t += ", " + Num(p.mission_time_s, "%.1f") + " s mission time";
  return t;
}

std::string SubtitleLine(const MissionPicture& p) {
  if (!p.has_mission) return p.has_truth ? "no mission; true track from khep-sim" : "no mission";
  const size_t n = p.drop_offs.size();
  size_t within = 0;
  bool truth = n > 0;
  for (const PictureDropOff& d : p.drop_offs) {
    truth &= d.has_truth;
    if (DropOffErrorM(p, d) <= p.nest_radius_m) within++;
  }
  std::string s = std::to_string(n) + (n == 1 ? " drop-off" : " drop-offs");
  if (n) {
    s += ", " + std::to_string(within) + " within " + Num(p.nest_radius_m * 100, "%g") +
         " cm of the nest" + (truth ? " (true)" : " (khepd's estimate)");
  }
  s += ", " + std::to_string(p.food_delivered) + " food delivered (khepd)";
  return s;
}

// The drop-offs' errors, below the nest zoom.
void DrawTable(PainterInterface* p, const MissionPicture& pic, Px at) {
  if (pic.drop_offs.empty()) return;
  p->BeginGroup("id=\"dropoff_table\"");
  bool truth = false;
  for (const PictureDropOff& d : pic.drop_offs) truth |= d.has_truth;
  p->Text(at, truth ? "drop-offs: nest error, mm" : "drop-offs: khepd's nest error", kBlack,
          kTextScale, false);
  p->Text({at.x, at.y + kLineHeight}, truth ? " n  time s   true  khepd" : " n  time s     mm",
          kGrey, kTextScale, false);
  double y = at.y + 2 * kLineHeight;
  for (size_t i = 0; i < pic.drop_offs.size() && i < kMaxTableRows; i++) {
    const PictureDropOff& d = pic.drop_offs[i];
    char b[96];
    if (truth) {
      const std::string t = d.has_truth ? Num(TrueNestErrorM(pic, d) * 1e3, "%.1f") : "-";
      std::snprintf(b, sizeof(b), "%2zu %7.1f %6s %6.1f", i + 1, d.t_s, t.c_str(),
                    d.est_nest_error_m * 1e3);
    } else {
      std::snprintf(b, sizeof(b), "%2zu %7.1f %8.1f", i + 1, d.t_s, d.est_nest_error_m * 1e3);
    }
    const bool miss = DropOffErrorM(pic, d) > pic.nest_radius_m;
    p->Text({at.x, y}, b, miss ? ThePalette()["dropoff_est"].colour : kBlack, kTextScale, false);
    y += kLineHeight;
  }
  if (pic.drop_offs.size() > kMaxTableRows) {
    p->Text({at.x, y},
            "and " + std::to_string(pic.drop_offs.size() - kMaxTableRows) + " more (summary.json)",
            kBlack, kTextScale, false);
  }
  p->EndGroup();
}

double TextWidthPx(const std::string& s) {
  return static_cast<double>(s.size()) * internal::kGlyphAdvance * kTextScale;
}

void Draw(PainterInterface* p, const MissionPicture& pic) {
  const Extent e = PictureExtent(pic);
  View map;
  map.px_per_m = kPxPerM;
  const double longest_m = std::max(e.x1 - e.x0, e.y1 - e.y0);
  if (longest_m * map.px_per_m > kMaxMapPx) map.px_per_m = kMaxMapPx / longest_m;
  map.x_min_m = e.x0;
  map.y_max_m = e.y1;
  map.width_px = std::ceil((e.x1 - e.x0) * map.px_per_m);
  map.height_px = std::ceil((e.y1 - e.y0) * map.px_per_m);
  map.left_px = kMargin;
  map.top_px = kMargin + 2 * kLineHeight + 8;

  const double panel_x = map.left_px + map.width_px + 2 * kMargin;
  const double legend_top = map.top_px;
  const std::vector<std::string> legend = LegendKeys(pic);
  const double legend_bottom = legend_top + kLineHeight * static_cast<double>(legend.size());

  View zoom;
  zoom.left_px = panel_x;
  zoom.top_px = legend_bottom + kMargin + kLineHeight;
  zoom.width_px = zoom.height_px = kZoomPx;
  const double half_m = std::max(kZoomHalfM, pic.nest_radius_m * 1.25);
  zoom.px_per_m = kZoomPx / (2 * half_m);
  zoom.x_min_m = pic.nest_x_m - half_m;
  zoom.y_max_m = pic.nest_y_m + half_m;

  double right_bottom = legend_bottom;
  if (pic.has_nest) {
    right_bottom = zoom.top_px + zoom.height_px + 40;
    right_bottom += pic.drop_offs.empty()
                        ? 0
                        : kLineHeight * (2 + std::min(pic.drop_offs.size(), kMaxTableRows) +
                                         (pic.drop_offs.size() > kMaxTableRows ? 1 : 0));
  }
  const double left_bottom = map.top_px + map.height_px + 40;
  // Wide enough for the zoom, the legend's names and the title lines.
  double panel_px = kZoomPx;
  const Palette& pal = ThePalette();
  for (const std::string& key : legend)
    panel_px = std::max(panel_px, 36 + TextWidthPx(pal[key].legend));
  const double title_px =
      std::max(TextWidthPx(TitleLine(pic)), TextWidthPx(SubtitleLine(pic))) + 2 * kMargin;
  const int width = static_cast<int>(std::max(panel_x + panel_px + kMargin, title_px));
  const int height = static_cast<int>(std::max(left_bottom, right_bottom) + kMargin);

  p->Begin(width, height);
  p->Text({kMargin, kMargin}, TitleLine(pic), kBlack, kTextScale, false);
  p->Text({kMargin, kMargin + kLineHeight}, SubtitleLine(pic), kGrey, kTextScale, false);
  p->BeginGroup("id=\"map\" data-px-per-m=\"" + Num(map.px_per_m, "%.3f") + "\" data-left-px=\"" +
                Num(map.left_px) + "\" data-top-px=\"" + Num(map.top_px) + "\"" +
                DataM("x-min-m", map.x_min_m) + DataM("y-max-m", map.y_max_m));
  DrawLayers(p, pic, map, true);
  p->EndGroup();
  DrawScaleBar(p, {map.left_px, map.top_px + map.height_px + 10}, map.px_per_m, map.width_px / 3);
  DrawLegend(p, legend, {panel_x, legend_top});
  if (pic.has_nest) {
    p->Text({zoom.left_px, zoom.top_px - kLineHeight},
            "nest, " + Num(zoom.px_per_m / map.px_per_m, "%.0f") + "x", kBlack, kTextScale, false);
    p->BeginGroup("id=\"nest_zoom\" data-px-per-m=\"" + Num(zoom.px_per_m, "%.3f") + "\"");
    DrawLayers(p, pic, zoom, false);
    p->EndGroup();
    DrawScaleBar(p, {zoom.left_px, zoom.top_px + zoom.height_px + 8}, zoom.px_per_m,
                 zoom.width_px / 3);
    DrawTable(p, pic, {zoom.left_px, zoom.top_px + zoom.height_px + 40});
  }
  p->End();
}

// ---------------------------------------------------------------------------
// Reading a run folder.

// Calls f(line) for each line of a regular file that is not a comment, up
// to the file's size when it was opened, skipping lines over kMaxLineBytes:
// memory stays bounded whatever the file holds, and a device in a file's
// place (/dev/full, /dev/zero: endless bytes) is refused, not read for
// ever. False, with *why, when the file cannot be opened or is not one.
template <typename F>
bool ForEachLine(const std::string& path, F f, std::string* why = nullptr) {
  std::string ignored;
  std::string& reason = why ? *why : ignored;
  std::FILE* in = std::fopen(path.c_str(), "rb");
  if (!in) {
    reason = std::strerror(errno);
    return false;
  }
  struct stat st;
  if (::fstat(fileno(in), &st) != 0 || !S_ISREG(st.st_mode)) {
    reason = "not a regular file";
    std::fclose(in);
    return false;
  }
  uint64_t left = static_cast<uint64_t>(st.st_size);
  std::string line;
  bool too_long = false;
  char buf[4096];
  while (left > 0) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(sizeof(buf), left));
    const size_t n = std::fread(buf, 1, want, in);
    if (n == 0) break;
    left -= n;
    for (size_t i = 0; i < n; i++) {
      if (buf[i] != '\n') {
        if (line.size() < kMaxLineBytes) {
          line += buf[i];
        } else {
          too_long = true;
        }
        continue;
      }
      if (!too_long && !line.empty() && line[0] != '#') f(line);
      line.clear();
      too_long = false;
    }
  }
  // A last line without its newline is a torn write: left out.
  std::fclose(in);
  return true;
}

std::string FirstYamlScalar(const std::string& path, const std::string& key) {
  std::string value;
  ForEachLine(path, [&](const std::string& line) {
    if (value.empty() && line.compare(0, key.size() + 2, key + ": ") == 0)
      value = line.substr(key.size() + 2);
  });
  return value;
}

}  // namespace

void PictureTrack::Add(double x_m, double y_m) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m)) return;
  newest_ = {x_m, y_m};
  newest_pending_ = true;
  if (!kept_.empty() && std::hypot(x_m - kept_.back().x_m, y_m - kept_.back().y_m) < step_m_)
    return;
  kept_.push_back(newest_);
  newest_pending_ = false;
  if (kept_.size() >= kMaxPoints) {
    size_t n = 0;
    for (size_t i = 0; i < kept_.size(); i += 2) kept_[n++] = kept_[i];
    kept_.resize(n);
    step_m_ *= 2;
  }
}

std::vector<PicturePoint> PictureTrack::Points() const {
  std::vector<PicturePoint> out = kept_;
  if (newest_pending_) out.push_back(newest_);
  return out;
}

MissionPicture GatherMissionPicture(const Pipeline& pipeline, const Pipeline& mapper,
                                    const PictureSources& sources,
                                    std::vector<std::string>* notes) {
  MissionPicture pic;
  const WorldInfo& w = pipeline.world();
  const Config& c = pipeline.config();
  pic.world = w.path.empty() ? std::string() : w.name;
  pic.mode = std::string(NavModeName(c.nav_mode)) + ", start " + StartKindName(c.start);
  pic.mission_time_s = static_cast<double>(pipeline.mission_t_ms()) / 1000.0;
  if (w.has_map) pic.known_map = w.map;
  if (const localisation::Localisability* layer = pipeline.localisability())
    pic.sight = SightClasses(*layer);
  if (const mapping::OccupancyGrid* g = mapper.grid(); g && !g->KnownBounds().empty())
    pic.built_map = g->ToMapImage(mapping::OccupancyGrid::ImageOptions());
  if (!w.path.empty()) {
    pic.has_start = true;
    pic.start_x_m = w.start_x_m;
    pic.start_y_m = w.start_y_m;
    pic.start_theta_rad = w.start_theta_rad;
    pic.has_nest = true;
    pic.nest_x_m = w.nest_x_m;
    pic.nest_y_m = w.nest_y_m;
    pic.nest_radius_m = w.nest_radius_m;
    for (const WorldLamp& l : w.food) pic.lamps.push_back({l.x_m, l.y_m, false});
  }
  if (const task::Mission* m = pipeline.mission()) {
    pic.has_mission = true;
    pic.food_delivered = m->counters().food_delivered;
    for (const task::FoodSite& s : m->food().all())
      pic.sites.push_back({s.position.x_m, s.position.y_m, s.pickups > 0, s.landmark_ready,
                           s.landmark.x_m, s.landmark.y_m, s.landmark_sd_m});
  }
  for (const DropOffRecord& d : pipeline.drop_offs()) {
    PictureDropOff p;
    p.t_s = static_cast<double>(d.t_ms) / 1000.0;
    p.est_x_m = d.est_x_m;
    p.est_y_m = d.est_y_m;
    p.est_nest_error_m = d.est_nest_distance_m;
    pic.drop_offs.push_back(p);
  }

  auto read_track = [](const std::string& path, PictureTrack* track,
                       std::vector<PictureDropOff>* drops, std::string* why) {
    // TUM lines "t x y z qx qy qz qw"; a drop-off's true pose is the one
    // nearest its time (drop-offs are in time order).
    size_t next = 0;
    double prev_t = 0, prev_x = 0, prev_y = 0;
    bool have_prev = false;
    return ForEachLine(
        path,
        [&](const std::string& line) {
          double t, x, y;
          if (std::sscanf(line.c_str(), "%lf %lf %lf", &t, &x, &y) != 3) return;
          track->Add(x, y);
          if (!drops) return;
          while (next < drops->size() && (*drops)[next].t_s <= t) {
            PictureDropOff& d = (*drops)[next++];
            const bool use_prev = have_prev && d.t_s - prev_t <= t - d.t_s;
            d.has_truth = true;
            d.true_x_m = use_prev ? prev_x : x;
            d.true_y_m = use_prev ? prev_y : y;
          }
          prev_t = t, prev_x = x, prev_y = y;
          have_prev = true;
        },
        why);
  };
  PictureTrack estimate;
  std::string why;
  if (!sources.estimate_tum.empty() && !read_track(sources.estimate_tum, &estimate, nullptr, &why))
    notes->push_back(sources.estimate_tum + ": cannot read: " + why + " (no estimated track)");
  pic.estimate_track = estimate.Points();

  if (!sources.sim_dir.empty()) {
    const std::string truth_path = sources.sim_dir + "/trajectory.tum";
    PictureTrack truth;
    if (!read_track(truth_path, &truth, &pic.drop_offs, &why)) {
      notes->push_back(truth_path + ": cannot read: " + why + " (no true track)");
    } else {
      pic.has_truth = true;
      pic.true_track = truth.Points();
    }
    ForEachLine(sources.sim_dir + "/events.log", [&](const std::string& line) {
      double t;
      char kind[16];
      unsigned index;
      if (std::sscanf(line.c_str(), "%lf %15s index=%u", &t, kind, &index) == 3 &&
          std::strcmp(kind, "pickup") == 0 && index < pic.lamps.size())
        pic.lamps[index].picked_up = true;
    });
    pic.seed = FirstYamlScalar(sources.sim_dir + "/params.yaml", "seed");
  }
  return pic;
}

std::string MissionSvg(const MissionPicture& picture) {
  SvgPainter p;
  Draw(&p, picture);
  return p.text;
}

RgbPicture MissionRaster(const MissionPicture& picture) {
  RasterPainter p;
  Draw(&p, picture);
  return std::move(p.picture);
}

bool WriteMissionPicture(const std::string& dir, const MissionPicture& picture,
                         std::string* error) {
  const RgbPicture raster = MissionRaster(picture);
  try {
    mapping::WriteRgbPng(dir + "/mission.png", raster.width, raster.height, raster.rgb);
  } catch (const mapping::MapError& e) {
    *error = e.what();
    return false;
  }
  const io::IoError e = io::WriteFileAtomically(dir + "/mission.svg", MissionSvg(picture));
  if (!e.ok()) {
    *error = e.message;
    return false;
  }
  return true;
}

}  // namespace khep::app
