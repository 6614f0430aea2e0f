// control/wall_follow: side choice and phases on hand-made signals, and in
// closed loop (follower + avoidance + limiter, as the mission runs them) in
// the kinematic simulation: from open floor to a wall, along it at a
// steady distance, round inner and outer corners, never touching a wall.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "khep/control/avoidance.hpp"
#include "khep/control/wall_follow.hpp"
#include "unicycle_sim.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::kPi;
using khep::Pose2;
using khep::WrapAngle;
using khep::testing::UnicycleSim;
using khep::testing::Wall;

constexpr int kStepMs = 20;

void test_side_choice_and_seeing(void** state) {
  (void)state;
  IrSignals s{};
  assert_false(WallFollower::SeesWall(s, 80));
  assert_int_equal(WallFollower::NearerSide(s), 1);  // tie: left
  s[5] = 200;
  s[4] = 60;
  assert_true(WallFollower::SeesWall(s, 80));
  assert_int_equal(WallFollower::NearerSide(s), -1);
  s[6] = 900;  // the rear sensors are not "a wall to follow"
  s[5] = s[4] = 0;
  assert_false(WallFollower::SeesWall(s, 80));
}

void test_phases_on_signals(void** state) {
  (void)state;
  WallFollower f;
  f.Start(0, 0);
  IrSignals s{};
  Twist t = f.Update(s, 0, 0);
  assert_true(f.phase() == WallPhase::kSeek);
  assert_true(t.v_m_s > 0 && t.omega_rad_s == 0);  // straight on
  // A wall on the right at the target nearness: follow it, straight.
  s[5] = 200;
  s[4] = 60;
  t = f.Update(s, 100, 100);
  assert_true(f.phase() == WallPhase::kFollow);
  assert_int_equal(f.side(), -1);
  assert_true(std::fabs(t.omega_rad_s) < 0.1 && t.v_m_s > 0);
  // Too near: turn away (left, for a wall on the right); too far: toward it.
  s[5] = 500;
  assert_true(f.Update(s, 200, 200).omega_rad_s > 0.3);
  s[5] = 90;
  s[4] = 20;
  assert_true(f.Update(s, 300, 300).omega_rad_s < -0.3);
  // Inner corner: turn in place away from the wall until the front clears.
  s[5] = 200;
  s[4] = 60;
  s[2] = s[3] = 300;
  t = f.Update(s, 400, 400);
  assert_true(f.phase() == WallPhase::kCorner);
  assert_true(t.v_m_s == 0 && t.omega_rad_s > 0);
  s[2] = s[3] = 100;  // between clear and corner: still turning
  assert_true(f.Update(s, 400, 400).v_m_s == 0);
  s[2] = s[3] = 0;
  assert_true(f.Update(s, 400, 400).v_m_s > 0);
  // The wall ends: straight on past the corner, then turns in place toward
  // the side (right) with straight stretches between, never an arc; after
  // lost_max_turns turns without the wall, seek straight on.
  s[5] = s[4] = 0;
  int32_t left = 400, right = 400;
  t = f.Update(s, left, right);
  assert_true(f.phase() == WallPhase::kLost);
  assert_true(t.omega_rad_s == 0 && t.v_m_s > 0);
  int turns = 0, straight_steps = 0;
  bool turning = false;
  for (int i = 0; i < 400 && f.phase() == WallPhase::kLost; ++i) {
    assert_true(t.v_m_s == 0 || t.omega_rad_s == 0);  // straight or in place
    if (t.v_m_s == 0) {
      assert_true(t.omega_rad_s < 0);
      turns += !turning;
      turning = true;
      left += 20;  // clockwise in place
      right -= 20;
    } else {
      turning = false;
      ++straight_steps;
      left += 100;  // 8 mm
      right += 100;
    }
    t = f.Update(s, left, right);
  }
  assert_true(f.phase() == WallPhase::kSeek);
  assert_int_equal(f.side(), 0);
  assert_int_equal(turns, f.params().lost_max_turns);
  assert_true(straight_steps >= 8 + 2 * 12);  // 6 cm, then 10 cm after each turn but the last
  // The follow is bounded by travel along walls.
  assert_true(f.followed_m() > 0.3);
  assert_false(f.done());
}

struct Loop {
  UnicycleSim sim;
  WallFollower follower;
  IrBaseline baseline;
  Avoidance avoidance;
  SpeedLimiter limiter;
  uint32_t t_ms = 0;
  double min_clearance_following_m = 1e9;
  int follow_steps = 0, far_steps = 0;  // far: following but > 60 mm off every wall

  void Run(int ms) {
    for (int k = 0; k < ms / kStepMs; ++k) {
      const IrReadings ir = sim.Ir();
      baseline.Update(ir, kStepMs);
      const IrSignals s = baseline.Signals(ir);
      Twist want = follower.Update(s, sim.left_pulses(), sim.right_pulses());
      want = avoidance.Apply(s, want, t_ms).twist;
      const WheelCommand cmd = limiter.Limit(CommandFromTwist(want, sim.drive), kStepMs);
      sim.Step(cmd, kStepMs);
      t_ms += kStepMs;
      if (follower.phase() != WallPhase::kSeek) {
        ++follow_steps;
        min_clearance_following_m = std::fmin(min_clearance_following_m, sim.Clearance());
        far_steps += sim.Clearance() > 0.06;
      }
    }
  }
};

