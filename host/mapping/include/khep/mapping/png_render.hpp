// PNG snapshots of a map, optionally with marks (poses, particles) on top.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"

namespace khep::mapping {

// A filled disc drawn over the map, in map-frame metres.
struct PngMark {
  double x_m = 0, y_m = 0;
  int radius_px = 1;  // 0 draws one pixel
  uint8_t r = 255, g = 0, b = 0;
};

// Grey level shown for a MapImage cell: 0..100 as white..black (occupancy
// probability), 255 and other values as map_saver's unknown grey 205.
uint8_t GreyForCell(uint8_t cell);

// Write m as an 8-bit RGB PNG (top row = the map's top), scaled up by
// `scale` pixels per cell (>= 1), with marks drawn in order. Atomic (temp
// file + rename). Throws MapError naming the file on failure.
void WriteMapPng(const std::string& path, const MapImage& m, const std::vector<PngMark>& marks = {},
                 int scale = 1);

// Write an 8-bit RGB picture of width x height pixels, rgb holding 3 bytes a
// pixel, top row first (the encoder WriteMapPng uses; same bytes for the same
// pixels). Atomic like WriteMapPng. Throws MapError naming the file.
void WriteRgbPng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace khep::mapping
