#include "khep/task/drop_off_state.hpp"

#include <cmath>

namespace khep::task {

std::optional<double> DropOffState::WallSeen_m(const mapping::MapImage& map, Point2 p) {
  if (map.resolution_m <= 0 || map.origin_yaw_rad != 0) return std::nullopt;
  const double res = map.resolution_m;
  const int cx = static_cast<int>(std::floor((p.x_m - map.origin_x_m) / res));
  const int cy = static_cast<int>(std::floor((p.y_m - map.origin_y_m) / res));
  const int r = static_cast<int>(std::ceil(kSeenMax_m / res));
  double best_m = kSeenMax_m + res;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const uint8_t v = map.at(cx + dx, cy + dy);
      if (v != 100 && v != 255) continue;  // khep-sim takes unknown for wall
      const double wx = map.origin_x_m + (cx + dx + 0.5) * res;
      const double wy = map.origin_y_m + (cy + dy + 0.5) * res;
      best_m = std::fmin(best_m, std::hypot(wx - p.x_m, wy - p.y_m));
    }
  }
  if (best_m < kSeenMin_m || best_m > kSeenMax_m) return std::nullopt;
  return best_m;
}

std::optional<Point2> DropOffState::LaunchPoint(const MissionContext& ctx) {
  const mapping::MapImage& map = ctx.map;
  const Point2 nest = ctx.config.nest.centre;
  if (map.resolution_m <= 0 || WallSeen_m(map, nest)) return std::nullopt;
  const double res = map.resolution_m;
  const int r = static_cast<int>(std::ceil(kLaunchSearch_m / res));
  const int cx = static_cast<int>(std::floor((nest.x_m - map.origin_x_m) / res));
  const int cy = static_cast<int>(std::floor((nest.y_m - map.origin_y_m) / res));
  std::optional<Point2> best;
  double best_m = kLaunchSearch_m;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (map.at(cx + dx, cy + dy) != 0) continue;
      const Point2 p{map.origin_x_m + (cx + dx + 0.5) * res,
                     map.origin_y_m + (cy + dy + 0.5) * res};
      const double d = Distance_m(p, nest);
      // Ties: the first in row order, so the choice is deterministic.
      if (d >= best_m || !WallSeen_m(map, p) || !ctx.planner.Clear(p, nest)) continue;
      best_m = d;
      best = p;
    }
  }
  return best;
}

DropOff DropOffState::Finish(MissionContext& ctx) {
  const int food = ctx.sites.carried();
  ctx.counters.food_delivered += food;
  ++ctx.counters.rounds;
  DropOff d;
  d.t_ms = ctx.now_ms;
  d.pose = pose_;
  d.nest_distance_m = Distance_m(PositionOf(pose_), ctx.config.nest.centre);
  d.food = food;
  d.round = ctx.counters.rounds;
  drop_offs_.push_back(d);
  ctx.out.drop_off = d;
  ctx.sites.ReleaseAll();
  return d;
}

}  // namespace khep::task
