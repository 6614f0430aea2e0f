// task/estimate_trust: when the mission may drop off on the pose estimate,
// and when it counts as lost, on scripted estimates and encoder counts.
#include <cstdint>

#include "khep/task/estimate_trust.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;

// The nest at the estimates' place, radius 0.10 m.
MissionConfig Config() {
  MissionConfig c;
  c.nest.centre = {0.5, 0.3};
  return c;
}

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
  const MissionConfig c = Config();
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
  const MissionConfig c = Config();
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
  const MissionConfig c = Config();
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

// Without the flag, a position sure to be in the nest is enough only while
// the flag was seen within dropoff_recent_ms.
void test_position_in_the_nest_needs_a_recent_flag(void** state) {
  (void)state;
  const MissionConfig c = Config();
  for (const double sd_m : {0.02, 0.03}) {
    EstimateTrust t;
    t.Start(true, 0);
    t.Update(c, Estimate(0.5, true), 0, 0, 0);
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, 20);
    assert_true(t.dropoff_sure());
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, c.dropoff_recent_ms);
    assert_true(t.dropoff_sure());
    t.Update(c, Estimate(0.5, false, sd_m), 0, 0, c.dropoff_recent_ms + 20);
    assert_false(t.dropoff_sure());
  }
  // Never confident: the spread alone is not enough.
  EstimateTrust t;
  t.Start(false, 0);
  t.Update(c, Estimate(0.5, false, 0.01), 0, 0, 0);
  assert_false(t.dropoff_sure());
}

// The bound depends on where the estimate is in the nest: distance from the
// centre + 3.03 sd per axis (sd_xy / sqrt 2) <= 0.10 m, confident or not.
void test_bound_counts_the_distance_from_the_centre(void** state) {
  (void)state;
  const MissionConfig c = Config();
  struct Case {
    double x_m;
    double sd_xy_m;
    bool sure;
  };
  // At the centre up to 46.7 mm sd_xy (33 mm per axis); 6 cm off the centre
  // up to 18.7 mm sd_xy (13.2 mm per axis); 11 cm off never; without a
  // covariance the distance alone.
  for (const Case k : {Case{0.5, 0.046, true}, Case{0.5, 0.048, false}, Case{0.56, 0.018, true},
                       Case{0.56, 0.020, false}, Case{0.61, 0.001, false}, Case{0.61, 0, false},
                       Case{0.59, 0, true}}) {
    for (const bool confident : {true, false}) {
      EstimateTrust t;
      t.Start(true, 0);
      t.Update(c, Estimate(k.x_m, true), 0, 0, 0);
      t.Update(c, Estimate(k.x_m, confident, k.sd_xy_m), 0, 0, 20);
      // No covariance and not confident: nothing to go by.
      const bool want = k.sure && (confident || k.sd_xy_m > 0);
      assert_int_equal(t.dropoff_sure(), want);
    }
  }
  assert_true(EstimateTrust::InNest(c, {0.5, 0.39, 0}, 0));
  assert_false(EstimateTrust::InNest(c, {0.5, 0.41, 0}, 0));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_confident_estimate_is_trusted),
      cmocka_unit_test(test_lost_after_the_patience_of_the_moment),
      cmocka_unit_test(test_a_jump_blocks_the_drop_off),
      cmocka_unit_test(test_position_in_the_nest_needs_a_recent_flag),
      cmocka_unit_test(test_bound_counts_the_distance_from_the_centre),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
