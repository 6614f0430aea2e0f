// Coastal navigation: routes that keep the pose uncertainty within a budget
// (Roy, Burgard, Fox and Thrun, "Coastal navigation - mobile robot
// navigation with uncertainty in dynamic environments", ICRA 1999).
//
// The planner is told, per map cell, how well the robot's sensors constrain
// its position there (a SightLayer: the standard deviation along the
// weakest and the strongest direction, which the app takes from
// localisation's Localisability layer). Each costmap cell is then one of
//   pinned  the weakest direction is known to pin_sd_m or better (a corner,
//           a narrow passage): the position spread falls back to start_sd_m;
//   wall    only the strongest direction is (a straight wall alongside):
//           the wall holds the spread across it and the heading, so it does
//           not grow while the robot follows it;
//   open    neither: only odometry carries the pose, and the spread grows.
// Across open floor the spread after a stretch of length d since the last
// wall is that of the odometry motion model's random walk (the localiser's
// own alphas, per update of update_m / update_rad, LocaliserConfig):
//   sd(d)^2 = start_sd^2 + trans_var d + (heading_sd0 d)^2 + heading_var d^3 / 3
// (translation noise; the heading error the robot left the wall with,
// turned into lateral error; the heading random walk integrated twice).
// A turn of 90 deg or more on open floor adds heading variance
// turn_var * |turn|, counted as the extra stretch d that would have added
// as much (turn_var / heading_var per radian); the 45 deg steps of an
// 8-connected grid line are not turns.
//
// Search (Plan): A* over (cell, bucket of d), buckets of
// MaxOpen_m(budget) / buckets each, so a state past the budget is never
// made: a crossing that would exceed it is refused and the route follows
// the walls, one within it is taken when it is cheaper. A move costs what
// it costs in AStar (length times 1 + cell cost / 16) plus
// uncertainty_weight * its length * sd / budget (sd at the bucket's upper
// edge), so with a weight the better seen of two routes within the budget
// wins. The heuristic is AStar's octile distance (the added costs are
// >= 0, so it stays admissible); the exact d of the best label of a state
// is kept with it. A label is expanded at a cell only if its bucket is
// below every bucket already expanded there: A* pops labels in order of
// f, so a later one costs at least as much and is worth expanding only
// with less spread.
// Deterministic; scratch memory grows to the largest query and is reused.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/planning/astar.hpp"
#include "khep/planning/costmap.hpp"

