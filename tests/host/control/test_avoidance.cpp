// control/avoidance: per-sensor baselines, the override rules on hand-made
// signals, and in closed loop: a follower told to drive through a wall is
// stopped short of it and turned away.
#include <cmath>
#include <cstdio>

#include "khep/control/avoidance.hpp"
#include "khep/control/follower.hpp"
#include "unicycle_sim.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::testing::UnicycleSim;

void test_baseline_learns_each_floor(void** state) {
  (void)state;
  IrBaseline b;
  const IrReadings far = {40, 150, 60, 110, 20, 180, 90, 70};
  for (int i = 0; i < 10; ++i) b.Update(far, 20);
  for (int i = 0; i < kIrCount; ++i) assert_true(std::fabs(b.baseline(i) - far[i]) < 0.5);
  IrReadings near = far;
  near[2] = 60 + 370;  // 20 mm from a white wall
  const IrSignals s = b.Signals(near);
  assert_int_equal(s[2], 370);
  assert_int_equal(s[0], 0);
  // A floor above max_baseline is not believed (started beside a wall).
  IrBaseline c;
  c.Update({900, 0, 0, 0, 0, 0, 0, 0}, 20);
  assert_true(c.baseline(0) <= 220);
}

void test_clear_readings_change_nothing(void** state) {
  (void)state;
  Avoidance a;
  const AvoidanceOutput out = a.Apply(IrSignals{}, {0.2, 0.3}, 0);
  assert_false(out.active);
  assert_true(out.twist.v_m_s == 0.2 && out.twist.omega_rad_s == 0.3);
}

void test_obstacle_front_left_slows_and_turns_right(void** state) {
  (void)state;
  Avoidance a;
  IrSignals s{};
  s[1] = 300;
  s[2] = 200;
  const AvoidanceOutput out = a.Apply(s, {0.2, 0}, 1000);
  assert_true(out.active);
  assert_true(out.twist.v_m_s < 0.2 && out.twist.v_m_s >= 0);
  assert_true(out.twist.omega_rad_s < 0);
  // Blocked head-on, more room on the right: stop and turn right.
  s = IrSignals{};
  s[2] = s[3] = 600;
  s[0] = 800;
  const AvoidanceOutput head_on = a.Apply(s, {0.2, 0}, 1020);
  assert_true(head_on.front_blocked);
  assert_true(head_on.twist.v_m_s == 0);
  assert_true(head_on.twist.omega_rad_s < 0);
  // Turning in place is never overridden; reversing watches the rear.
  assert_false(a.Apply(s, {0, 1.0}, 1040).active);
  IrSignals rear{};
  rear[6] = rear[7] = 600;
  const AvoidanceOutput back = a.Apply(rear, {-0.05, 0}, 1060);
  assert_true(back.rear_blocked);
  assert_true(back.twist.v_m_s == 0);
  // recently_active holds for hold_ms after the last override.
  assert_true(a.Apply(IrSignals{}, {0.2, 0}, 1060 + 300).recently_active);
  assert_false(a.Apply(IrSignals{}, {0.2, 0}, 1060 + 500).recently_active);
}

// The path runs straight through a wall 0.25 m ahead: the follower alone
// would drive into it; with avoidance the body never touches it.
double DriveAtWall(bool avoid, bool* overridden) {
  UnicycleSim sim;
  sim.walls.push_back({0.25, -0.5, 0.25, 0.5});
  PathFollower follower;
  follower.SetPath({{0, 0}, {0.6, 0.02}});
  SpeedLimiter limiter;
  IrBaseline baseline;
  Avoidance avoidance;
  *overridden = false;
  for (int t = 0; t < 6000; t += 20) {
    const IrReadings ir = sim.Ir();
    baseline.Update(ir, 20);
    const WheelCommand prev = limiter.last();
    const FollowOutput f =
        follower.Update(sim.pose, TwistFromWheels(prev.left, prev.right, sim.drive));
    Twist want = f.twist;
    if (avoid) {
      const AvoidanceOutput a =
          avoidance.Apply(baseline.Signals(ir), want, static_cast<uint32_t>(t));
      *overridden |= a.active;
      want = a.twist;
    }
    sim.Step(limiter.Limit(CommandFromTwist(want, sim.drive), 20), 20);
  }
  return sim.min_wall_clearance_m;
}

void test_avoidance_overrides_the_follower_near_a_wall(void** state) {
  (void)state;
  bool overridden = false;
  const double without = DriveAtWall(false, &overridden);
  assert_false(overridden);
  const double with = DriveAtWall(true, &overridden);
  std::printf("wall clearance: follower alone %.1f mm, with avoidance %.1f mm\n", without * 1e3,
              with * 1e3);
  assert_true(without < 0);  // the kinematic sim lets it drive into the wall
  assert_true(overridden);
  assert_true(with > 0.008);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_baseline_learns_each_floor),
      cmocka_unit_test(test_clear_readings_change_nothing),
      cmocka_unit_test(test_obstacle_front_left_slows_and_turns_right),
      cmocka_unit_test(test_avoidance_overrides_the_follower_near_a_wall),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
