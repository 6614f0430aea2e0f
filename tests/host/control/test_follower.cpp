// control/follower in closed loop with the kinematic simulation: converges
// onto a straight and an L-shaped path, stops within tolerance of the goal,
// turns in place when the heading is wrong, and every command sent obeys the
// speed and acceleration limits.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "khep/control/follower.hpp"
#include "unicycle_sim.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::kPi;
using khep::Pose2;
using khep::testing::UnicycleSim;

constexpr int kStepMs = 20;  // the telemetry period

struct Run {
  bool arrived = false;
  double final_error_m = 0;    // true distance to the goal after the robot stopped
  int ms = 0;                  // time to arrive
  int turn_episodes = 0;       // separate stretches of kTurn
  double max_path_dev_m = 0;   // distance from the path polyline, after 5 cm
  double min_dist_to_m = 1e9;  // closest approach to `probe`
  bool limits_ok = true;
  double max_speed_m_s = 0;
};

double SegDist(Point2 a, Point2 b, Point2 p) {
  const double ex = b.x_m - a.x_m, ey = b.y_m - a.y_m;
  double t = ((p.x_m - a.x_m) * ex + (p.y_m - a.y_m) * ey) / (ex * ex + ey * ey);
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  return std::hypot(a.x_m + t * ex - p.x_m, a.y_m + t * ey - p.y_m);
}

double PathDist(const std::vector<Point2>& path, Point2 p) {
  double best = 1e9;
  for (size_t i = 1; i < path.size(); ++i) best = std::fmin(best, SegDist(path[i - 1], path[i], p));
  return best;
}

Run Follow(const std::vector<Point2>& path, Pose2 start, const FollowerParams& fp = {},
           const SpeedLimits& lim = {}, Point2 probe = {}) {
  UnicycleSim sim;
  sim.pose = start;
  PathFollower follower(fp);
  follower.SetPath(path);
  SpeedLimiter limiter(lim);
  Run run;
  bool was_turning = false;
  double travelled = 0;
  Point2 last{start.x_m, start.y_m};
  for (int t = 0; t < 60000; t += kStepMs) {
    const WheelCommand prev = limiter.last();
    const FollowOutput out =
        follower.Update(sim.pose, TwistFromWheels(prev.left, prev.right, sim.drive));
    if (out.mode == FollowMode::kTurn && !was_turning) ++run.turn_episodes;
    was_turning = out.mode == FollowMode::kTurn;
    const WheelCommand cmd = limiter.Limit(CommandFromTwist(out.twist, sim.drive), kStepMs);
    const int step = limiter.MaxStepUnits(kStepMs);
    if (std::abs(cmd.left) > lim.speed_max_units || std::abs(cmd.right) > lim.speed_max_units ||
        std::abs(cmd.left - prev.left) > step || std::abs(cmd.right - prev.right) > step) {
      run.limits_ok = false;
    }
    run.max_speed_m_s = std::fmax(run.max_speed_m_s,
                                  std::fabs(TwistFromWheels(cmd.left, cmd.right, sim.drive).v_m_s));
    if (out.mode == FollowMode::kArrived) {
      run.arrived = true;
      run.ms = t;
      break;
    }
    sim.Step(cmd, kStepMs);
    const Point2 here{sim.pose.x_m, sim.pose.y_m};
    travelled += std::hypot(here.x_m - last.x_m, here.y_m - last.y_m);
    last = here;
    if (travelled > 0.05) run.max_path_dev_m = std::fmax(run.max_path_dev_m, PathDist(path, here));
    run.min_dist_to_m =
        std::fmin(run.min_dist_to_m, std::hypot(here.x_m - probe.x_m, here.y_m - probe.y_m));
  }
  // Let the wheels come to rest (the limiter ramps them down) and measure.
  for (int t = 0; t < 500; t += kStepMs) sim.Step(limiter.Limit({0, 0}, kStepMs), kStepMs);
  run.final_error_m = std::hypot(sim.pose.x_m - path.back().x_m, sim.pose.y_m - path.back().y_m);
  return run;
}

void test_straight_path_converges_and_stops(void** state) {
  (void)state;
  // Start 2 cm beside the path, heading slightly off.
  const Run run = Follow({{0, 0}, {0.6, 0}}, {0.0, 0.02, 0.15});
  std::printf(
      "straight: arrived %d in %d ms, final error %.1f mm, max dev %.1f mm, vmax %.3f m/s\n",
      run.arrived, run.ms, run.final_error_m * 1e3, run.max_path_dev_m * 1e3, run.max_speed_m_s);
  assert_true(run.arrived);
  assert_true(run.limits_ok);
  assert_true(run.final_error_m < 0.01);
  assert_true(run.max_path_dev_m < 0.025);
  assert_true(run.max_speed_m_s > 0.15);  // it does reach cruise speed
  assert_true(run.ms < 8000);
}

