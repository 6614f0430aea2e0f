// Exploration to unseen space: frontier detection and frontier choice,
// replacing the 2016 system's random 'boredom' wandering.
//
// Frontiers (B. Yamauchi, "A Frontier-Based Approach for Autonomous
// Exploration", IEEE CIRA 1997): a frontier cell is a free, seen cell with
// an open 4-neighbour; frontier cells are grouped into 8-connected clusters,
// and clusters longer than max_length_m are cut into contiguous pieces.
//
// "Seen" has two sources, so the same code explores an unknown arena and
// searches a known one for food:
//   - the occupancy map: a cell with value 255 (or between free_below and
//     occupied_value) is unknown, never seen;
//   - a CoverageGrid: cells that have been within sense_radius_m of the robot
//     with a clear line of sight (the food lamps are found by the ambient
//     sensors, which see a lamp from about 0.2 m). On a known map every cell
//     is known, and the coverage alone makes the frontier.
// An open cell is one that is not occupied and either unknown or not yet
// covered. Cells outside the grid are neither free nor open.
//
// Choice: for at most max_candidates clusters (largest first), a goal is
// placed at the cluster cell nearest its centroid, pushed up to push_m
// along the cluster's outward normal (from seen to unseen) while the costmap
// stays free and no costlier than max_goal_cost, so that reaching it
// uncovers a disc of new space; a frontier hugging a wall (its middle
// costlier than that) gets its goal moved back inward instead, by at most
// half the sensing radius, or is skipped. Its utility
// is
//     info_weight_per_m * gain_m2 - route cost_m - turn_weight_m_per_rad * |turn|
// where gain_m2 is the open area within sense_radius_m of the goal and turn
// the heading change onto the route's first leg (turns cost odometry). The
// candidate with the highest utility wins; candidates within
// blacklist_radius_m of a blacklisted point (goals that failed before) or
// with gain below min_gain_m2 are skipped. This is the information-gain
// versus cost trade-off of H. H. Gonzalez-Banos and J.-C. Latombe,
// "Navigation Strategies for Exploring Indoor Environments", IJRR 21(10),
// 2002, with Yamauchi's frontiers as the candidate set.
//
// Grids follow planning::OccupancyView: cell (ix, iy) at index iy * width +
// ix, row 0 at the bottom, origin = lower-left corner, yaw assumed 0.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "khep/control/drive.hpp"
#include "khep/control/route.hpp"
#include "khep/planning/costmap.hpp"

namespace khep::control {

// How occupancy values are read (map_server trinary: 0 / 100 / 255).
struct CellClasses {
  uint8_t free_below = 20;      // v < this: free
  uint8_t occupied_value = 65;  // v >= this (and v != 255): occupied
  bool Free(uint8_t v) const { return v < free_below; }
  bool Occupied(uint8_t v) const { return v != 255 && v >= occupied_value; }
};

// Which cells the robot's food sensing has covered. Dense, one byte a cell,
// with the geometry of the map it belongs to (see Like()).
class CoverageGrid {
 public:
  CoverageGrid() = default;
  CoverageGrid(int width, int height, double resolution_m, double origin_x_m, double origin_y_m);
  // An empty coverage with map's geometry.
  static CoverageGrid Like(const planning::OccupancyView& map);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  bool Contains(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width_ && iy < height_; }
  bool Seen(int ix, int iy) const {
    return Contains(ix, iy) && seen_[static_cast<size_t>(iy) * width_ + ix] != 0;
  }
  void MarkSeen(int ix, int iy);
  std::optional<planning::Cell> CellOf(Point2 p) const;
  Point2 CentreOf(planning::Cell c) const;

  // Mark every cell whose centre is within radius_m of centre and, when map
  // is given (same geometry), visible from the centre's cell: no occupied
  // map cell on the Bresenham line between them, the end cell excepted.
  // Returns the number of cells newly marked.
  int MarkDisc(Point2 centre, double radius_m, const planning::OccupancyView* map,
               const CellClasses& classes = {});
  // Copy the seen cells of other (any geometry) by cell centre.
  void CopySeenFrom(const CoverageGrid& other);
  void Clear();
  size_t seen_count() const { return seen_count_; }

 private:
  int width_ = 0, height_ = 0;
  double resolution_m_ = 0;
  double origin_x_m_ = 0, origin_y_m_ = 0;
  std::vector<uint8_t> seen_;
  size_t seen_count_ = 0;
};

struct Frontier {
  std::vector<planning::Cell> cells;  // members, in scan order
  Point2 centroid;                    // mean of the member centres, map frame
  planning::Cell middle;              // member nearest the centroid
  Point2 outward;                     // unit vector from seen toward open (0 if none)
  double length_m = 0;                // members * resolution
};

struct FrontierParams {
  CellClasses classes;
  int min_cells = 3;  // smaller clusters (and pieces) are ignored (noisy cells)
  // Longer clusters are split into contiguous pieces of at most this length
  // (a ring of frontier around the robot has its centroid in the middle of
  // seen space and no outward direction; its arcs have both).
  double max_length_m = 0.3;
};

// All frontier clusters (or pieces) of map. coverage may be null (occupancy
// alone); otherwise it must have map's geometry (CoverageGrid::Like).
// Clusters come in scan order of their first cell (bottom row first), the
// pieces of one cluster in breadth-first order: deterministic.
std::vector<Frontier> FindFrontiers(const planning::OccupancyView& map,
                                    const CoverageGrid* coverage,
                                    const FrontierParams& params = {});

// Open area (m^2) of the cells within radius_m of centre: not occupied, and
// unknown or not covered.
double OpenArea_m2(const planning::OccupancyView& map, const CoverageGrid* coverage, Point2 centre,
                   double radius_m, const CellClasses& classes = {});

struct ExploreParams {
  double sense_radius_m = 0.12;   // coverage radius of the food sensing
  double push_m = 0.08;           // goal pushed this far into open space
  double info_weight_per_m = 10;  // 0.1 m^2 of new area is worth 1 m of route
  double turn_weight_m_per_rad = 0.03;
  size_t max_candidates = 12;  // largest clusters evaluated (one A* each)
  double min_gain_m2 = 0.002;
  double blacklist_radius_m = 0.06;
  // The push stops before costmap cells costlier than this (the wall cost
  // of planning/costmap.hpp: about 19 at 1 cm beyond the inflation, 12 at
  // 2 cm, 7 at 3 cm with the defaults), so goals keep clear of walls and a
  // small pose error does not put them against one.
  uint8_t max_goal_cost = 12;  // (open floor, RouteParams::open_floor_cost, counts as cheap)
  FrontierParams frontier;
};

struct ExploreTarget {
  int frontier = -1;  // index into the frontiers given
  Point2 goal;        // map frame
  Route route;        // from the pose to the goal
  double gain_m2 = 0;
  double utility = 0;
};

// The best frontier goal for a robot at pose (file comment), or empty when
// no candidate is reachable and worth it. planner must hold the costmap of
// the same map.
std::optional<ExploreTarget> ChooseFrontier(const std::vector<Frontier>& frontiers,
                                            const planning::OccupancyView& map,
                                            const CoverageGrid& coverage, RoutePlanner& planner,
                                            const Pose2& pose, const ExploreParams& params,
                                            const std::vector<Point2>& blacklist = {});

}  // namespace khep::control
