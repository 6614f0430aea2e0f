// task/food: ambient tracking (dark levels, brightest sensor, light
// direction in the map frame, debounced thresholds) and the site list.
#include <cmath>

#include "khep/task/food.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;

void test_dark_readings_flag_nothing(void** state) {
  (void)state;
  AmbientTracker t;
  for (int i = 0; i < 5; ++i) t.Update({480, 500, 470, 510, 490, 460, 500, 520}, {});
  assert_false(t.light_near());
  assert_false(t.at_food());
  assert_false(t.light_heading_rad().has_value());
  assert_int_equal(t.min_value(), 460);
}

void test_thresholds_are_debounced(void** state) {
  (void)state;
  AmbientTracker t;
  AmbientReadings a = {480, 500, 470, 510, 490, 460, 500, 520};
  a[2] = 180;  // lamp ahead-left at about 150 mm
  t.Update(a, {});
  assert_false(t.light_near());  // one sample is not enough
  t.Update(a, {});
  assert_true(t.light_near());
  assert_false(t.at_food());
  a[2] = 70;
  t.Update(a, {});
  t.Update(a, {});
  assert_true(t.at_food());
  assert_int_equal(t.min_sensor(), 2);
  t.ResetFlags();
  assert_false(t.light_near() || t.at_food());
  // A single noisy dark sample resets the count.
  t.Update(a, {});
  t.Update({480, 500, 470, 510, 490, 460, 500, 520}, {});
  t.Update(a, {});
  assert_false(t.at_food());
}

void test_light_heading_is_in_the_map_frame(void** state) {
  (void)state;
  AmbientTracker t;
  AmbientReadings a = {500, 500, 500, 500, 500, 500, 500, 500};
  a[0] = 150;  // brightest on the left side (bearing +90 degrees)
  t.Update(a, {0, 0, 1.0});
  assert_true(t.light_heading_rad().has_value());
  assert_true(std::fabs(*t.light_heading_rad() - (1.0 + 1.5707963267948966)) < 1e-9);
  a = {500, 500, 500, 500, 500, 500, 500, 500};
  a[2] = a[3] = 200;  // straight ahead
  t.Update(a, {0, 0, -0.5});
  assert_true(std::fabs(*t.light_heading_rad() + 0.5) < 1e-9);
}

void test_sites(void** state) {
  (void)state;
  FoodSites s;
  assert_true(s.empty());
  FoodSite& a = s.Add({0.5, 0.5}, 10);
  assert_int_equal(a.id, 1);
  s.Add({1.0, 0.5}, 20);
  assert_int_equal(s.Near({0.55, 0.5}, 0.15)->id, 1);
  assert_null(s.Near({0.75, 0.5}, 0.15));
  s.Find(2)->carried = true;
  assert_int_equal(s.carried(), 1);
  assert_int_equal(s.available(), 1);
  s.ReleaseAll();
  assert_int_equal(s.carried(), 0);
  s.Remove(1);
  assert_int_equal(s.all().size(), 1);
  assert_int_equal(s.Add({0, 0}, 30).id, 3);  // ids are never reused
}

// A lamp's landmark: fixes on confident estimates average by their
// spreads; a fix far off (a pick-up in a mirrored frame) drops it.
void test_landmark_fixes(void** state) {
  (void)state;
  FoodSensing p;
  p.landmark_min_fixes = 2;
  FoodSite s;
  assert_int_equal(s.landmark_fixes, 0);
  FixLandmark(&s, {0.40, 0.30}, 0.03, p);  // 3 cm estimate, 4 cm fix: 5 cm
  assert_int_equal(s.landmark_fixes, 1);
  assert_false(s.landmark_ready);  // one fix may be in a wrong frame
  assert_true(std::fabs(s.landmark_sd_m - 0.05) < 1e-9);
  FixLandmark(&s, {0.42, 0.30}, 0.03, p);  // as sure: halfway, sd / sqrt(2)
  assert_int_equal(s.landmark_fixes, 2);
  assert_true(s.landmark_ready);
  assert_true(std::fabs(s.landmark.x_m - 0.41) < 1e-9);
  assert_true(std::fabs(s.landmark_sd_m - 0.05 / std::sqrt(2.0)) < 1e-9);
  // 0.5 m away: more than 3 sd of the two together; the landmark is dropped.
  FixLandmark(&s, {0.41, 0.80}, 0.0, p);
  assert_int_equal(s.landmark_fixes, 0);
  assert_false(s.landmark_ready);
  FixLandmark(&s, {0.41, 0.80}, 0.0, p);  // fixed afresh
  assert_int_equal(s.landmark_fixes, 1);
  assert_true(std::fabs(s.landmark_sd_m - 0.04) < 1e-9);
  // Never below the floor, however many fixes.
  for (int i = 0; i < 100; i++) FixLandmark(&s, {0.41, 0.80}, 0.0, p);
  assert_true(std::fabs(s.landmark_sd_m - p.landmark_min_sd_m) < 1e-9);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_dark_readings_flag_nothing),
      cmocka_unit_test(test_thresholds_are_debounced),
      cmocka_unit_test(test_light_heading_is_in_the_map_frame),
      cmocka_unit_test(test_sites),
      cmocka_unit_test(test_landmark_fixes),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
