// What khepd takes from a world file (tools/sim/worlds/*.yaml, the format of
// khep/world/world_io.hpp): the arena map, the start pose, the nest and the food lamps. The
// file is read and checked by khep::world, the same code and rules as
// khep-sim's, so khepd refuses what the simulator refuses (no map, a nest or
// lamp inside a wall, an unknown key, ...). The simulated robot's keys
// (robot, noise, ir, ambient) are checked but WorldInfo carries none of
// them: they describe the simulated robot, not the one khepd drives.
//
// Loading throws ConfigError naming the file and the field (startup only).
#ifndef KHEP_HOST_APP_WORLD_INFO_HPP_
#define KHEP_HOST_APP_WORLD_INFO_HPP_

#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"

namespace khep::app {

struct WorldLamp {
  double x_m = 0, y_m = 0;  // a food lamp, map frame
};

struct WorldInfo {
  std::string path;       // the world file; empty: no world
  std::string name;       // its name: key, else the file's stem
  bool has_map = false;   // a world was loaded (every world file has a map)
  mapping::MapImage map;  // the known arena map (when has_map)
  std::string map_path;
  // map is the one khepd run --map named (map_file.hpp), not the world's.
  bool map_from_file = false;
  double start_x_m = 0, start_y_m = 0, start_theta_rad = 0;
  double nest_x_m = 0, nest_y_m = 0, nest_radius_m = 0.10;
  std::vector<WorldLamp> food;  // in the file's order (khep-sim's lamp index)
};

// Reads path. Throws ConfigError.
WorldInfo LoadWorldInfo(const std::string& path);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_WORLD_INFO_HPP_
