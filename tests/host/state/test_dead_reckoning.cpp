// Host dead reckoning: the firmware's integrator on cumulative counters;
// the first sample is the reference; a jump is refused and counted; a
// rebase (robot restart) keeps the pose.
#include <cstdint>

#include "khep/robot.h"
#include "khep/state/dead_reckoning.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::state::DeadReckoning;

::khep_odom_params Params() {
  ::khep_odom_params p;
  p.wheel_base_um = KHEP_WHEEL_BASE_UM;
  p.pulse_nm = KHEP_PULSE_NM;
  return p;
}

constexpr int32_t kUmPerPulse = static_cast<int32_t>(KHEP_PULSE_NM / 1000);

void test_first_sample_is_the_reference(void** state) {
  (void)state;
  DeadReckoning dr(Params());
  assert_true(dr.Update(5000, 5000));
  assert_int_equal(dr.pose().x_um, 0);
  for (int i = 1; i <= 10; i++) assert_true(dr.Update(5000 + 10 * i, 5000 + 10 * i));
  assert_int_equal(dr.pose().x_um, 100 * kUmPerPulse);
  assert_int_equal(dr.pose().y_um, 0);
  assert_int_equal(dr.pose().theta, 0);
}

void test_jump_is_refused(void** state) {
  (void)state;
  DeadReckoning dr(Params());
  dr.Update(0, 0);
  dr.Update(10, 10);
  assert_false(dr.Update(10 + KHEP_ODOM_MAX_STEP_PULSES + 1, 10));
  assert_int_equal(dr.jumps(), 1);
  assert_int_equal(dr.pose().x_um, 10 * kUmPerPulse);
}

void test_rebase_keeps_the_pose(void** state) {
  (void)state;
  DeadReckoning dr(Params());
  dr.Update(0, 0);
  dr.Update(100, 100);
  dr.Rebase();
  dr.Update(0, 0);  // the counters began again
  assert_int_equal(dr.pose().x_um, 100 * kUmPerPulse);
  dr.Update(20, 20);
  assert_int_equal(dr.pose().x_um, 120 * kUmPerPulse);
}

// pose() reports the heading at angle16 (the low 16 bits are 0), rounded;
// heading_a32() is the integrator's, at full resolution.
void test_heading_units(void** state) {
  (void)state;
  DeadReckoning dr(Params());
  dr.Update(0, 0);
  dr.Update(-37, 37);  // a small turn on the spot
  const uint32_t a32 = dr.heading_a32();
  assert_true(a32 != 0);
  assert_int_equal(dr.pose().theta & 0xffffu, 0);
  const int64_t diff = static_cast<int64_t>(dr.pose().theta) - a32;
  assert_true(diff >= -32768 && diff <= 32768);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_first_sample_is_the_reference),
      cmocka_unit_test(test_jump_is_refused),
      cmocka_unit_test(test_rebase_keeps_the_pose),
      cmocka_unit_test(test_heading_units),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
