#include "khep/control/explorer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace khep::control {

namespace {

constexpr uint32_t kNominalStepMs = 20;  // KHEP_TELEMETRY_PERIOD_MS

bool NotBefore(uint32_t a_ms, uint32_t b_ms) { return static_cast<int32_t>(a_ms - b_ms) >= 0; }

double Distance_m(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

std::string Mm(double v_m) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.0f mm", v_m * 1e3);
  return b;
}

std::string At(Point2 p) {
  char b[48];
  std::snprintf(b, sizeof(b), "(%.3f, %.3f) m", p.x_m, p.y_m);
  return b;
}

}  // namespace

planning::CostmapOptions ExploreCostmapOptions(uint8_t unknown_cost) {
  planning::CostmapOptions o = RouteCostmapOptions();
  o.unknown = planning::UnknownCells::kFree;
  o.unknown_cost = std::min(unknown_cost, planning::kMaxCost);
  return o;
}

ExploreParams ExplorerParams::DefaultFrontierParams() {
  ExploreParams e;
  // The body (35 mm) and the IR's reliable clearing range (40 mm): the
  // strip a pass uncovers is about this far to either side.
  e.sense_radius_m = 0.07;
  e.push_m = 0.10;
  e.min_gain_m2 = 0.0015;
  e.blacklist_radius_m = 0.06;
  e.frontier.min_cells = 4;
  e.frontier.max_length_m = 0.25;
  return e;
}

FollowerParams ExplorerParams::DefaultFollowerParams() {
  FollowerParams f;
  f.cruise_m_s = 0.10;
  f.goal_tolerance_m = 0.02;
  return f;
}

WallFollowParams ExplorerParams::DefaultWallParams() {
  WallFollowParams w;
  w.follow_m_s = 0.09;
  w.seek_m_s = 0.10;
  return w;
}

const char* ToString(ExplorePhase p) {
  switch (p) {
    case ExplorePhase::kWallFollow:
      return "wall-follow";
    case ExplorePhase::kFrontier:
      return "frontier";
    case ExplorePhase::kLoopClose:
      return "loop-close";
    case ExplorePhase::kLoopFollow:
      return "loop-follow";
    case ExplorePhase::kUnstuck:
      return "unstuck";
    case ExplorePhase::kDone:
      return "done";
  }
  return "?";
}

Explorer::Explorer(const ExplorerParams& params, const DriveParams& drive)
    : params_(params),
      drive_(drive),
      wall_(params.wall, drive),
      follower_(params.follower),
      planner_([&] {
        RouteParams r;
        r.costmap = ExploreCostmapOptions(params.unknown_cost);
        return r;
      }()),
      avoidance_(params.avoidance),
      stall_(params.stall),
      unstuck_(params.unstuck, drive),
      limiter_(params.limits) {
  const double cell = std::max(params_.follow_cell_m, 0.005);
  follow_w_ = std::clamp(static_cast<int>(std::ceil(params_.extent_m / cell)), 1, 2048);
  followed_.assign(static_cast<size_t>(follow_w_) * follow_w_, 0);
  params_.follow_cell_m = cell;
  // The WallFollower's own bound is the explorer's (wall_follow_max_m).
  params_.wall.follow_max_m = 1e9;
  wall_ = WallFollower(params_.wall, drive_);
}

std::optional<Point2> Explorer::goal() const {
  if (!leg_on_) return std::nullopt;
  return leg_goal_;
}

void Explorer::Event(const std::string& what) {
  if (events_.size() >= kMaxEvents) {
    events_not_kept_++;
    return;
  }
  char b[32];
  std::snprintf(b, sizeof(b), "t_s=%u.%03u ", static_cast<unsigned>((now_ms_ - start_ms_) / 1000u),
                static_cast<unsigned>((now_ms_ - start_ms_) % 1000u));
  events_.push_back(b + what);
}

void Explorer::Enter(ExplorePhase p, const std::string& why) {
  phase_ = p;
  Event(std::string(ToString(p)) + ": " + why);
}

