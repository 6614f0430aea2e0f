// Routes in metres: the planning module's costmap, A* and line-of-sight
// smoothing behind one call, from a map-frame point to a map-frame point.
//
// Plan(from, to):
//  1. the cells of from and to on the costmap; a cell inside the inflation
//     (localisation error near a wall, a food lamp near a wall) is snapped
//     to the nearest free cell within snap_radius_cells;
//  2. A* (planning::AStar, cell costs on) between the cells; with coastal
//     navigation on (RouteParams::coastal) and a sight layer set, a path
//     whose pose spread would exceed the leg's budget is planned again by
//     planning::CoastalPlanner, which keeps within it (along the walls);
//     if no route does, the A* path is kept and counted
//     (coastal_fallbacks());
//  3. line-of-sight smoothing (planning::SmoothPath), cell centres in the
//     map frame;
//  4. the first point replaced by `from` itself, and the last by `to`
//     itself unless the goal was snapped, so the follower aims at the exact
//     goal (a nest centre, not the centre of the cell holding it).
// Holds the costmap and the planner's scratch memory; one instance per
// user, not thread-safe. No I/O; deterministic.
#pragma once

#include <optional>
#include <vector>

#include "khep/control/drive.hpp"
#include "khep/planning/astar.hpp"
#include "khep/planning/coastal.hpp"
#include "khep/planning/costmap.hpp"
#include "khep/planning/smooth.hpp"
#include "khep/planning/tour.hpp"  // planning::kNoPath

namespace khep::control {

// The costmap options routes use: planning's, with a 20 mm inflation margin
// (robot radius 35 mm + 20 mm). A path then passes walls with about the
// error the pose estimate may have; the IR cannot protect the body's flanks
// (no sensor between -68 and 180 degrees, hardware sheet section 1). With
// 3 cm of pose error in the simulator, 5 mm of margin grazed walls several
// times per run, 20 mm about once, and the maze's corridors stay open.
planning::CostmapOptions RouteCostmapOptions();

struct RouteParams {
  planning::CostmapOptions costmap = RouteCostmapOptions();  // inflation, wall cost
  planning::AStarOptions astar;
  planning::SmoothOptions smooth;
  int snap_radius_cells = 8;  // how far a blocked start/goal may be moved
  // Open floor: a cell farther than open_floor_beyond_m beyond the
  // inflation radius (the body more than about 45 mm off every wall, where
  // the IR's ~6 cm reach sees nothing) costs at least open_floor_cost (the
  // costmap's 1/16ths: 24 makes a move there 2.5x its length). Only the
  // odometry carries the pose across open floor, and in a featureless or
  // symmetric arena the filter loses track there; with this cost routes
  // run along walls when the detour is modest, and cross open floor
  // straight, where they must. The path is smoothed in runs (open floor
  // and the rest apart), so smoothing does not pull it back across the
  // floor. 0 turns it off. The distance is read back from the
  // wall cost (planning's exponential), so it needs wall_cost_max > 0 and
  // open_floor_beyond_m <= wall_cost_range_m.
  // Off by default: measured with khep-eval (localise, 10 seeds x 10 min),
  // 24 against 0: box 7 of 12 drop-offs within 10 cm against 12 of 14,
  // iar2016 70 of 71 against 68 of 69, food per minute 2.21 against 2.04.
  // The bad drop-offs came from the filter's false confidence (after a
  // cluster switch or a global search), not from open-floor legs.
  uint8_t open_floor_cost = 0;
  double open_floor_beyond_m = 0.025;
  // Coastal navigation (planning/coastal.hpp); needs SetSightLayer(). Off
  // by default: see host/planning/README.md for the figures.
  planning::CoastalParams coastal;
};

struct Route {
  std::vector<Point2> points;  // map frame, from ... to (see the file comment)
  double cost_m = 0;           // A* cost (length weighted by cell costs), metres
  double length_m = 0;         // polyline length, metres
  bool start_snapped = false;
  bool goal_snapped = false;
};

class RoutePlanner {
 public:
  explicit RoutePlanner(const RouteParams& params = {}) : params_(params) {}

  // (Re)build the costmap from an occupancy view (planning::OccupancyView:
  // 0 free, 100 occupied, 255 unknown; the cells are read during the call
  // only). An empty view leaves no map (every Plan fails).
  void SetMap(const planning::OccupancyView& map);
  bool has_map() const { return costmap_.width() > 0; }
  const planning::CostGrid& costmap() const { return costmap_; }
  const RouteParams& params() const { return params_; }

  // Where the robot sees (planning::SightLayer, map frame), for coastal
  // navigation; kept across SetMap(). An empty layer turns it off.
  void SetSightLayer(const planning::SightLayer& layer);
  bool coastal() const { return params_.coastal.enabled && coastal_.ready(); }
  const planning::CoastalPlanner& coastal_planner() const { return coastal_; }

  // The route, or empty when either end is off the map, cannot be snapped
  // to a free cell, or no path joins them. budget_m: the pose spread the
  // route must keep within when coastal navigation is on (0: the
  // coastal params' budget_m).
  std::optional<Route> Plan(Point2 from, Point2 to, double budget_m = 0);
  // A* cost only (metres), planning::kNoPath when there is no route.
  double Cost(Point2 from, Point2 to);
  // True when p lies on a free (not inflated, not lethal) costmap cell.
  bool Free(Point2 p) const;
  // True when the straight segment a-b crosses only free costmap cells
  // (planning::LineOfSight, corners included).
  bool Clear(Point2 a, Point2 b) const;
  // True when p lies on open floor (RouteParams::open_floor_cost; always
  // false when that is off).
  bool OpenFloor(Point2 p) const;
  // The free cell centre nearest p within the snap radius, if any.
  std::optional<Point2> Snap(Point2 p) const;
  size_t plans() const { return plans_; }
  // Routes the coastal search replaced (A*'s path exceeded the budget),
  // and routes for which no path kept within it (A*'s was kept).
  size_t coastal_routes() const { return coastal_routes_; }
  size_t coastal_fallbacks() const { return coastal_fallbacks_; }

 private:
  std::optional<planning::Cell> SnapCell(Point2 p, bool* snapped) const;
  std::vector<planning::Cell> Smooth(const std::vector<planning::Cell>& cells) const;
  // Smoothing that keeps a coastal path within budget_m: in runs of open
  // floor and the rest, checked; the raw cells if the smoothed path is not.
  std::vector<planning::Cell> SmoothCoastal(const std::vector<planning::Cell>& cells,
                                            double budget_m) const;

  RouteParams params_;
  planning::CostGrid costmap_;
  std::vector<uint8_t> open_floor_;  // per cell: 1 on open floor (empty when off)
  planning::AStar astar_;
  planning::SightLayer sight_;
  planning::CoastalPlanner coastal_;
  size_t plans_ = 0;
  size_t coastal_routes_ = 0;
  size_t coastal_fallbacks_ = 0;
};

}  // namespace khep::control
