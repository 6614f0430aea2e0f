// The walls of a world's arena: a read-only occupancy grid built from a
// map_server map, with ray casting and a disc-overlap query. The world
// checks (a start pose, nest or lamp inside a wall) and the simulator's
// physics and sensors use it.
//
// Blocked cells: occupied (value >= 50 and != 255) AND unknown (255) cells,
// and everything outside the image. Treating unknown as solid keeps the
// robot and its rays inside the arena whatever the map leaves undecided.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/mapping/map_io.hpp"

namespace khep::world {

// Result of a disc overlap query.
struct Contact {
  double penetration_m = 0;  // deepest overlap with a blocked cell, 0 = free
  double nx = 0, ny = 0;     // unit push-out direction (map frame); 0 if free
};

class Grid {
 public:
  Grid() = default;
  explicit Grid(const mapping::MapImage& map);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return res_m_; }

  bool BlockedCell(int ix, int iy) const;
  // Whether the map-frame point (x, y) lies in a blocked cell.
  bool BlockedAt(double x_m, double y_m) const;

  // Distance from (x, y) along direction angle (map frame) to the first
  // blocked cell, or max_m when none is met within max_m. 0 when the start
  // point itself is blocked. Exact grid traversal (Amanatides and Woo, "A
  // fast voxel traversal algorithm for ray tracing", Eurographics 1987).
  double Cast(double x_m, double y_m, double angle_rad, double max_m) const;

  // Overlap of a disc (centre x, y, radius r) with the blocked cells.
  Contact DiscContact(double x_m, double y_m, double r_m) const;

  // Map frame -> grid frame in cells (origin at cell (0,0)'s corner).
  void ToGrid(double x_m, double y_m, double* gx, double* gy) const;

 private:
  int width_ = 0, height_ = 0;
  double res_m_ = 0.01;
  double ox_ = 0, oy_ = 0, cos_yaw_ = 1, sin_yaw_ = 0;
  std::vector<uint8_t> blocked_;  // 1 = blocked
};

}  // namespace khep::world
