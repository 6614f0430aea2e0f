// control/drive: unit conversions and the speed + acceleration limiter.
#include <cmath>
#include <cstdlib>
#include <random>

#include "khep/control/drive.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::kPi;
using khep::WrapAngle;

void test_units_are_8_mm_s_nominal(void** state) {
  (void)state;
  DriveParams d;
  assert_true(std::fabs(d.unit_m_s() - 0.008) < 1e-12);
  assert_true(std::fabs(UnitsFromSpeed(0.2, d) - 25) < 1e-9);
  d.mm_per_pulse = 1.0 / 12;  // Player's pulse size
  assert_true(std::fabs(SpeedFromUnits(12, d) - 0.1) < 1e-12);
}

void test_twist_wheels_round_trip(void** state) {
  (void)state;
  DriveParams d;
  double l = 0, r = 0;
  WheelsFromTwist({0.1, 1.0}, d, &l, &r);
  assert_true(r > l);  // counter-clockwise: right wheel faster
  const Twist t = TwistFromWheels(l, r, d);
  assert_true(std::fabs(t.v_m_s - 0.1) < 1e-12);
  assert_true(std::fabs(t.omega_rad_s - 1.0) < 1e-12);
  const WheelCommand c = CommandFromTwist({0, 2.0}, d);
  assert_int_equal(c.left, -c.right);
  assert_true(c.right > 0);
}

void test_wrap_angle(void** state) {
  (void)state;
  assert_true(std::fabs(WrapAngle(3 * kPi / 2) + kPi / 2) < 1e-12);
  assert_true(std::fabs(WrapAngle(-kPi) - kPi) < 1e-12);
  assert_true(std::fabs(WrapAngle(0.5) - 0.5) < 1e-12);
}

void test_pulse_delta_wraps(void** state) {
  (void)state;
  assert_int_equal(PulseDelta(INT32_MIN + 5, INT32_MAX - 4), 10);
  assert_int_equal(PulseDelta(-3, 7), -10);
  assert_int_equal(ElapsedMs(5u, 0xFFFFFFF0u), 21u);
}

// Random wanted commands: the output never exceeds the speed cap nor the
// per-step change, and it reaches a constant target.
void test_limiter_never_exceeds_limits(void** state) {
  (void)state;
  SpeedLimits lim;
  lim.speed_max_units = 30;
  lim.accel_max_units_s = 200;
  SpeedLimiter limiter(lim);
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> want(-127, 127);
  std::uniform_int_distribution<int> dt(0, 250);
  WheelCommand prev;
  for (int i = 0; i < 20000; ++i) {
    const uint32_t dt_ms = static_cast<uint32_t>(dt(rng));
    const WheelCommand out =
        limiter.Limit({static_cast<int16_t>(want(rng)), static_cast<int16_t>(want(rng))}, dt_ms);
    const int step = limiter.MaxStepUnits(dt_ms);
    assert_true(step <= 20);  // dt clamped to 100 ms: 200 units/s * 0.1 s
    assert_true(std::abs(out.left) <= 30 && std::abs(out.right) <= 30);
    assert_true(std::abs(out.left - prev.left) <= step);
    assert_true(std::abs(out.right - prev.right) <= step);
    prev = out;
  }
  limiter.Reset();
  WheelCommand out;
  for (int i = 0; i < 20; ++i) out = limiter.Limit({20, 10}, 20);
  assert_int_equal(out.left, 20);
  assert_int_equal(out.right, 10);
}

// When the acceleration limit binds, both wheels change in proportion.
void test_limiter_keeps_curvature(void** state) {
  (void)state;
  SpeedLimiter limiter({40, 200, 100});
  const WheelCommand a = limiter.Limit({24, 12}, 20);  // step 4
  assert_int_equal(a.left, 4);
  assert_int_equal(a.right, 2);
  // Over the cap both wheels scale together.
  SpeedLimiter fast({30, 100000, 100});
  const WheelCommand b = fast.Limit({60, 30}, 20);
  assert_int_equal(b.left, 30);
  assert_int_equal(b.right, 15);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_units_are_8_mm_s_nominal),
      cmocka_unit_test(test_twist_wheels_round_trip),
      cmocka_unit_test(test_wrap_angle),
      cmocka_unit_test(test_pulse_delta_wraps),
      cmocka_unit_test(test_limiter_never_exceeds_limits),
      cmocka_unit_test(test_limiter_keeps_curvature),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
