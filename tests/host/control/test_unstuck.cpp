// control/unstuck: stall detection from commands vs encoders, blocked-ahead
// from saturated front IR, and the back-off-and-turn manoeuvre on encoders.
#include <cmath>
#include <cstdio>

#include "khep/control/unstuck.hpp"
#include "unicycle_sim.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::testing::UnicycleSim;

const IrReadings kClear = {80, 80, 80, 80, 80, 80, 80, 80};

void test_stall_when_encoders_stay_still(void** state) {
  (void)state;
  StallDetector d;
  const WheelCommand go{10, 10};
  int fired_at = -1;
  for (int t = 0; t <= 2000; t += 20) {
    if (d.Update(static_cast<uint32_t>(t), go, 1234, -77, kClear) == StuckReason::kStall) {
      fired_at = t;
      break;
    }
  }
  assert_true(fired_at >= 800 && fired_at <= 1000);
}

void test_no_stall_while_moving_or_idle(void** state) {
  (void)state;
  StallDetector d;
  // Moving at 10 units: 10 pulses per 10 ms, with encoders wrapping.
  int32_t enc = INT32_MAX - 500;
  for (int t = 0; t <= 3000; t += 20) {
    assert_int_equal(
        static_cast<int>(d.Update(static_cast<uint32_t>(t), {10, 10}, enc, enc, kClear)),
        static_cast<int>(StuckReason::kNone));
    enc = static_cast<int32_t>(static_cast<uint32_t>(enc) + 20u);
  }
  // Wheels not commanded: encoders still is no stall.
  StallDetector idle;
  for (int t = 0; t <= 3000; t += 20) {
    assert_int_equal(static_cast<int>(idle.Update(static_cast<uint32_t>(t), {0, 1}, 0, 0, kClear)),
                     static_cast<int>(StuckReason::kNone));
  }
  // Slowed to a quarter by an obstacle it pushes: stall (moved_fraction 0.25).
  StallDetector slow;
  bool fired = false;
  int32_t e = 0;
  for (int t = 0; t <= 2000 && !fired; t += 20) {
    fired = slow.Update(static_cast<uint32_t>(t), {20, 20}, e, e, kClear) == StuckReason::kStall;
    e += 8;  // 0.2 of the commanded 40 pulses per 20 ms
  }
  assert_true(fired);
}

void test_saturated_front_is_blocked_ahead(void** state) {
  (void)state;
  StallDetector d;
  IrReadings ir = kClear;
  ir[3] = 1023;
  int fired_at = -1;
  int32_t e = 0;
  for (int t = 0; t <= 1000; t += 20) {
    e += 10;
    if (d.Update(static_cast<uint32_t>(t), {5, 5}, e, e, ir) == StuckReason::kBlockedAhead) {
      fired_at = t;
      break;
    }
  }
  assert_int_equal(fired_at, 500);
}

void test_manoeuvre_backs_off_then_turns(void** state) {
  (void)state;
  UnicycleSim sim;
  Unstuck u;
  u.Start(0, sim.left_pulses(), sim.right_pulses(), -1);
  bool saw_back = false, saw_turn = false;
  int t = 0;
  for (; t < 10000 && u.phase() != UnstuckPhase::kDone; t += 20) {
    const Twist tw =
        u.Update(static_cast<uint32_t>(t), sim.left_pulses(), sim.right_pulses(), false);
    if (u.phase() == UnstuckPhase::kBackOff) {
      saw_back = true;
      assert_true(tw.v_m_s < 0 && tw.omega_rad_s == 0);
      assert_false(saw_turn);
    }
    if (u.phase() == UnstuckPhase::kTurn) {
      saw_turn = true;
      assert_true(tw.v_m_s == 0 && tw.omega_rad_s < 0);
    }
    sim.Step(CommandFromTwist(tw, sim.drive), 20);
  }
  for (int k = 0; k < 10; ++k) sim.Step({0, 0}, 20);
  std::printf("unstuck: %d ms, x %.1f mm, theta %.2f rad\n", t, sim.pose.x_m * 1e3,
              sim.pose.theta_rad);
  assert_true(saw_back && saw_turn);
  assert_true(u.phase() == UnstuckPhase::kDone);
  assert_true(sim.pose.x_m < -0.028);                                    // backed off about 3 cm
  assert_true(sim.pose.theta_rad < -0.75 && sim.pose.theta_rad > -1.0);  // turned right
  // A quick repeat turns further.
  u.Start(static_cast<uint32_t>(t + 1000), 0, 0, 1);
  assert_int_equal(u.repeats(), 1);
  assert_true(u.turn_goal_rad() > 0.8);
}

void test_stalled_backoff_times_out(void** state) {
  (void)state;
  UnicycleSim sim;
  sim.stalled = true;
  Unstuck u;
  u.Start(0, 0, 0, 1);
  int t = 0;
  for (; t < 20000 && u.phase() != UnstuckPhase::kDone; t += 20) {
    const Twist tw =
        u.Update(static_cast<uint32_t>(t), sim.left_pulses(), sim.right_pulses(), false);
    sim.Step(CommandFromTwist(tw, sim.drive), 20);
  }
  // Back-off 1.5 s + turn 3 s timeouts.
  assert_true(u.phase() == UnstuckPhase::kDone);
  assert_true(t >= 4500 && t <= 4600);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stall_when_encoders_stay_still),
      cmocka_unit_test(test_no_stall_while_moving_or_idle),
      cmocka_unit_test(test_saturated_front_is_blocked_ahead),
      cmocka_unit_test(test_manoeuvre_backs_off_then_turns),
      cmocka_unit_test(test_stalled_backoff_times_out),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