void Explorer::Finish(const std::string& why) {
  end_reason_ = why;
  leg_on_ = false;
  follower_.Clear();
  Enter(ExplorePhase::kDone, why + "; wheels stopped");
}

int Explorer::FollowCell(Point2 p) const {
  const int ix = static_cast<int>(std::floor((p.x_m - follow_x0_m_) / params_.follow_cell_m));
  const int iy = static_cast<int>(std::floor((p.y_m - follow_y0_m_) / params_.follow_cell_m));
  if (ix < 0 || iy < 0 || ix >= follow_w_ || iy >= follow_w_) return -1;
  return iy * follow_w_ + ix;
}

void Explorer::MarkFollowed(Point2 p) {
  const int i = FollowCell(p);
  if (i < 0 || followed_[static_cast<size_t>(i)] != 0) return;
  followed_[static_cast<size_t>(i)] = static_cast<uint32_t>(counters_.wall_m * 100) + 1;
}

bool Explorer::Followed(Point2 p) const {
  // Within the IR's reach of a followed track: a wall met there was
  // followed (the track runs about 45 mm off the wall, the wall is first
  // seen from about 80 mm).
  const double r = 0.08;
  const int n = static_cast<int>(std::ceil(r / params_.follow_cell_m));
  for (int dy = -n; dy <= n; ++dy) {
    for (int dx = -n; dx <= n; ++dx) {
      if (std::hypot(dx, dy) * params_.follow_cell_m > r) continue;
      const int i =
          FollowCell({p.x_m + dx * params_.follow_cell_m, p.y_m + dy * params_.follow_cell_m});
      if (i >= 0 && followed_[static_cast<size_t>(i)] != 0) return true;
    }
  }
  return false;
}

void Explorer::BuildGrid(const mapping::OccupancyGrid& grid) {
  grid_ms_ = now_ms_;
  have_grid_ = true;
  fresh_grid_ = true;
  ++counters_.grid_builds;
  const int32_t res_um = grid.resolution_um();
  const int k = std::max(1, static_cast<int>(std::lround(params_.cell_m * 1e6 / res_um)));
  mapping::CellBounds b = grid.KnownBounds();
  const mapping::CellIndex here = grid.CellAt(static_cast<int32_t>(std::lround(pose_.x_m * 1e6)),
                                              static_cast<int32_t>(std::lround(pose_.y_m * 1e6)));
  if (b.empty()) b = {here.x, here.y, here.x, here.y};
  // A ring of unknown round what is known, so its edge is a frontier; in
  // whole exploration cells.
  auto floor_k = [k](int32_t v) { return static_cast<int32_t>(std::floor(v / double(k))) * k; };
  b.min_x = floor_k(std::min(b.min_x, here.x)) - 2 * k;
  b.min_y = floor_k(std::min(b.min_y, here.y)) - 2 * k;
  b.max_x = floor_k(std::max(b.max_x, here.x)) + 3 * k - 1;
  b.max_y = floor_k(std::max(b.max_y, here.y)) + 3 * k - 1;
  // Bounded whatever the grid holds: cut to a square round the robot.
  const int64_t max_side = static_cast<int64_t>(std::sqrt(double(params_.max_grid_cells))) * k;
  auto cut = [&](int32_t* lo, int32_t* hi, int32_t c) {
    if (int64_t{*hi} - *lo + 1 <= max_side) return;
    *lo = std::max(*lo, floor_k(static_cast<int32_t>(c - max_side / 2)));
    *hi = static_cast<int32_t>(std::min<int64_t>(*hi, int64_t{*lo} + max_side - 1));
  };
  cut(&b.min_x, &b.max_x, here.x);
  cut(&b.min_y, &b.max_y, here.y);
  const mapping::MapImage fine = grid.ToMapImage(mapping::OccupancyGrid::ImageOptions(), b);
  image_ = mapping::MapImage();
  image_.resolution_m = fine.resolution_m * k;
  image_.origin_x_m = fine.origin_x_m;
  image_.origin_y_m = fine.origin_y_m;
  image_.width = fine.width / k;
  image_.height = fine.height / k;
  image_.cells.assign(static_cast<size_t>(image_.width) * image_.height, mapping::kMapUnknown);
  // Occupied when any fine cell is (the walls keep their place), free
  // when at least half are free, else unknown (the IR cones leave narrow
  // unknown gaps that are no frontier worth a leg).
  for (int cy = 0; cy < image_.height; ++cy) {
    for (int cx = 0; cx < image_.width; ++cx) {
      int free = 0;
      bool occupied = false;
      for (int fy = cy * k; fy < (cy + 1) * k; ++fy) {
        for (int fx = cx * k; fx < (cx + 1) * k; ++fx) {
          const uint8_t v = fine.cells[static_cast<size_t>(fy) * fine.width + fx];
          occupied |= v == mapping::kMapOccupied;
          free += v == mapping::kMapFree;
        }
      }
      uint8_t& out = image_.cells[static_cast<size_t>(cy) * image_.width + cx];
      if (occupied) {
        out = mapping::kMapOccupied;
      } else if (2 * free >= k * k) {
        out = mapping::kMapFree;
      }
    }
  }
  planner_.SetMap(planning::ViewOf(image_));
}

