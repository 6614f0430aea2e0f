// Loading a world file (YAML, beside a map_server map): the one reader of
// the format, linked by khep-sim, khepd (app/world_info), khep-eval and the
// tests, so all of them accept and refuse the same files.
//
// Format (metres, radians unless the key says otherwise; only map, start
// and nest are required; any other key is an error, so typos are caught):
//
//   name: iar2016                               # optional, default: file stem
//   map: maps/iar2016.yaml                      # map_server YAML, relative to this file
//   start: {x: 0.85, y: 0.28, theta: 1.5708}    # map frame
//   nest:  {x: 0.85, y: 0.28, radius: 0.10}
//   food:                                       # lamps (not obstacles)
//     - {x: 1.40, y: 0.75, intensity: 1.0, reach: 0.10}
//   robot: {wheel_base: 0.053, mm_per_pulse: 0.08, radius: 0.035, speed_tau: 0.03}
//   noise:                                      # all optional, defaults in world.hpp
//     seed: 1
//     wheel_base_sigma: 0.02    wheel_scale_sigma: 0.01      # systematic, drawn
//     wheel_base_error: 0.01    left_scale_error: 0.0  right_scale_error: 0.0  # fixed instead
//     slip: 0.003               # random slip, m per sqrt(m) of wheel travel
//     ir_gain_sigma: 0.15  ir_floor_mean: 80  ir_floor_sigma: 40
//     ir_mult: 0.10        ir_floor_noise: 5
//     ir_gains: [1, 1, ...]  ir_floors: [80, 80, ...]   # 8 each: fixed instead of drawn
//     ambient_mult: 0.03   ambient_add: 2
//   ir: {cone_deg: 30, rays: 5, max_range: 0.12, saturation: 1023,
//        poses: [[15, 27, 63], ...],           # 8 x [x_mm, y_mm, deg], robot frame
//        curve: [[0, 1529], [8, 1023], ...],   # white wall: [distance_mm, raw], >= 2,
//        curve_floor: 80}                      #   distances up, raw down, raw 0..2000
//   ambient: {dark_min: 450, dark_max: 520, bright: 50, occlusion: 0.3}
//
// Errors name the file, the field and the problem, e.g.
//   "worlds/box.yaml: field 'start.theta': expected a number, got 'north'".
#pragma once

#include <stdexcept>
#include <string>

#include "khep/world/world.hpp"

namespace khep::world {

class WorldError : public std::runtime_error {
  using runtime_error::runtime_error;
};

// Load and check a world file and its map. Throws WorldError on a missing
// or mistyped key, an unreadable map, a value out of range, or a start pose,
// nest or lamp inside a wall.
World LoadWorld(const std::string& path);

// Load and check a robot file (YAML, e.g. tools/sim/robots/curve2.yaml) and
// make it w's simulated robot: a robot unlike the host's model, for
// khep-sim's --robot (khepd never reads one). Its keys are the world
// format's robot, noise (without seed) and ir and ambient, plus an optional
// name (default: the file stem); what it does not set takes the defaults of
// simulated_robot.hpp, whatever the world file said, so a robot file means
// the same robot in every arena. The world's seed stays. An empty file is
// the nominal robot. Throws WorldError naming the robot file and the field
// ("robots/x.yaml: field 'ir.rays': value 0 rays out of range [1, 64]
// rays"); w is unchanged then. Also throws when the world's start pose does
// not fit the robot's body (robot.radius).
void LoadRobotFile(const std::string& path, World* w);

// Check that a pose is a valid place for the robot in w (inside the map,
// not overlapping a wall). Returns "" or the problem, for --kidnap.
std::string CheckRobotPlace(const World& w, double x_m, double y_m);

}  // namespace khep::world
