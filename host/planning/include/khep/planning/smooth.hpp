// Path smoothing by line of sight: replace runs of grid moves by straight
// segments, so the robot turns only where the A* path must bend (every turn
// costs odometry accuracy).
//
// Line of sight is the supercover of the segment between two cell centres:
// every cell the segment's interior touches, walked with integer arithmetic
// (compare the parametric crossings (2i + 1) / (2 dx) and (2j + 1) / (2 dy)).
// Where the segment passes exactly through a cell corner, both cells beside
// the corner must be passable as well, the same rule as A*'s "no corner
// cutting". So a smoothed path never touches a blocked cell (kInflated or
// kLethal) even at a corner.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/planning/costmap.hpp"

namespace khep::planning {

// True when every cell of the supercover from a to b (both included) has a
// value <= max_cost. Cells outside the grid count as kLethal.
bool LineOfSight(const CostGrid& grid, Cell a, Cell b, uint8_t max_cost = kMaxCost);

struct SmoothOptions {
  // A shortcut may not enter a cell costlier than the costliest cell of the
  // stretch of path it replaces, so smoothing does not pull the path closer
  // to walls than A* chose to go. false: any passable cell will do.
  bool respect_cost = true;
};

// Greedy string pulling: from each kept waypoint, jump to the farthest later
// path cell still in line of sight (the scan stops at the first cell that is
// not). Input: a connected cell path (e.g. PlanResult::cells). Output: the
// kept waypoints, first and last cell included; consecutive waypoints are in
// line of sight. A path of fewer than 3 cells is returned as is.
std::vector<Cell> SmoothPath(const CostGrid& grid, const std::vector<Cell>& path,
                             const SmoothOptions& options = {});

// Cell centres in the map frame, and the Euclidean length of the polyline.
std::vector<Point2> ToWorld(const CostGrid& grid, const std::vector<Cell>& path);
double PolylineLength_m(const std::vector<Point2>& points);

}  // namespace khep::planning
