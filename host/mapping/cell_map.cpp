#include "khep/mapping/cell_map.hpp"

#include <cmath>
#include <string>

#include "khep/mapping/map_io.hpp"

namespace khep::mapping {

CellMap ToCellMap(const MapImage& m) {
  if (std::fabs(m.origin_yaw_rad) > 1e-9)
    throw MapError("ToCellMap: origin yaw " + std::to_string(m.origin_yaw_rad) +
                   " rad is not supported");
  const double res_um = m.resolution_m * 1e6;
  const long r = std::lround(res_um);
  if (r <= 0 || r > 100000000 || std::fabs(res_um - static_cast<double>(r)) > 1e-6 * res_um)
    throw MapError("ToCellMap: resolution " + std::to_string(m.resolution_m) +
                   " m is not a whole number of micrometres");
  if (std::fabs(m.origin_x_m) > 2000 || std::fabs(m.origin_y_m) > 2000)
    throw MapError("ToCellMap: origin beyond +-2000 m");
  if (m.width <= 0 || m.height <= 0 ||
      m.cells.size() != static_cast<size_t>(m.width) * static_cast<size_t>(m.height))
    throw MapError("ToCellMap: empty map or cells.size() != width * height");
  CellMap c;
  c.width = m.width;
  c.height = m.height;
  c.resolution_um = static_cast<int32_t>(r);
  c.origin_x_um = static_cast<int32_t>(std::lround(m.origin_x_m * 1e6));
  c.origin_y_um = static_cast<int32_t>(std::lround(m.origin_y_m * 1e6));
  c.cells = m.cells;
  return c;
}

}  // namespace khep::mapping