void Explorer::Blacklist(Point2 goal) {
  // Bounded: the oldest goals go first (the map round them has changed most).
  if (blacklist_.size() >= kMaxBlacklist) blacklist_.erase(blacklist_.begin());
  blacklist_.push_back(goal);
}

bool Explorer::NoProgress() {
  // Not while waiting for a route (no leg) or manoeuvring; a command of 0
  // between a turn one way and one the other is still driving.
  const bool driving =
      phase_ != ExplorePhase::kUnstuck && phase_ != ExplorePhase::kDone &&
      !((phase_ == ExplorePhase::kFrontier || phase_ == ExplorePhase::kLoopClose) && !leg_on_);
  if (!driving) {
    track_.clear();
    return false;
  }
  const uint32_t spacing_ms = std::max<uint32_t>(1, params_.progress_window_ms / 16);
  if (track_.empty() || ElapsedMs(now_ms_, track_.back().t_ms) >= spacing_ms) {
    if (track_.size() >= kTrackSamples) track_.erase(track_.begin());
    track_.push_back({now_ms_, odo_x_m_, odo_y_m_});
  }
  // The samples of the last window: all within progress_min_m of the newest.
  if (ElapsedMs(now_ms_, track_.front().t_ms) < params_.progress_window_ms) return false;
  while (track_.size() > 2 && ElapsedMs(now_ms_, track_[1].t_ms) >= params_.progress_window_ms) {
    track_.erase(track_.begin());
  }
  for (const Track& t : track_) {
    if (std::hypot(t.x_m - odo_x_m_, t.y_m - odo_y_m_) >= params_.progress_min_m) return false;
  }
  return true;
}

void Explorer::StartWallFollow(const std::string& why) {
  const int side = WallFollower::SeesWall(last_signal_, params_.wall.seen_signal)
                       ? WallFollower::NearerSide(last_signal_)
                       : 0;
  wall_.Start(left_, right_, side);
  doubt_follow_ = false;
  follow_m_ = 0;
  follow_budget_m_ = params_.wall_follow_max_m;
  revisit_m_ = 0;
  leg_on_ = false;
  follower_.Clear();
  ++counters_.wall_follows;
  Enter(ExplorePhase::kWallFollow, why);
}

void Explorer::EndWallFollow(const std::string& why) {
  since_follow_m_ = 0;
  wedged_in_follow_ = 0;
  Enter(ExplorePhase::kFrontier, why);
  plan_retry_ms_ = now_ms_;
  grid_due_ = true;
}