// A rectangular room: seek from the middle, then along the walls and round
// the inner corners, at a steady distance, without contact.
void test_follows_a_room_round_its_corners(void** state) {
  (void)state;
  Loop l;
  const double w = 0.9, h = 0.6;
  l.sim.walls = {{0, 0, w, 0}, {w, 0, w, h}, {w, h, 0, h}, {0, h, 0, 0}};
  l.sim.pose = {0.45, 0.30, 0.4};
  WallFollowParams wp;
  wp.follow_max_m = 3.0;  // about once round
  l.follower = WallFollower(wp, DriveParams{});
  for (int k = 0; k < 50; ++k) {  // floors first (the robot sees no wall here)
    l.baseline.Update(l.sim.Ir(), kStepMs);
  }
  l.follower.Start(l.sim.left_pulses(), l.sim.right_pulses());
  l.Run(8000);
  assert_true(l.follower.phase() != WallPhase::kSeek);
  const int side = l.follower.side();
  assert_true(side != 0);
  // Visit every wall: the robot passes near each of the four sides.
  bool near[4] = {false, false, false, false};
  for (int k = 0; k < 60 && !l.follower.done(); ++k) {
    l.Run(1000);
    const Pose2& p = l.sim.pose;
    if (std::getenv("KHEP_TRACE"))
      std::printf("  %.3f %.3f %.2f %s\n", p.x_m, p.y_m, p.theta_rad, ToString(l.follower.phase()));
    near[0] |= p.y_m < 0.08;
    near[1] |= p.x_m > w - 0.08;
    near[2] |= p.y_m > h - 0.08;
    near[3] |= p.x_m < 0.08;
  }
  std::printf("room: followed %.2f m, side %d, min clearance %.1f mm, far %d of %d steps\n",
              l.follower.followed_m(), side, l.min_clearance_following_m * 1e3, l.far_steps,
              l.follow_steps);
  assert_true(l.follower.done());
  assert_true(near[0] && near[1] && near[2] && near[3]);
  assert_int_equal(l.follower.side(), side);  // one side all the way round
  assert_true(l.min_clearance_following_m > 0.004);
  assert_true(l.far_steps * 10 < l.follow_steps);  // mostly within the IR's reach
}

// An L-shaped room (an outer corner at the inside of the L) and a wheel
// base 4 % off nominal: IR only, so it still goes round without contact.
void test_outer_corner_and_off_nominal_robot(void** state) {
  (void)state;
  Loop l;
  l.sim.drive.wheel_base_m *= 1.04;  // the follower still uses the nominal base
  // L: (0,0)-(1,0)-(1,0.4)-(0.4,0.4)-(0.4,1)-(0,1).
  l.sim.walls = {{0, 0, 1, 0},       {1, 0, 1, 0.4}, {1, 0.4, 0.4, 0.4},
                 {0.4, 0.4, 0.4, 1}, {0.4, 1, 0, 1}, {0, 1, 0, 0}};
  l.sim.pose = {0.2, 0.2, 0};
  for (int k = 0; k < 50; ++k) l.baseline.Update(l.sim.Ir(), kStepMs);
  WallFollowParams wp;
  wp.follow_max_m = 3.5;  // past the outer corner whichever way round
  l.follower = WallFollower(wp, DriveParams{});
  l.follower.Start(l.sim.left_pulses(), l.sim.right_pulses());
  bool passed_outer = false;
  for (int k = 0; k < 90 && !l.follower.done(); ++k) {
    l.Run(1000);
    if (std::getenv("KHEP_TRACE"))
      std::printf("  %.3f %.3f %.2f %s\n", l.sim.pose.x_m, l.sim.pose.y_m, l.sim.pose.theta_rad,
                  ToString(l.follower.phase()));
    // Beside the inner walls of the L, near the outer corner (0.4, 0.4).
    const Pose2& p = l.sim.pose;
    passed_outer |= std::hypot(p.x_m - 0.4, p.y_m - 0.4) < 0.12 && l.sim.Clearance() < 0.05;
  }
  std::printf("L room: followed %.2f m, min clearance %.1f mm, far %d of %d steps\n",
              l.follower.followed_m(), l.min_clearance_following_m * 1e3, l.far_steps,
              l.follow_steps);
  assert_true(l.follower.done());
  assert_true(passed_outer);
  assert_true(l.min_clearance_following_m > 0.004);
  assert_true(l.far_steps * 5 < l.follow_steps);
}

// The end of a 1 cm wall (a stub, a door post): round it with turns in
// place and straight stretches, on to its far face, without contact.
void test_rounds_the_end_of_a_thin_wall(void** state) {
  (void)state;
  Loop l;
  l.sim.walls = {{0.5, 0, 1.5, 0}, {1.5, 0, 1.5, -0.01}, {1.5, -0.01, 0.5, -0.01}};
  l.sim.pose = {1.3, 0.065, 0};
  for (int k = 0; k < 50; ++k) l.baseline.Update(l.sim.Ir(), kStepMs);
  l.follower.Start(l.sim.left_pulses(), l.sim.right_pulses(), -1);  // wall on the right
  l.Run(12000);
  const Pose2& p = l.sim.pose;
  std::printf("thin wall: at (%.3f, %.3f, %.2f), %s, min clearance %.1f mm\n", p.x_m, p.y_m,
              p.theta_rad, ToString(l.follower.phase()), l.min_clearance_following_m * 1e3);
  assert_true(l.min_clearance_following_m > 0.004);
  assert_true(p.y_m < -0.03 && p.x_m < 1.45);                  // on the far side...
  assert_true(std::fabs(WrapAngle(p.theta_rad - kPi)) < 0.5);  // ...going back along it
  assert_true(l.follower.phase() == WallPhase::kFollow);
  assert_int_equal(l.follower.side(), -1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_side_choice_and_seeing),
      cmocka_unit_test(test_phases_on_signals),
      cmocka_unit_test(test_follows_a_room_round_its_corners),
      cmocka_unit_test(test_outer_corner_and_off_nominal_robot),
      cmocka_unit_test(test_rounds_the_end_of_a_thin_wall),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