namespace khep::planning {

// How well the robot sees, per cell of a map-frame grid (row 0 = bottom).
// Standard deviations in metres; kUnconstrained where nothing constrains
// that direction (and where the robot cannot be).
struct SightLayer {
  static constexpr float kUnconstrained = 1e9f;
  int width = 0, height = 0;
  double resolution_m = 0;
  double origin_x_m = 0, origin_y_m = 0;
  std::vector<float> weak_sd_m;    // width * height
  std::vector<float> strong_sd_m;  // width * height
  bool empty() const {
    return width <= 0 || height <= 0 || weak_sd_m.size() != static_cast<size_t>(width) * height ||
           strong_sd_m.size() != weak_sd_m.size();
  }
};

// The layer of a source in micrometres (localisation's Localisability: the
// planner does not link it, so any type with its accessors will do):
// width(), height(), cell_um(), origin_x_um(), origin_y_um(), and
// AtCell(ix, iy) with .free, .weak_sd_um, .strong_sd_um, unconstrained_um
// where nothing constrains that direction.
template <class Source>
SightLayer SightLayerOf(const Source& l, int32_t unconstrained_um) {
  SightLayer s;
  s.width = l.width();
  s.height = l.height();
  s.resolution_m = l.cell_um() * 1e-6;
  s.origin_x_m = l.origin_x_um() * 1e-6;
  s.origin_y_m = l.origin_y_um() * 1e-6;
  const size_t n = static_cast<size_t>(s.width) * static_cast<size_t>(s.height);
  s.weak_sd_m.assign(n, SightLayer::kUnconstrained);
  s.strong_sd_m.assign(n, SightLayer::kUnconstrained);
  auto metres = [unconstrained_um](int32_t um) {
    return um == unconstrained_um ? SightLayer::kUnconstrained : static_cast<float>(um * 1e-6);
  };
  for (int32_t iy = 0; iy < s.height; iy++) {
    for (int32_t ix = 0; ix < s.width; ix++) {
      const auto c = l.AtCell(ix, iy);
      if (!c.free) continue;
      const size_t i = static_cast<size_t>(iy) * static_cast<size_t>(s.width) + ix;
      s.weak_sd_m[i] = metres(c.weak_sd_um);
      s.strong_sd_m[i] = metres(c.strong_sd_um);
    }
  }
  return s;
}

struct CoastalParams {
  bool enabled = false;
  // Budgets on the position standard deviation, metres: any leg, and the
  // leg to the nest (a drop-off must land within 10 cm).
  double budget_m = 0.04;
  double nest_budget_m = 0.025;
  // Cell classes (file comment).
  double pin_sd_m = 0.015;
  double wall_sd_m = 0.01;
  // Growth across open floor: per metre driven, translation variance m^2
  // and heading variance rad^2; per radian turned, heading variance rad^2;
  // the heading standard deviation on leaving a wall; the position one at
  // a pin. The app derives the first three from the localiser's motion
  // model (alpha3, alpha2, the calibrated alpha1, each times its update
  // step): these defaults are LocaliserConfig's.
  double trans_var_m2_per_m = 0.05 * 0.002;
  double heading_var_rad2_per_m = 2.0 * 0.002;
  double heading_var_rad2_per_rad = 0.02 * 0.0524;
  double heading_sd0_rad = 0.035;
  double start_sd_m = 0.005;
  int buckets = 16;  // uncertainty buckets per state, 1..256
  // Extra cost per metre of a move, in metres, at the budget's spread (in
  // proportion below it). 0: the budget alone decides, and a route whose
  // A* path keeps within it is that path (control::RoutePlanner's fast
  // path).
  double uncertainty_weight = 0;
};

// Class of a costmap cell (file comment).
enum class Sight : uint8_t { kOpen = 0, kWall = 1, kPinned = 2 };

class CoastalPlanner {
 public:
  // Classify every cell of grid from layer (sampled at the cell centre; a
  // centre outside the layer is open). Call again after the grid changes.
  void SetLayer(const CostGrid& grid, const SightLayer& layer, const CoastalParams& params);
  bool ready() const { return !sight_.empty(); }
  const CoastalParams& params() const { return p_; }
  Sight SightAt(Cell c) const;

  // The spread after open_m of open floor since the last wall (file
  // comment), metres; and the longest such stretch within budget_m (0 when
  // even the start spread exceeds it).
  double SdAfter_m(double open_m) const;
  double MaxOpen_m(double budget_m) const;
  // The largest spread along a connected cell path (each step one of the 8
  // neighbours), starting from open_m of open floor.
  double PeakSd_m(const std::vector<Cell>& cells, double open_m = 0) const;

  // Plan within budget_m (file comment). Never throws; kUnreachable when
  // no route keeps within the budget, kGridTooLarge beyond AStar's limits
  // or 2^23 (cell, bucket) states. method is SearchMethod::kCoastal.
  PlanResult Plan(const CostGrid& grid, Cell start, Cell goal, double budget_m,
                  bool use_cell_costs = true, double start_open_m = 0);

 private:
  struct Node {
    uint64_t g;
    float open_m;     // exact open stretch of the best label
    uint32_t parent;  // state index
    uint32_t stamp;   // 2 * generation open, + 1 closed
    uint8_t dir;      // arrival direction (0 E, 1 NE, ... 7 SE), 8 = none
  };
  // The open stretch after one step into a cell of class s.
  double Step(double open_m, Sight s, double len_m, int turn_45) const;

  CoastalParams p_;
  int width_ = 0, height_ = 0, stride_ = 0;
  double resolution_m_ = 0;
  std::vector<uint8_t> sight_;         // padded like the grid
  std::vector<Node> nodes_;            // [padded cell][bucket]
  std::vector<uint32_t> best_stamp_;   // per padded cell: best_bucket_ is this query's
  std::vector<uint16_t> best_bucket_;  // lowest bucket expanded at the cell
  uint32_t generation_ = 0;
};

}  // namespace khep::planning
