// task/estimate_trust: when the mission may drop off on the pose estimate,
// and when it counts as lost, on scripted estimates and encoder counts.
#include <cstdint>

#include "khep/task/estimate_trust.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;

PoseEstimate Estimate(double x_m, bool confident, double sd_xy_m = 0) {
  PoseEstimate e;
  e.pose = {x_m, 0.3, 0};
  e.confident = confident;
  e.covariance[0] = e.covariance[4] = sd_xy_m * sd_xy_m / 2;
  return e;
}

// Confident and still: sure to drop off, never lost, regained after
// confident_ms.
void test_confident_estimate_is_trusted(void** state) {
  (void)state;
  const MissionConfig c;
  EstimateTrust t;
  t.Start(true, 0);
  for (uint32_t ms = 0; ms <= 2000; ms += 20) {
    t.Update(c, Estimate(0.5, true), 0, 0, ms);
    assert_true(t.dropoff_sure());
    assert_false(t.Lost(c, ms));
    assert_int_equal(t.Regained(c, ms), ms >= c.confident_ms);
  }
}

// Not confident: lost after low_confidence_ms in open floor, after
// low_confidence_wall_ms while a wall is seen (and wall_seen_hold_ms after
// it), after low_confidence_tight_ms while the cloud is tight.
void test_lost_after_the_patience_of_the_moment(void** state) {
  (void)state;
  const MissionConfig c;
  struct Case {
    double sd_xy_m;
    bool wall;
    uint32_t patience_ms;
  };
  for (const Case k :
       {Case{0, false, c.low_confidence_ms}, Case{0, true, c.low_confidence_wall_ms},
        Case{0.02, true, c.low_confidence_tight_ms}, Case{0.05, false, c.low_confidence_ms}}) {
    EstimateTrust t;
    t.Start(true, 0);
    t.Update(c, Estimate(0.5, true), 0, 0, 0);
    uint32_t lost_ms = 0;
    for (uint32_t ms = 20; ms <= 20000 && lost_ms == 0; ms += 20) {
      t.Update(c, Estimate(0.5, false, k.sd_xy_m), 0, 0, ms);
      t.NoteWall(c, k.wall, ms);
      if (t.Lost(c, ms)) lost_ms = ms;
    }
    assert_int_equal(t.tight(), k.sd_xy_m > 0 && k.sd_xy_m <= c.tight_sd_xy_m);
    assert_int_equal(lost_ms, 20 + k.patience_ms);
  }
  // The wall is remembered for wall_seen_hold_ms.
  EstimateTrust t;
  t.Start(false, 0);
  t.NoteWall(c, true, 0);
  t.NoteWall(c, false, c.wall_seen_hold_ms - 20);
  assert_true(t.wall_seen());
  t.NoteWall(c, false, c.wall_seen_hold_ms);
  assert_false(t.wall_seen());
}

// The estimate moves 5 cm while the encoders stand still: no drop-off for
// dropoff_settled_ms, however confident; a move the wheels explain is no jump.
void test_a_jump_blocks_the_drop_off(void** state) {
  (void)state;
  const MissionConfig c;
  EstimateTrust t;
  t.Start(true, 0);
  t.Update(c, Estimate(0.50, true), 0, 0, 0);
  t.Update(c, Estimate(0.55, true), 0, 0, 20);
  assert_false(t.dropoff_sure());
  t.Update(c, Estimate(0.55, true), 0, 0, 20 + c.dropoff_settled_ms - 20);
  assert_false(t.dropoff_sure());
  t.Update(c, Estimate(0.55, true), 0, 0, 20 + c.dropoff_settled_ms);
  assert_true(t.dropoff_sure());
  // 5 cm on both wheels (0.08 mm per pulse): explained by the wheels.
  EstimateTrust w;
  w.Start(true, 0);
  w.Update(c, Estimate(0.50, true), 0, 0, 0);
  const int32_t pulses = static_cast<int32_t>(50 / c.drive.mm_per_pulse);
  w.Update(c, Estimate(0.55, true), pulses, pulses, 20);
  assert_true(w.dropoff_sure());
}

// Without the flag, a tight position is enough only while the flag was
// seen within dropoff_recent_ms, and a wide one never.
void test_tight_position_needs_a_recent_flag(void** state) {
  (void)state;
  const MissionConfig c;
  for (const double sd_m : {0.02, 0.03}) {
    EstimateTrust t;
    t.Start(true, 0);
    t.Update(c, Estimate(0.5, true), 0, 0, 0);
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, 20);
    assert_int_equal(t.dropoff_sure(), sd_m <= c.dropoff_sd_xy_m);
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, c.dropoff_recent_ms);
    assert_int_equal(t.dropoff_sure(), sd_m <= c.dropoff_sd_xy_m);
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, c.dropoff_recent_ms + 20);
    assert_false(t.dropoff_sure());
  }
  // Never confident: the spread alone is not enough.
  EstimateTrust t;
  t.Start(false, 0);
  t.Update(c, Estimate(0.5, false, 0.01), 0, 0, 0);
  assert_false(t.dropoff_sure());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_confident_estimate_is_trusted),
      cmocka_unit_test(test_lost_after_the_patience_of_the_moment),
      cmocka_unit_test(test_a_jump_blocks_the_drop_off),
      cmocka_unit_test(test_tight_position_needs_a_recent_flag),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