Twist Explorer::WallStep(const ExploreInputs& in, double moved_m) {
  const WallPhase before = wall_.phase();
  const Twist t = wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses);
  const WallPhase after = wall_.phase();
  const Point2 here{pose_.x_m, pose_.y_m};
  if (doubt_follow_) {
    if (after != WallPhase::kSeek) follow_m_ += std::fabs(moved_m);
    if (in.pose_trusted && follow_m_ >= params_.doubt_follow_m) {
      doubt_follow_ = false;
      EndWallFollow("the pose is trusted again");
    }
    return t;  // no marks from a doubted pose
  }
  if (after != WallPhase::kSeek) follow_m_ += std::fabs(moved_m);
  // Marks and anchors only where the pose is trusted.
  if (after != WallPhase::kSeek && in.pose_trusted) {
    const double d = std::fabs(moved_m);
    counters_.wall_m += d;
    since_anchor_m_ += d;
    const int i = FollowCell(here);
    const uint32_t mark = i >= 0 ? followed_[static_cast<size_t>(i)] : 0;
    const double age_m = counters_.wall_m - (mark > 0 ? (mark - 1) * 0.01 : 0);
    if (mark > 0 && age_m >= params_.revisit_min_age_m) {
      revisit_m_ += d;
    } else {
      revisit_m_ = 0;
    }
    MarkFollowed(here);
    if (since_anchor_m_ >= params_.anchor_spacing_m &&
        in.uncertainty_mm <= params_.loop_close_below_mm) {
      since_anchor_m_ = 0;
      if (anchors_.size() >= params_.max_anchors) {
        // Full: keep every other one, so the anchors still span the run.
        size_t j = 0;
        for (size_t k = 0; k < anchors_.size(); k += 2) anchors_[j++] = anchors_[k];
        anchors_.resize(j);
      }
      anchors_.push_back({here, in.uncertainty_mm});
    }
  }
  if (phase_ == ExplorePhase::kLoopFollow) {
    if (follow_m_ >= params_.loop_follow_m) {
      EndWallFollow("followed " + Mm(follow_m_) + " of the well-mapped wall");
    }
    return t;
  }
  if (revisit_m_ >= params_.revisit_end_m) {
    ++counters_.loops_closed;
    EndWallFollow("loop closed: back on walls followed before after " + Mm(follow_m_));
  } else if (before != WallPhase::kSeek && after == WallPhase::kSeek) {
    EndWallFollow("the wall was lost after " + Mm(follow_m_));
  } else if (follow_m_ >= follow_budget_m_) {
    EndWallFollow("the follow's budget of " + Mm(follow_budget_m_) + " is used");
  } else if (after == WallPhase::kSeek && wall_.seek_m() >= params_.wall_follow_max_m) {
    EndWallFollow("no wall found within " + Mm(wall_.seek_m()));
  }
  return t;
}

bool Explorer::StartFrontierLeg() {
  const planning::OccupancyView view = planning::ViewOf(image_);
  frontiers_ = FindFrontiers(view, nullptr, params_.frontier.frontier);
  const CoverageGrid none;
  const auto target =
      ChooseFrontier(frontiers_, view, none, planner_, pose_, params_.frontier, blacklist_);
  if (!target) return false;
  leg_on_ = true;
  leg_goal_ = target->goal;
  leg_gain_m2 = target->gain_m2;
  leg_start_ms_ = now_ms_;
  follower_.SetPath(target->route.points);
  ++counters_.legs;
  return true;
}

Twist Explorer::Follow() {
  const WheelCommand last = limiter_.last();
  return follower_.Update(pose_, TwistFromWheels(last.left, last.right, drive_)).twist;
}

