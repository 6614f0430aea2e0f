// An integer-only view of a map for fixed-point consumers (the localiser's
// ray tables, the m68k bit-exactness build): the MapImage cells with the
// geometry in whole micrometres. Plain value type.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace khep::mapping {

struct MapImage;

struct CellMap {
  int32_t width = 0, height = 0;  // cells
  int32_t resolution_um = 0;      // cell edge, micrometres, > 0
  // Map-frame position of the lower-left corner of cell (0, 0), micrometres.
  int32_t origin_x_um = 0, origin_y_um = 0;
  // width*height, row 0 = bottom row, MapImage values: 0 free, 100
  // occupied, 255 unknown, 1..99 scaled occupancy.
  std::vector<uint8_t> cells;

  uint8_t at(int32_t ix, int32_t iy) const {
    if (ix < 0 || iy < 0 || ix >= width || iy >= height) return 255;
    return cells[static_cast<std::size_t>(iy) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(ix)];
  }
};

// MapImage -> CellMap. Throws MapError for a rotated origin (yaw != 0), a
// resolution that is not a whole number of micrometres (within 1 ppm), or
// an origin beyond +-2000 m. Host only (it reads the MapImage's metres).
CellMap ToCellMap(const MapImage& m);

}  // namespace khep::mapping