void test_l_path_turns_once_at_the_corner(void** state) {
  (void)state;
  const std::vector<Point2> path = {{0, 0}, {0.4, 0}, {0.4, 0.3}};
  const Run run = Follow(path, {0, 0, 0}, {}, {}, {0.4, 0});
  std::printf(
      "L: arrived %d in %d ms, final error %.1f mm, max dev %.1f mm, corner %.1f mm, "
      "turns %d\n",
      run.arrived, run.ms, run.final_error_m * 1e3, run.max_path_dev_m * 1e3,
      run.min_dist_to_m * 1e3, run.turn_episodes);
  assert_true(run.arrived);
  assert_true(run.limits_ok);
  assert_true(run.final_error_m < 0.01);
  assert_true(run.min_dist_to_m < 0.015);  // it drove onto the corner...
  assert_int_equal(run.turn_episodes, 1);  // ...and turned there, in place, once
  assert_true(run.max_path_dev_m < 0.02);
}

void test_tight_limits_are_respected(void** state) {
  (void)state;
  SpeedLimits lim;
  lim.speed_max_units = 10;
  lim.accel_max_units_s = 50;
  const Run run = Follow({{0, 0}, {0.3, 0}, {0.3, -0.2}}, {0, 0, 0}, {}, lim);
  assert_true(run.arrived);
  assert_true(run.limits_ok);
  assert_true(run.max_speed_m_s <= 10 * 0.008 + 1e-9);
  assert_true(run.final_error_m < 0.01);
}

void test_turns_in_place_when_heading_is_wrong(void** state) {
  (void)state;
  PathFollower f;
  f.SetPath({{0, 0}, {0.5, 0}});
  const FollowOutput out = f.Update({0, 0, 3.0}, {});
  assert_int_equal(static_cast<int>(out.mode), static_cast<int>(FollowMode::kTurn));
  assert_true(out.twist.v_m_s == 0);
  assert_true(out.twist.omega_rad_s < 0);  // 3.0 rad -> shorter way is clockwise
  // Closed loop: the robot turns round almost on the spot before it leaves.
  const Run run = Follow({{0, 0}, {0.5, 0}}, {0, 0, 3.0});
  assert_true(run.arrived);
  assert_int_equal(run.turn_episodes, 1);
  assert_true(run.final_error_m < 0.01);
}

void test_slows_down_for_the_goal_and_for_turns(void** state) {
  (void)state;
  PathFollower f;
  f.SetPath({{0, 0}, {1.0, 0}});
  const double far = f.Update({0.2, 0, 0}, {0.2, 0}).twist.v_m_s;
  f.SetPath({{0, 0}, {1.0, 0}});
  const double near = f.Update({0.95, 0, 0}, {0.2, 0}).twist.v_m_s;
  assert_true(far > 0.15);
  assert_true(near < 0.5 * far);
  // Off to the side: the curvature slows it.
  f.SetPath({{0, 0}, {1.0, 0}});
  const FollowOutput off = f.Update({0.2, 0.03, 0}, {0.2, 0});
  assert_true(off.twist.v_m_s < far);
  assert_true(off.twist.omega_rad_s < 0);  // steers back toward the path
  assert_true(std::fabs(off.cross_track_m - 0.03) < 1e-9);
}

void test_gentle_bends_are_not_stop_points(void** state) {
  (void)state;
  // A 10 degree bend: no turn in place, no stop.
  const double a = 10 * kPi / 180;
  const Run run =
      Follow({{0, 0}, {0.3, 0}, {0.3 + 0.3 * std::cos(a), 0.3 * std::sin(a)}}, {0, 0, 0});
  assert_true(run.arrived);
  assert_int_equal(run.turn_episodes, 0);
  assert_true(run.final_error_m < 0.01);
}

void test_single_point_and_empty_paths(void** state) {
  (void)state;
  PathFollower f;
  FollowOutput out = f.Update({0, 0, 0}, {});
  assert_int_equal(static_cast<int>(out.mode), static_cast<int>(FollowMode::kIdle));
  assert_true(out.twist.v_m_s == 0 && out.twist.omega_rad_s == 0);
  const Run run = Follow({{0.2, 0.1}}, {0, 0, 0});
  assert_true(run.arrived);
  assert_true(run.final_error_m < 0.01);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_straight_path_converges_and_stops),
      cmocka_unit_test(test_l_path_turns_once_at_the_corner),
      cmocka_unit_test(test_tight_limits_are_respected),
      cmocka_unit_test(test_turns_in_place_when_heading_is_wrong),
      cmocka_unit_test(test_slows_down_for_the_goal_and_for_turns),
      cmocka_unit_test(test_gentle_bends_are_not_stop_points),
      cmocka_unit_test(test_single_point_and_empty_paths),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
