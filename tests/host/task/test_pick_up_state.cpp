// task/pick_up_state: the site a pick-up takes on board, and where it is
// remembered.
#include <cmath>

#include "khep/task/pick_up_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::ContextFixture;

bool Near(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) < 1e-9; }

// No light direction (no AMBIENT yet) and no site near: a new site where
// the robot is, after pickup_ms.
void test_new_site_where_the_food_is(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(5000, {0.6, 0.3, 0});
  PickUpState p;
  p.Start(ctx, 0, false);
  assert_false(p.Due(f.At(5000 + ctx.config.pickup_ms - 20, {0.6, 0.3, 0}), 5000));
  assert_true(p.Due(f.At(5000 + ctx.config.pickup_ms, {0.6, 0.3, 0}), 5000));
  const auto id = p.Finish(ctx);
  assert_true(id.has_value());
  assert_int_equal(*id, 1);
  const FoodSite& s = ctx.sites.all().front();
  assert_true(Near(s.position, {0.6, 0.3}));
  assert_true(s.carried);
  assert_int_equal(s.pickups, 1);
  assert_int_equal(ctx.counters.pickups, 1);
  assert_true(ctx.out.pick_up.has_value());
  assert_true(ctx.out.pick_up->new_site);
  assert_false(ctx.out.pick_up->key_press);
}

// A known site within merge_radius_m moves toward the new sighting by a
// running mean (new weight 0.3); an operator's key press sets it outright;
// its misses are forgotten.
void test_known_site_running_mean_or_key_press(void** state) {
  (void)state;
  for (const bool key : {false, true}) {
    ContextFixture f;
    MissionContext& ctx = f.At(5000, {0.6, 0.3, 0});
    FoodSite& known = ctx.sites.Add({0.5, 0.3}, 0);
    known.misses = 1;
    PickUpState p;
    p.Start(ctx, 0, key);
    const auto id = p.Finish(ctx);
    assert_true(id.has_value());
    assert_int_equal(*id, known.id);
    assert_int_equal(ctx.sites.all().size(), 1);
    const FoodSite& s = ctx.sites.all().front();
    assert_true(Near(s.position, key ? Point2{0.6, 0.3} : Point2{0.7 * 0.5 + 0.3 * 0.6, 0.3}));
    assert_int_equal(s.misses, 0);
    assert_false(ctx.out.pick_up->new_site);
    assert_int_equal(ctx.out.pick_up->key_press, key);
  }
}

// The site homed on is the one taken, even beyond merge_radius_m; a site
// already on board is not taken twice.
void test_homed_site_and_site_already_carried(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(5000, {0.9, 0.3, 0});
  ctx.sites.Add({0.5, 0.3}, 0);
  const int far = ctx.sites.Add({0.3, 0.5}, 0).id;
  PickUpState p;
  p.Start(ctx, far, false);
  assert_int_equal(*p.Finish(ctx), far);
  assert_true(ctx.sites.Find(far)->carried);
  p.Start(f.At(9000, {0.9, 0.3, 0}), far, true);
  assert_false(p.Finish(ctx).has_value());
  assert_int_equal(ctx.counters.pickups, 1);
  assert_false(ctx.out.pick_up.has_value());
}

// A pick-up from the light on a confident estimate fixes the site's lamp
// as a landmark; one that began or ended unsure, or a key press, does not.
void test_confident_pick_up_fixes_the_landmark(void** state) {
  (void)state;
  struct Case {
    bool start_confident, end_confident, key;
    int fixes;
  };
  for (const Case c : {Case{true, true, false, 1}, Case{false, true, false, 0},
                       Case{true, false, false, 0}, Case{true, true, true, 0}}) {
    ContextFixture f;
    MissionContext& ctx = f.At(5000, {0.6, 0.3, 0}, c.start_confident);
    PickUpState p;
    p.Start(ctx, 0, c.key);
    f.At(5000 + ctx.config.pickup_ms, {0.6, 0.3, 0}, c.end_confident);
    assert_true(p.Finish(ctx).has_value());
    const FoodSite& s = ctx.sites.all().front();
    assert_int_equal(s.landmark_fixes, c.fixes);
    if (c.fixes) {
      assert_true(Near(s.landmark, {0.6, 0.3}));
      assert_true(s.landmark_sd_m >= ctx.ambient.params().landmark_fix_sd_m);
    }
  }
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_new_site_where_the_food_is),
      cmocka_unit_test(test_known_site_running_mean_or_key_press),
      cmocka_unit_test(test_homed_site_and_site_already_carried),
      cmocka_unit_test(test_confident_pick_up_fixes_the_landmark),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
