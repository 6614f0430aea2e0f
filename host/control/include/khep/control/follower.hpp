// Path follower: pure pursuit (Coulter, "Implementation of the Pure Pursuit
// Path Tracking Algorithm", CMU-RI-TR-92-01, 1992) with three additions for
// a small differential-drive robot whose odometry suffers at every turn:
//
//  1. Stop vertices. A smoothed A* path is a polyline; at a vertex that bends
//     by more than corner_stop_rad the follower does not cut the corner: it
//     brakes onto the vertex (v <= sqrt(2 a d)), then turns in place onto the
//     next segment. Gentle vertices are rounded by pure pursuit as usual.
//  2. Turn in place. Whenever the heading error to the steering point
//     exceeds turn_enter_rad the robot stops translating and rotates until
//     the error is below turn_exit_rad (hysteresis), so the robot makes few,
//     clean turns instead of long arcs.
//  3. Final approach. Within final_approach_m of the goal the robot steers at
//     the goal itself on a circular arc (curvature 2 y / d^2) with speed
//     proportional to the distance, never below min_m_s, and stops for good
//     ("arrived") within a quarter of goal_tolerance_m, or within
//     goal_tolerance_m once the goal is abeam or behind (it would only pass
//     it further). A goal passed wide of the tolerance is turned back to.
//
// Speeds: v <= cruise_m_s, v <= cruise / (1 + curvature_gain_m |kappa|)
// (slow in turns), |omega| <= omega_max_rad_s, v <= sqrt(min^2 + 2 decel d)
// before every stop point (vertex or goal). The output is a Twist; the
// caller converts it to wheel units and passes it through SpeedLimiter
// (drive.hpp), which enforces the wheel speed and acceleration limits on
// what is actually sent. Keep decel_m_s2 below the limiter's acceleration
// so the braking profile is never cut short.
//
// The follower is time-free (a pure function of the path, its own progress
// and the pose it is given), so it is deterministic for a replayed log.
#pragma once

#include <cstddef>
#include <vector>

#include "khep/control/drive.hpp"

namespace khep::control {

struct FollowerParams {
  double cruise_m_s = 0.20;       // top forward speed (25 units at 0.08 mm)
  double min_m_s = 0.016;         // crawl speed onto stop points (2 units)
  double omega_max_rad_s = 2.5;   // turn-rate cap
  double decel_m_s2 = 0.5;        // braking profile onto stop points
  double lookahead_min_m = 0.04;  // lookahead = clamp(v * lookahead_s, min, max)
  double lookahead_max_m = 0.10;
  double lookahead_s = 0.35;
  double curvature_gain_m = 0.04;    // v <= cruise / (1 + gain * |kappa|)
  double turn_enter_rad = 0.70;      // heading error that starts a turn in place
  double turn_exit_rad = 0.08;       // ... and the one that ends it
  double turn_gain_1_s = 3.0;        // omega = gain * error while turning in place
  double turn_min_rad_s = 0.6;       // never slower (2 units per wheel nominal)
  double corner_stop_rad = 0.52;     // vertices bending more (30 deg) are stop points
  double vertex_tolerance_m = 0.01;  // a stop vertex is reached within this
  double final_approach_m = 0.08;    // distance to the goal that starts the approach
  double goal_tolerance_m = 0.01;    // arrival tolerance (file comment; aim well inside 10 cm)
  double final_gain_1_s = 1.5;       // v = gain * distance in the final approach
};

enum class FollowMode {
  kIdle,     // no path
  kTrack,    // pure pursuit along the path
  kTurn,     // turning in place onto the path
  kFinal,    // final approach onto the goal
  kArrived,  // stopped at the goal; stays until a new path is set
};
const char* ToString(FollowMode m);

struct FollowOutput {
  Twist twist;  // wanted body velocity
  FollowMode mode = FollowMode::kIdle;
  double cross_track_m = 0;    // distance from the pose to the path, metres
  double remaining_m = 0;      // path length left to the goal, metres
  double goal_distance_m = 0;  // straight-line distance to the goal
  Point2 target;               // the point steered at (lookahead or vertex)
};

class PathFollower {
 public:
  explicit PathFollower(const FollowerParams& params = {}) : params_(params) {}

  // A new path in the map frame, start to goal (the start is normally the
  // robot's position). Consecutive duplicate points are dropped; a path of
  // one point is reached from wherever the robot is. Resets progress and
  // the turn-in-place state; an empty path clears (kIdle).
  void SetPath(std::vector<Point2> path);
  void Clear() { SetPath({}); }

  // One control step: the current pose estimate and the robot's current
  // body velocity (from the last command sent; sets the lookahead).
  FollowOutput Update(const Pose2& pose, const Twist& current);

  const std::vector<Point2>& path() const { return path_; }
  bool has_path() const { return !path_.empty(); }
  bool arrived() const { return arrived_; }
  // The goal (last path point); meaningful only with has_path().
  Point2 goal() const { return path_.empty() ? Point2{} : path_.back(); }
  const FollowerParams& params() const { return params_; }
  // Per path vertex: a stop point (a corner bending more than
  // corner_stop_rad, or the goal).
  const std::vector<bool>& stop_vertices() const { return stop_; }

 private:
  struct Projection {
    size_t seg = 0;
    double t = 0;       // clamped to [0, 1] on seg
    double raw_t = 0;   // unclamped, for "passed the vertex"
    double dist_m = 0;  // pose to the projected point
  };
  Projection Project(Point2 p) const;
  double Along(size_t seg, double t) const;  // path length from the start
  Point2 PointAt(double s_m) const;          // point at path length s
  size_t NextStop(size_t vertex) const;      // first stop vertex after vertex
  Twist TurnInPlace(double error_rad) const;
  Twist Pursue(Point2 target_robot, double stop_dist_m) const;

  FollowerParams params_;
  std::vector<Point2> path_;
  std::vector<double> cum_m_;  // path length up to each vertex
  std::vector<bool> stop_;     // vertex is a stop point
  size_t seg_ = 0;             // current segment
  double t_ = 0;               // progress on it
  size_t stop_at_ = 0;         // vertex ending the current section
  bool turning_ = false;
  bool arrived_ = false;
};

}  // namespace khep::control