Twist Explorer::FrontierStep(const ExploreInputs& in) {
  const Point2 here{pose_.x_m, pose_.y_m};
  if (params_.follow_new_walls && since_follow_m_ >= params_.new_wall_gap_m &&
      WallFollower::SeesWall(in.ir_signal, params_.wall.seen_signal) && !Followed(here)) {
    StartWallFollow("a wall where none was followed, at " + At(here));
    return wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses);
  }
  if (leg_on_) {
    const planning::OccupancyView view = planning::ViewOf(image_);
    const bool timed_out = ElapsedMs(now_ms_, leg_start_ms_) >= params_.leg_timeout_ms;
    bool seen = false;
    if (fresh_grid_) {
      const double open = OpenArea_m2(view, nullptr, leg_goal_, params_.frontier.sense_radius_m,
                                      params_.frontier.frontier.classes);
      seen = open < params_.leg_done_fraction * leg_gain_m2;
    }
    bool blocked = false;
    if (fresh_grid_ && !seen && !timed_out && !follower_.arrived()) {
      // The route as it was planned may cross walls found since.
      const std::vector<Point2>& p = follower_.path();
      bool clear = true;
      for (size_t i = 1; i < p.size() && clear; ++i) clear = planner_.Clear(p[i - 1], p[i]);
      if (!clear) {
        if (const auto route = planner_.Plan(here, leg_goal_)) {
          follower_.SetPath(route->points);
        } else {
          blocked = true;
        }
      }
    }
    fresh_grid_ = false;
    if (seen || timed_out || blocked || follower_.arrived()) {
      if (seen) ++counters_.legs_seen;
      if (follower_.arrived()) ++counters_.legs_arrived;
      if (timed_out) ++counters_.legs_timed_out;
      if (blocked) ++counters_.legs_blocked;
      // A goal reached without its neighbourhood seen is not worth a
      // second visit either (the cones left it open from there).
      if (timed_out || blocked || !seen) Blacklist(leg_goal_);
      leg_on_ = false;
      follower_.Clear();
      grid_due_ = true;  // the next choice on what this leg has seen
      return {};
    }
    return Follow();
  }
  if (!NotBefore(now_ms_, plan_retry_ms_) || !fresh_grid_) return {};
  fresh_grid_ = false;
  if (StartFrontierLeg()) {
    empty_plans_ = 0;
    escapes_ = 0;
    return Follow();
  }
  plan_retry_ms_ = now_ms_ + params_.replan_period_ms;
  if (++empty_plans_ >= params_.empty_plans_to_end) {
    empty_plans_ = 0;
    if (frontiers_.empty()) {
      Finish("explored: no frontier left");
    } else if (escapes_ < params_.escape_follows) {
      // Frontiers left but none reachable from here (a pose the map
      // puts in a wall, a dead end): along a wall for a while, then again.
      ++escapes_;
      char b[96];
      std::snprintf(b, sizeof(b), "%zu frontiers left, none reachable from here: along a wall",
                    frontiers_.size());
      StartWallFollow(b);
      follow_budget_m_ = params_.escape_follow_m;
      return wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses);
    } else {
      char b[96];
      std::snprintf(b, sizeof(b),
                    "%zu frontiers left, none reachable or worth a leg (%zu goals "
                    "blacklisted)",
                    frontiers_.size(), blacklist_.size());
      Finish(b);
    }
  }
  return {};
}

bool Explorer::StartLoopClose() {
  const Point2 here{pose_.x_m, pose_.y_m};
  // The cheapest few by straight line first (one A* each).
  std::vector<size_t> order;
  for (size_t i = 0; i < anchors_.size(); ++i) {
    if (Distance_m(anchors_[i].at, here) >= params_.loop_min_distance_m) order.push_back(i);
  }
  auto score = [&](size_t i, double d_m) {
    return d_m + params_.loop_uncertainty_weight_m_per_mm * anchors_[i].uncertainty_mm;
  };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return score(a, Distance_m(anchors_[a].at, here)) < score(b, Distance_m(anchors_[b].at, here));
  });
  if (order.size() > 8) order.resize(8);
  std::optional<Route> best;
  size_t best_i = 0;
  double best_score = 0;
  for (size_t i : order) {
    auto route = planner_.Plan(here, anchors_[i].at);
    if (!route) continue;
    const double s = score(i, route->cost_m);
    if (!best || s < best_score) {
      best = std::move(route);
      best_i = i;
      best_score = s;
    }
  }
  if (!best) return false;
  leg_on_ = true;
  leg_goal_ = anchors_[best_i].at;
  leg_gain_m2 = 0;
  leg_start_ms_ = now_ms_;
  follower_.SetPath(best->points);
  return true;
}

