#include "khep/control/follower.hpp"

#include <algorithm>
#include <cmath>

namespace khep::control {

const char* ToString(FollowMode m) {
  switch (m) {
    case FollowMode::kIdle:
      return "idle";
    case FollowMode::kTrack:
      return "track";
    case FollowMode::kTurn:
      return "turn";
    case FollowMode::kFinal:
      return "final";
    case FollowMode::kArrived:
      return "arrived";
  }
  return "?";
}

namespace {

double Dist(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

}  // namespace

void PathFollower::SetPath(std::vector<Point2> path) {
  path_.clear();
  for (const Point2& p : path) {
    if (path_.empty() || Dist(path_.back(), p) > 1e-6) path_.push_back(p);
  }
  const size_t n = path_.size();
  cum_m_.assign(n, 0);
  stop_.assign(n, false);
  for (size_t i = 1; i < n; ++i) cum_m_[i] = cum_m_[i - 1] + Dist(path_[i - 1], path_[i]);
  for (size_t i = 1; i + 1 < n; ++i) {
    const double h0 = std::atan2(path_[i].y_m - path_[i - 1].y_m, path_[i].x_m - path_[i - 1].x_m);
    const double h1 = std::atan2(path_[i + 1].y_m - path_[i].y_m, path_[i + 1].x_m - path_[i].x_m);
    stop_[i] = std::fabs(WrapAngle(h1 - h0)) > params_.corner_stop_rad;
  }
  if (n > 0) stop_[n - 1] = true;
  seg_ = 0;
  t_ = 0;
  stop_at_ = n > 1 ? NextStop(0) : 0;
  turning_ = false;
  arrived_ = false;
}

size_t PathFollower::NextStop(size_t vertex) const {
  for (size_t i = vertex + 1; i < path_.size(); ++i) {
    if (stop_[i]) return i;
  }
  return path_.size() - 1;
}

double PathFollower::Along(size_t seg, double t) const {
  if (seg + 1 >= path_.size()) return cum_m_.back();
  return cum_m_[seg] + t * (cum_m_[seg + 1] - cum_m_[seg]);
}

Point2 PathFollower::PointAt(double s_m) const {
  size_t i = seg_;
  while (i + 2 < path_.size() && cum_m_[i + 1] < s_m) ++i;
  const double len = cum_m_[i + 1] - cum_m_[i];
  const double t = len > 0 ? std::clamp((s_m - cum_m_[i]) / len, 0.0, 1.0) : 1.0;
  const Point2 a = path_[i], b = path_[i + 1];
  return {a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
}

PathFollower::Projection PathFollower::Project(Point2 p) const {
  Projection best;
  best.dist_m = -1;
  // Only the current section: it bends gently, so the nearest point there
  // cannot jump to a later leg of a path that folds back on itself.
  for (size_t i = seg_; i < stop_at_; ++i) {
    const Point2 a = path_[i], b = path_[i + 1];
    const double ex = b.x_m - a.x_m, ey = b.y_m - a.y_m;
    const double len2 = ex * ex + ey * ey;
    const double raw = ((p.x_m - a.x_m) * ex + (p.y_m - a.y_m) * ey) / len2;
    const double t = std::clamp(raw, 0.0, 1.0);
    const double d = std::hypot(a.x_m + t * ex - p.x_m, a.y_m + t * ey - p.y_m);
    if (best.dist_m < 0 || d < best.dist_m) best = {i, t, raw, d};
  }
  return best;
}

Twist PathFollower::TurnInPlace(double error_rad) const {
  double w = std::clamp(params_.turn_gain_1_s * error_rad, -params_.omega_max_rad_s,
                        params_.omega_max_rad_s);
  if (std::fabs(w) < params_.turn_min_rad_s) w = std::copysign(params_.turn_min_rad_s, error_rad);
  return {0, w};
}

Twist PathFollower::Pursue(Point2 tr, double stop_dist_m) const {
  const double l2 = tr.x_m * tr.x_m + tr.y_m * tr.y_m;
  const double kappa = l2 > 1e-12 ? 2 * tr.y_m / l2 : 0;
  double v = params_.cruise_m_s / (1 + params_.curvature_gain_m * std::fabs(kappa));
  const double vmin = params_.min_m_s;
  v = std::min(v, std::sqrt(vmin * vmin + 2 * params_.decel_m_s2 * std::max(stop_dist_m, 0.0)));
  v = std::max(v, vmin);
  double w = v * kappa;
  if (std::fabs(w) > params_.omega_max_rad_s) {
    v *= params_.omega_max_rad_s / std::fabs(w);
    w = std::copysign(params_.omega_max_rad_s, w);
  }
  return {v, w};
}

FollowOutput PathFollower::Update(const Pose2& pose, const Twist& current) {
  FollowOutput out;
  const Point2 here{pose.x_m, pose.y_m};
  if (path_.empty()) return out;
  // A lone goal point: make it a segment from here, so the same logic runs.
  if (path_.size() == 1 && !arrived_) {
    if (Dist(here, path_[0]) <= params_.goal_tolerance_m) {
      arrived_ = true;
    } else {
      SetPath({here, path_[0]});
    }
  }
  const Point2 goal = path_.back();
  out.goal_distance_m = Dist(here, goal);
  out.target = goal;
  if (arrived_) {
    out.mode = FollowMode::kArrived;
    return out;
  }

  Projection proj = Project(here);
  // Advance past every stop vertex already reached.
  while (stop_at_ + 1 < path_.size()) {
    const bool passed = proj.seg + 1 == stop_at_ && proj.raw_t >= 1;
    if (!passed && Dist(here, path_[stop_at_]) >= params_.vertex_tolerance_m) break;
    seg_ = stop_at_;
    stop_at_ = NextStop(stop_at_);
    proj = Project(here);
  }
  seg_ = proj.seg;
  t_ = proj.t;
  const double s_here = Along(seg_, t_);
  out.cross_track_m = proj.dist_m;
  out.remaining_m = cum_m_.back() - s_here;
  const bool last_section = stop_at_ + 1 == path_.size();

  if (last_section && (out.remaining_m < params_.final_approach_m ||
                       out.goal_distance_m < params_.final_approach_m)) {
    const Point2 tr = ToRobotFrame(pose, goal);
    const double d = out.goal_distance_m;
    if (d < 0.25 * params_.goal_tolerance_m || (tr.x_m <= 0 && d < params_.goal_tolerance_m)) {
      arrived_ = true;
      out.mode = FollowMode::kArrived;
      return out;
    }
    const double alpha = std::atan2(tr.y_m, tr.x_m);
    turning_ = turning_ ? std::fabs(alpha) >= params_.turn_exit_rad
                        : std::fabs(alpha) > params_.turn_enter_rad;
    if (turning_) {
      out.mode = FollowMode::kTurn;
      out.twist = TurnInPlace(alpha);
      return out;
    }
    // The arc through the goal tangent to the heading reaches it exactly;
    // the speed falls with the distance so the last step overshoots little.
    const double vmin = params_.min_m_s;
    double v = std::clamp(params_.final_gain_1_s * d, vmin, params_.cruise_m_s);
    v = std::min(v, std::sqrt(vmin * vmin + 2 * params_.decel_m_s2 * d));
    double w = v * 2 * tr.y_m / (d * d);
    if (std::fabs(w) > params_.omega_max_rad_s) {
      v *= params_.omega_max_rad_s / std::fabs(w);
      w = std::copysign(params_.omega_max_rad_s, w);
    }
    out.mode = FollowMode::kFinal;
    out.twist = {v, w};
    return out;
  }

  // Lookahead grows with speed (stability) and never passes the next stop
  // point, so the robot brakes onto a sharp vertex instead of cutting it.
  const double lookahead = std::clamp(std::fabs(current.v_m_s) * params_.lookahead_s,
                                      params_.lookahead_min_m, params_.lookahead_max_m);
  const double s_stop = cum_m_[stop_at_];
  out.target = PointAt(std::min(s_here + lookahead, s_stop));
  const Point2 tr = ToRobotFrame(pose, out.target);
  const double alpha = std::atan2(tr.y_m, tr.x_m);
  turning_ = turning_ ? std::fabs(alpha) >= params_.turn_exit_rad
                      : std::fabs(alpha) > params_.turn_enter_rad;
  if (turning_) {
    out.mode = FollowMode::kTurn;
    out.twist = TurnInPlace(alpha);
    return out;
  }
  out.mode = FollowMode::kTrack;
  out.twist = Pursue(tr, s_stop - s_here);
  return out;
}

}  // namespace khep::control
