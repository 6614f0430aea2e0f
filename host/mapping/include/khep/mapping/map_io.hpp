// ROS map_server map files: a YAML description plus an 8-bit image.
//
// The YAML keys follow map_server (ROS 1 map_server and ROS 2 nav2_map_server
// agree on them):
//   image            image file, relative to the YAML's folder unless absolute;
//                    PGM (P5 binary or P2 ASCII, maxval <= 255) or PNG.
//   resolution       metres per cell, > 0.
//   origin           [x, y, yaw]: pose of the lower-left corner of the lower-left
//                    cell in the map frame (metres, radians).
//   negate           0/1 (or false/true): swap the meaning of black and white.
//   occupied_thresh  occupancy probability above which a cell is occupied.
//   free_thresh      occupancy probability below which a cell is free.
//   mode             trinary (default), scale or raw.
//
// Decoding of one pixel (colour images use the mean of R, G, B), as
// map_server does it:
//   v = pixel, or 255 - pixel when negate is set;
//   raw:     cell = v (0..255, no interpretation);
//   otherwise p = (255 - v) / 255 (white = free, black = occupied), then
//            p > occupied_thresh -> 100, p < free_thresh -> 0, else
//            trinary: 255 (unknown);
//            scale:   255 if the pixel's alpha < 255 (PNG), else
//                     1 + 98 (p - free_thresh) / (occupied_thresh - free_thresh)
//                     truncated (1..99), as ROS 1 map_server does.
// Omitted negate / occupied_thresh / free_thresh / mode take the map_saver
// values 0 / 0.65 / 0.196 / trinary; image, resolution and origin are required.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace khep::mapping {

// A ROS map_server map, decoded. Plain value type; copyable.
struct MapImage {
  int width = 0, height = 0;  // cells
  double resolution_m = 0;    // metres per cell
  // Pose of cell (0,0)'s lower-left corner in the map frame (metres, radians).
  double origin_x_m = 0, origin_y_m = 0, origin_yaw_rad = 0;
  // width*height, row-major, row 0 = BOTTOM row (map y up), so cell (ix, iy)
  // is cells[iy * width + ix]. Values: 0 free, 100 occupied, 255 unknown;
  // 1..99 only from mode scale, anything from mode raw.
  std::vector<uint8_t> cells;

  // Cell value at (ix, iy); 255 (unknown) outside the image.
  uint8_t at(int ix, int iy) const;
};

// Cell values used by MapImage.
constexpr uint8_t kMapFree = 0;
constexpr uint8_t kMapOccupied = 100;
constexpr uint8_t kMapUnknown = 255;

// Bad or missing map file or field. what() names the file and the field (or
// the image offset) that is wrong.
class MapError : public std::runtime_error {
  using runtime_error::runtime_error;
};

// Load a map_server YAML and the image it names. Throws MapError.
MapImage LoadMapYaml(const std::string& yaml_path);

// Save m as yaml_path plus a P5 PGM beside it (same stem, ".pgm"), the way
// map_saver writes: free (0) -> 254, occupied (100) -> 0, unknown -> 205;
// intermediate values 1..99 are thresholded with occupied_thresh 0.65 and
// free_thresh 0.196 (>= 65 occupied, <= 19 free, else unknown). The YAML says
// mode trinary, negate 0. Each file is written to a temporary file in the
// same folder and renamed over the target, so a reader never sees half a map.
// Throws MapError (invalid map or I/O failure).
void SaveMapYaml(const std::string& yaml_path, const MapImage& m);

// Decode an 8-bit image file into grey levels (row 0 = TOP row, as stored)
// and alpha (255 where the format has none). Exposed for tests and tools.
struct GreyImage {
  int width = 0, height = 0;
  std::vector<uint8_t> grey;   // width*height, mean of R, G, B for colour
  std::vector<uint8_t> alpha;  // width*height
};
GreyImage LoadImage8(const std::string& path);  // PGM P5/P2 or PNG; throws MapError

}  // namespace khep::mapping