Twist Explorer::LoopCloseStep(const ExploreInputs& in) {
  const bool timed_out = ElapsedMs(now_ms_, leg_start_ms_) >= params_.leg_timeout_ms;
  const Point2 here{pose_.x_m, pose_.y_m};
  if (follower_.arrived() || Distance_m(here, leg_goal_) < 0.03) {
    StartWallFollow("at the anchor " + At(leg_goal_) + ": along its wall");
    phase_ = ExplorePhase::kLoopFollow;
    return wall_.Update(in.ir_signal, in.left_pulses, in.right_pulses);
  }
  if (timed_out) {
    ++counters_.loop_closing_failures;
    loop_retry_set_ = true;
    loop_retry_ms_ = now_ms_ + params_.loop_retry_ms;
    leg_on_ = false;
    follower_.Clear();
    EndWallFollow("the anchor " + At(leg_goal_) + " was not reached in time");
    return {};
  }
  return Follow();
}

WheelCommand Explorer::Step(const ExploreInputs& in, const mapping::OccupancyGrid& grid) {
  const uint32_t dt = started_ ? ElapsedMs(in.t_ms, now_ms_) : kNominalStepMs;
  now_ms_ = in.t_ms;
  pose_ = in.pose;
  last_signal_ = in.ir_signal;
  double moved_m = 0;
  if (!started_) {
    started_ = true;
    start_ms_ = now_ms_;
    follow_x0_m_ = pose_.x_m - 0.5 * follow_w_ * params_.follow_cell_m;
    follow_y0_m_ = pose_.y_m - 0.5 * follow_w_ * params_.follow_cell_m;
    left_ = in.left_pulses;
    right_ = in.right_pulses;
    if (params_.follow_walls_first) {
      StartWallFollow("walls first: to the nearest wall and along it");
    } else {
      Enter(ExplorePhase::kFrontier, "frontiers from the start");
      grid_due_ = true;
    }
  } else {
    const double dl = PulseDelta(in.left_pulses, left_) * drive_.mm_per_pulse * 1e-3;
    const double dr = PulseDelta(in.right_pulses, right_) * drive_.mm_per_pulse * 1e-3;
    moved_m = 0.5 * (dl + dr);
    const double mid = odo_th_rad_ + 0.5 * (dr - dl) / drive_.wheel_base_m;
    odo_x_m_ += moved_m * std::cos(mid);
    odo_y_m_ += moved_m * std::sin(mid);
    odo_th_rad_ = WrapAngle(odo_th_rad_ + (dr - dl) / drive_.wheel_base_m);
    left_ = in.left_pulses;
    right_ = in.right_pulses;
  }
  counters_.total_m += std::fabs(moved_m);
  since_follow_m_ += std::fabs(moved_m);
  if (phase_ == ExplorePhase::kDone) return limiter_.Limit({}, dt);
  if (params_.max_time_ms > 0 && ElapsedMs(now_ms_, start_ms_) >= params_.max_time_ms) {
    Finish("the time limit of " + std::to_string(params_.max_time_ms / 1000) + " s is reached");
    return limiter_.Limit({}, dt);
  }
  const StuckReason stuck =
      stall_.Update(now_ms_, limiter_.last(), in.left_pulses, in.right_pulses, in.ir);
  if (grid_due_ || !have_grid_ || ElapsedMs(now_ms_, grid_ms_) >= params_.replan_period_ms) {
    grid_due_ = false;
    BuildGrid(grid);
  }
  // Loop closing: back to a well-mapped stretch while the uncertainty is high.
  const bool exploring = phase_ == ExplorePhase::kWallFollow || phase_ == ExplorePhase::kFrontier;
  if (exploring && in.uncertainty_mm > params_.loop_close_above_mm &&
      (!loop_retry_set_ || NotBefore(now_ms_, loop_retry_ms_))) {
    char b[96];
    std::snprintf(b, sizeof(b), "uncertainty %.0f mm above %.0f mm", in.uncertainty_mm,
                  params_.loop_close_above_mm);
    if (StartLoopClose()) {
      ++counters_.loop_closings;
      Enter(ExplorePhase::kLoopClose, std::string(b) + ": back to the anchor " + At(leg_goal_));
    } else {
      ++counters_.loop_closing_failures;
      loop_retry_set_ = true;
      loop_retry_ms_ = now_ms_ + params_.loop_retry_ms;
      Event(std::string("loop-close: ") + b + ", but no anchor is reachable (" +
            std::to_string(anchors_.size()) + " kept)");
    }
  } else if ((phase_ == ExplorePhase::kLoopClose || phase_ == ExplorePhase::kLoopFollow) &&
             in.uncertainty_mm < params_.loop_close_below_mm) {
    char b[64];
    std::snprintf(b, sizeof(b), "uncertainty down to %.0f mm", in.uncertainty_mm);
    leg_on_ = false;
    follower_.Clear();
    EndWallFollow(b);
  }
  if (!in.pose_trusted &&
      (phase_ == ExplorePhase::kFrontier || phase_ == ExplorePhase::kLoopClose)) {
    StartWallFollow("the pose is doubted: along a wall until it is trusted");
    doubt_follow_ = true;
  }
  const bool wedged = NoProgress();
  if ((stuck != StuckReason::kNone || wedged) && phase_ != ExplorePhase::kUnstuck) {
    const IrSignals& s = in.ir_signal;
    const int turn = s[0] + s[1] + s[2] > s[3] + s[4] + s[5] ? -1 : 1;  // away from the nearer side
    resume_ = phase_;
    unstuck_.Start(now_ms_, in.left_pulses, in.right_pulses, turn);
    stall_.Reset();
    ++counters_.unstucks;
    track_.clear();
    if (wedged && (resume_ == ExplorePhase::kWallFollow || resume_ == ExplorePhase::kLoopFollow)) {
      ++wedged_in_follow_;
    }
    Enter(ExplorePhase::kUnstuck,
          std::string(wedged ? "no progress" : ToString(stuck)) + " in " + ToString(resume_));
  }
  Twist want;
  switch (phase_) {
    case ExplorePhase::kWallFollow:
    case ExplorePhase::kLoopFollow:
      want = WallStep(in, moved_m);
      break;
    case ExplorePhase::kFrontier:
      want = FrontierStep(in);
      break;
    case ExplorePhase::kLoopClose:
      want = LoopCloseStep(in);
      break;
    case ExplorePhase::kUnstuck: {
      const AvoidanceOutput a = avoidance_.Apply(in.ir_signal, {}, now_ms_);
      want = unstuck_.Update(now_ms_, in.left_pulses, in.right_pulses, a.rear_blocked);
      if (unstuck_.phase() == UnstuckPhase::kDone) {
        unstuck_.Clear();
        stall_.Reset();
        if (wedged_in_follow_ >= 2) {
          // The same follow wedged twice: that wall is left to the frontiers.
          wedged_in_follow_ = 0;
          phase_ = ExplorePhase::kFrontier;
          since_follow_m_ = 0;
          plan_retry_ms_ = now_ms_;
          grid_due_ = true;
        } else if (resume_ == ExplorePhase::kWallFollow || resume_ == ExplorePhase::kLoopFollow) {
          wall_.Start(in.left_pulses, in.right_pulses, wall_.side());
          phase_ = resume_;
        } else {
          // A route from where the manoeuvre left the robot.
          phase_ = resume_;
          if (leg_on_) {
            if (const auto route = planner_.Plan({pose_.x_m, pose_.y_m}, leg_goal_)) {
              follower_.SetPath(route->points);
            } else {
              if (phase_ == ExplorePhase::kFrontier) Blacklist(leg_goal_);
              leg_on_ = false;
              follower_.Clear();
              if (phase_ == ExplorePhase::kLoopClose) phase_ = ExplorePhase::kFrontier;
            }
          }
        }
        Event(std::string(ToString(phase_)) + ": resumed after the manoeuvre");
      }
      break;
    }
    case ExplorePhase::kDone:
      break;
  }
  if (phase_ == ExplorePhase::kDone) return limiter_.Limit({}, dt);
  if (phase_ != ExplorePhase::kUnstuck) {
    want = avoidance_.Apply(in.ir_signal, want, now_ms_).twist;
  }
  return limiter_.Limit(CommandFromTwist(want, drive_), dt);
}

}  // namespace khep::control
