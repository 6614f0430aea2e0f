// A world file's contents: the arena map, the start pose, the nest, the
// food lamps, and the robot the simulator puts in it (simulated_robot.hpp).
// Plain data; built by LoadWorld() (world_io.hpp) from a world YAML, or by a
// test directly. khep-sim and khepd read a world through the same code, so
// both accept and refuse the same files.
//
// Frames and units: map frame (REP 103: x right, y up, angles CCW from +x),
// metres and radians everywhere except where a name says otherwise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"
#include "khep/pose.hpp"
#include "khep/world/simulated_robot.hpp"

namespace khep::world {

// The nest: where the robot starts and must bring food back.
struct Nest {
  double x_m = 0;
  double y_m = 0;
  double radius_m = 0.10;
};

// A food source: a lamp on the floor (not an obstacle). Ambient readings
// fall as the robot gets close; "lamp reached" is logged when the robot's
// centre comes within reach_radius_m.
struct Lamp {
  double x_m = 0;
  double y_m = 0;
  double intensity = 1.0;        // 1.0 = the 50 W lamp of the rnr-sdk table
  double reach_radius_m = 0.10;  // event radius around the lamp
};

struct World {
  std::string path;      // the world file this came from (for messages)
  std::string name;      // "name:" or the file stem
  std::string map_path;  // resolved path of the map YAML
  mapping::MapImage map;
  Pose2 start;
  Nest nest;
  std::vector<Lamp> food;
  // The simulated robot (keys robot, noise, ir, ambient): the simulator's
  // business; khepd checks them with the rest of the file and uses none.
  RobotParams robot;
  SlipParams slip;
  IrParams ir;
  AmbientParams ambient;
  // Where the simulated robot came from: "" and "" for the world file's own
  // keys, else the robot file's name and path (LoadRobotFile).
  std::string robot_name;
  std::string robot_path;
  uint64_t seed = 1;  // noise.seed; --seed overrides it
};

// A World with all defaults, the given map and start pose (for tests).
World MakeWorld(const mapping::MapImage& map, const Pose2& start);

}  // namespace khep::world
