// What khepd takes from a world file (tools/sim/worlds/*.yaml, the format of
// tools/sim/include/khep/sim/world_io.hpp): the arena map, the start pose
// and the nest. khepd reads these keys itself (yaml-cpp) rather than linking
// the simulator's world library, so a real-robot run with --world needs no
// simulator code; keys khepd does not use (food, noise, ir, ...) are left to
// khep-sim.
//
//   map: maps/iar2016.yaml            ROS map_server YAML, relative to the world file
//   start: {x: 0.85, y: 0.28, theta: 1.5708}   metres, radians (map frame)
//   nest: {x: 0.85, y: 0.28, radius: 0.10}     metres (default: the start, 0.10)
//
// Loading throws ConfigError naming the file and the field (startup only).
#ifndef KHEP_HOST_APP_WORLD_INFO_HPP_
#define KHEP_HOST_APP_WORLD_INFO_HPP_

#include <string>

#include "khep/mapping/map_io.hpp"

namespace khep::app {

struct WorldInfo {
  std::string path;       // the world file; empty: no world
  std::string name;       // its name: key, else the file's stem
  bool has_map = false;
  mapping::MapImage map;  // the known arena map (when has_map)
  std::string map_path;
  double start_x_m = 0, start_y_m = 0, start_theta_rad = 0;
  double nest_x_m = 0, nest_y_m = 0, nest_radius_m = 0.10;
};

// Reads path. Throws ConfigError.
WorldInfo LoadWorldInfo(const std::string& path);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_WORLD_INFO_HPP_
