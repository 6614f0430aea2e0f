// The robot-state stage on scripted frames: mission time (first period,
// robot restart), dead reckoning in the map frame from the start pose, the
// firmware pose, AMBIENT delivered to one TELEMETRY, a stuck sensor read as
// its floor and left out of the referred readings, the pose extrapolated
// from an estimate.
#include <cmath>
#include <cstdint>

#include "khep/pose.hpp"
#include "khep/robot.h"
#include "khep/state/robot_state.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::kIrCount;
using khep::kPi;
using khep::state::RobotState;
using khep::state::Tracker;
using khep::state::TrackerConfig;

constexpr int32_t kCurveFloorRaw = 7;

TrackerConfig Config() {
  TrackerConfig c;
  c.odom.wheel_base_um = KHEP_WHEEL_BASE_UM;
  c.odom.pulse_nm = KHEP_PULSE_NM;
  c.start = {1.0, 2.0, kPi / 2};
  c.ir_curve_floor_raw = kCurveFloorRaw;
  return c;
}

khep_telemetry Tel(uint32_t t_ms, int32_t l, int32_t r, uint16_t ir = 50) {
  khep_telemetry t{};
  t.t_ms = t_ms;
  t.left_pulses = l;
  t.right_pulses = r;
  for (int i = 0; i < kIrCount; i++) t.ir[i] = ir;
  t.x_um = 11;
  t.heading = 0x4000;
  return t;
}

void test_mission_time_across_a_restart(void** state) {
  (void)state;
  Tracker tr(Config());
  tr.SetPeriod(25);
  const RobotState& s = tr.OnTelemetry(Tel(1000, 0, 0), false, 0);
  assert_int_equal(s.t_ms, 1000);
  assert_int_equal(s.dt_ms, 25);  // the first: one period
  tr.OnTelemetry(Tel(1030, 10, 10), false, 0);
  assert_int_equal(s.dt_ms, 30);
  tr.OnTelemetry(Tel(0, 0, 0), false, 0);  // the robot restarted
  assert_int_equal(s.t_ms, 1055);
  assert_int_equal(s.dt_ms, 25);
  assert_int_equal(tr.restarts(), 1);
  assert_int_equal(tr.telemetry(), 3);
  // The odometry kept its pose and goes on from the new counters.
  assert_int_equal(s.odom.x_um, 10 * static_cast<int32_t>(KHEP_PULSE_NM / 1000));
  tr.OnTelemetry(Tel(25, 10, 10), false, 0);
  assert_int_equal(s.t_ms, 1080);
  assert_int_equal(s.odom.x_um, 20 * static_cast<int32_t>(KHEP_PULSE_NM / 1000));
}

// Start pose (1 m, 2 m, 90 deg): driving forward is map +y.
void test_dead_reckoning_in_the_map_frame(void** state) {
  (void)state;
  Tracker tr(Config());
  for (int i = 0; i <= 10; i++) tr.OnTelemetry(Tel(20u * i, 10 * i, 10 * i), false, 0);
  const RobotState& s = tr.state();
  assert_true(std::fabs(s.dead_reckoning.x_m - 1.0) < 1e-9);
  assert_true(std::fabs(s.dead_reckoning.y_m - 2.008) < 1e-9);
  assert_true(std::fabs(s.dead_reckoning.theta_rad - kPi / 2) < 1e-9);
  assert_true(s.pose.y_m == s.dead_reckoning.y_m);  // no estimate: the pose is dead reckoning
  assert_true(s.firmware_pose_valid);
  assert_int_equal(s.firmware_pose.x_um, 11);
  assert_int_equal(s.firmware_pose.theta, 0x40000000u);
  tr.OnStockSession();
  assert_false(tr.state().firmware_pose_valid);
  tr.OnTelemetry(Tel(240, 110, 110), true, 0);
  assert_false(tr.state().firmware_pose_valid);
}

void test_ambient_reaches_one_telemetry(void** state) {
  (void)state;
  Tracker tr(Config());
  khep_ambient a{};
  for (int i = 0; i < kIrCount; i++) a.ambient[i] = static_cast<uint16_t>(400 + i);
  tr.OnTelemetry(Tel(0, 0, 0), false, 0);
  assert_false(tr.state().has_ambient);
  tr.OnAmbient(a);
  tr.OnTelemetry(Tel(20, 0, 0), false, 0);
  assert_true(tr.state().has_ambient);
  assert_int_equal(tr.state().ambient[7], 407);
  tr.OnTelemetry(Tel(40, 0, 0), false, 0);
  assert_false(tr.state().has_ambient);
  assert_int_equal(tr.state().ambient[7], 407);  // the values stay
  assert_int_equal(tr.ambient_frames(), 1);
}

// Sensor 2 reads 1023 while the robot turns on the spot: after a full turn
// the monitor flags it; it then reads its floor (the lower envelope, here
// still the 220 it starts at) and gives no signal to the mapper. The others
// read their value referred to their floor, on the curve's floor.
void test_stuck_sensor_reads_its_floor(void** state) {
  (void)state;
  Tracker tr(Config());
  bool flagged = false;
  for (int i = 0; i < 400 && !flagged; i++) {
    khep_telemetry t = Tel(20u * i, -10 * i, 10 * i, static_cast<uint16_t>(40 + (i % 2) * 10));
    t.ir[2] = 1023;
    const RobotState& s = tr.OnTelemetry(t, false, 0);
    if (!s.ignored_mask) {
      assert_int_equal(s.ir[2], 1023);
      continue;
    }
    flagged = true;
    assert_int_equal(s.ignored_mask, 1u << 2);
    assert_int_equal(s.ir_raw[2], 1023);
    assert_int_equal(s.ir[2], 220);
    assert_int_equal(s.ir_ref[2], kCurveFloorRaw);
    assert_int_equal(s.ir[3], s.ir_raw[3]);
    const int signal = static_cast<int>(std::lround(s.ir[3] - tr.ir_baseline().baseline(3)));
    assert_int_equal(s.ir_ref[3], std::max(0, signal) + kCurveFloorRaw);
  }
  assert_true(flagged);
  assert_int_equal(tr.ir_health().stuck_flags(2), 1);
}

void test_pose_from_an_estimate(void** state) {
  (void)state;
  Tracker tr(Config());
  tr.OnTelemetry(Tel(0, 0, 0), false, 0);
  const khep::PoseFx est{500000, 600000, 0};
  tr.Extrapolate(est, true);
  assert_true(std::fabs(tr.state().pose.x_m - 0.5) < 1e-12);
  for (int i = 1; i <= 10; i++) tr.OnTelemetry(Tel(20u * i, 10 * i, 10 * i), false, 0);
  // Until Extrapolate the pose is the dead reckoning ...
  assert_true(std::fabs(tr.state().pose.x_m - 1.0) < 1e-9);
  // ... then the estimate moved on by 8 mm along its heading (map +x).
  const khep::Pose2& p = tr.Extrapolate(est, false);
  assert_true(std::fabs(p.x_m - 0.508) < 1e-9);
  assert_true(std::fabs(p.y_m - 0.6) < 1e-9);
  tr.ResetExtrapolation();
  assert_true(std::fabs(tr.Extrapolate(est, false).x_m - 0.5) < 1e-12);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_mission_time_across_a_restart),
      cmocka_unit_test(test_dead_reckoning_in_the_map_frame),
      cmocka_unit_test(test_ambient_reaches_one_telemetry),
      cmocka_unit_test(test_stuck_sensor_reads_its_floor),
      cmocka_unit_test(test_pose_from_an_estimate),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
