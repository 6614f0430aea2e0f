// The world and map files as their one reader resolves them, written as
// JSON, so that a program in another language (khep-eval, through
// `khep-sim --print-world` and `--print-map`) takes them from this loader
// instead of parsing the formats a second time.
//
// World (metres and radians, the map frame):
//   {"name": "iar2016", "path": "<as given>", "map_path": "<resolved>",
//    "start": {"x_m": .., "y_m": .., "theta_rad": ..},
//    "nest": {"x_m": .., "y_m": .., "radius_m": ..},
//    "food": [{"x_m": .., "y_m": .., "intensity": .., "reach_m": ..}, ...],
//    "robot": {"radius_m": .., "wheel_base_m": .., "name": "<robot file's, or "">",
//              "file": "<robot file, or "">",
//              "ir": {"cone_deg": .., "rays": N, "max_range_m": .., "curve_floor": N,
//                     "curve": [[distance_mm, raw], ...], "gain_sigma": ..,
//                     "floor_mean": .., "floor_sigma": .., "mult_noise": ..},
//              "slip": {"wheel_base_sigma": .., "wheel_scale_sigma": ..,
//                       "noise_m_per_sqrt_m": ..}},
//    "map": <map>}
// Map (map_server conventions: cell (ix, iy), row iy = 0 at the bottom):
//   {"path": "<yaml>", "width": W, "height": H, "resolution_m": ..,
//    "origin": [x_m, y_m, yaw_rad],
//    "cells_hex": "<2 hex digits a cell, row iy = 0 first>"}
// with the cell values of mapping::MapImage: 0 free, 100 occupied, 255
// unknown, 1..99 the shades of a "scale" map, any byte for a "raw" one.
// Numbers are printed with 17 significant digits, so they read back equal.
#pragma once

#include <ostream>
#include <string>

#include "khep/mapping/map_io.hpp"
#include "khep/world/world.hpp"

namespace khep::world {

void WriteWorldJson(std::ostream& out, const World& w);
// path: the map YAML it was read from (for messages).
void WriteMapJson(std::ostream& out, const mapping::MapImage& m, const std::string& path);

}  // namespace khep::world
