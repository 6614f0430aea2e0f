#include "khep/mapping/png_render.hpp"

#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "khep/io/atomic_file.hpp"

namespace khep::mapping {

uint8_t GreyForCell(uint8_t cell) {
  if (cell > 100) return 205;
  return static_cast<uint8_t>(255 - (cell * 255 + 50) / 100);
}

namespace {
[[noreturn]] void FailPng(const std::string& file, const std::string& what) {
  throw MapError(file + ": " + what);
}

// libpng reports errors through longjmp; keep this function free of objects
// with destructors.
bool EncodePng(FILE* f, int w, int h, png_bytep* rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}
}  // namespace

void WriteMapPng(const std::string& path, const MapImage& m, const std::vector<PngMark>& marks,
                 int scale) {
  if (m.width <= 0 || m.height <= 0 ||
      m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    FailPng(path, "map has no cells or cells.size() != width * height");
  if (scale < 1 || scale > 64) FailPng(path, "scale must be 1..64");
  const int w = m.width * scale, h = m.height * scale;
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  for (int py = 0; py < h; py++) {
    const int iy = m.height - 1 - py / scale;
    for (int px = 0; px < w; px++) {
      const uint8_t g = GreyForCell(m.cells[static_cast<size_t>(iy) * m.width + px / scale]);
      uint8_t* p = &rgb[(static_cast<size_t>(py) * w + px) * 3];
      p[0] = p[1] = p[2] = g;
    }
  }
  for (const PngMark& mk : marks) {
    // Mark centre in pixels (x right, y down).
    const double cx = (mk.x_m - m.origin_x_m) / m.resolution_m * scale;
    const double cy = h - (mk.y_m - m.origin_y_m) / m.resolution_m * scale;
    const int r = std::max(0, mk.radius_px);
    for (int dy = -r; dy <= r; dy++) {
      for (int dx = -r; dx <= r; dx++) {
        if (dx * dx + dy * dy > r * r) continue;
        const int px = static_cast<int>(std::floor(cx)) + dx;
        const int py = static_cast<int>(std::floor(cy)) + dy;
        if (px < 0 || py < 0 || px >= w || py >= h) continue;
        uint8_t* p = &rgb[(static_cast<size_t>(py) * w + px) * 3];
        p[0] = mk.r;
        p[1] = mk.g;
        p[2] = mk.b;
      }
    }
  }
  WriteRgbPng(path, w, h, rgb);
}

void WriteRgbPng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<size_t>(width) * static_cast<size_t>(height) * 3)
    FailPng(path, "picture has no pixels or rgb.size() != width * height * 3");
  // libpng reads the rows only; the const is libpng's API, not a write.
  uint8_t* base = const_cast<uint8_t*>(rgb.data());
  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (int y = 0; y < height; y++)
    rows[static_cast<size_t>(y)] = base + static_cast<size_t>(y) * width * 3;
  const io::IoError e = io::WriteFileAtomically(path, [width, height, &rows](std::FILE* f) {
    return EncodePng(f, width, height, rows.data());
  });
  if (!e.ok()) throw MapError(e.message + " (PNG)");
}

}  // namespace khep::mapping
