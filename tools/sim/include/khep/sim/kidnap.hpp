// A kidnap to a place nobody chose: khep-sim --kidnap T:random.
//
// The arena tables (tools/eval/arena-table) kidnap the robot in arenas of
// every shape, so the place cannot be written per arena. RandomKidnapPlace
// draws it from the places the robot's disc reaches from where it stands
// (a flood fill on the map's cells, clearance kClearanceM from every wall,
// so never a place outside the arena or in a closed-off pocket), at least
// kMinDistanceM from it (fewer of those: the farthest reachable quarter),
// with a heading uniform over the circle.
#pragma once

#include <optional>

#include "khep/pose.hpp"
#include "khep/sim/rng.hpp"
#include "khep/world/grid.hpp"

namespace khep::sim {

constexpr double kKidnapClearanceM = 0.01;    // from the disc's edge to any wall
constexpr double kKidnapMinDistanceM = 0.30;  // from the pose the robot is taken from

// Empty when no other place fits the disc (radius body_radius_m).
std::optional<Pose2> RandomKidnapPlace(const world::Grid& grid, double body_radius_m,
                                       const Pose2& from, Rng* rng);

}  // namespace khep::sim
