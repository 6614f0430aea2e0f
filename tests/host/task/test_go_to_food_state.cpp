// task/go_to_food_state: the round's visiting order, the legs to the sites
// and what arriving at a site leads to.
#include <vector>

#include "khep/task/go_to_food_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::BoxConfig;
using khep::testing::ContextFixture;

MissionConfig NestEast() {
  MissionConfig c = BoxConfig();
  c.nest.centre = {1.0, 0.35};
  return c;
}

// Sites on a line between the robot (west) and the nest (east): visited
// west to east, whatever order they were found in; carried sites are left
// out, and so is one inside a wall (no route: a miss).
void test_tour_is_the_shortest_round(void** state) {
  (void)state;
  ContextFixture f(NestEast());
  MissionContext& ctx = f.At(1000, {0.2, 0.35, 0});
  ctx.sites.Add({0.8, 0.35}, 0);                 // 1
  ctx.sites.Add({0.4, 0.35}, 0);                 // 2
  ctx.sites.Add({0.6, 0.35}, 0);                 // 3
  ctx.sites.Add({0.5, 0.55}, 0).carried = true;  // 4
  ctx.sites.Add({0.005, 0.005}, 0);              // 5, in the wall
  GoToFoodState g;
  assert_true(g.PlanTour(ctx));
  assert_true(g.tour() == (std::vector<int>{2, 3, 1}));
  assert_int_equal(ctx.counters.food_missed, 1);

  // Legs in that order; a site picked up meanwhile is skipped.
  assert_true(g.StartNextSite(ctx, ReplanReason::kNewLeg));
  assert_true(ctx.leg.kind == LegKind::kSite);
  assert_int_equal(ctx.leg.site, 2);
  assert_int_equal(ctx.path_version, 1);
  assert_true(ctx.out.replanned == ReplanReason::kNewLeg);
  ctx.sites.Find(3)->carried = true;
  assert_true(g.StartNextSite(ctx, ReplanReason::kFoodCollected));
  assert_int_equal(ctx.leg.site, 1);
  assert_int_equal(ctx.counters.replans_food_collected, 1);
  assert_true(g.tour().empty());
  assert_false(g.StartNextSite(ctx, ReplanReason::kNewLeg));
}

// Nothing uncollected and reachable: no tour.
void test_no_tour_without_reachable_food(void** state) {
  (void)state;
  ContextFixture f(NestEast());
  MissionContext& ctx = f.At(1000, {0.2, 0.35, 0});
  GoToFoodState g;
  assert_false(g.PlanTour(ctx));
  ctx.sites.Add({0.6, 0.35}, 0).carried = true;
  assert_false(g.PlanTour(ctx));
  assert_int_equal(ctx.counters.food_missed, 0);
}

// At a site: home on it when its light is near; a dark site is a miss and
// is forgotten after max_misses in a row.
void test_dark_site_is_missed_then_forgotten(void** state) {
  (void)state;
  ContextFixture f(NestEast());
  MissionContext& ctx = f.At(1000, {0.2, 0.35, 0});
  const int id = ctx.sites.Add({0.6, 0.35}, 0).id;
  GoToFoodState g;
  for (int miss = 1; miss <= ctx.config.max_misses; ++miss) {
    assert_true(g.PlanTour(ctx));
    assert_true(g.StartNextSite(ctx, ReplanReason::kNewLeg));
    assert_false(g.Arrive(ctx).has_value());  // no light
    assert_true(ctx.leg.kind == LegKind::kNone);
    assert_int_equal(ctx.counters.food_missed, miss);
    assert_int_equal(ctx.sites.Find(id) != nullptr, miss < ctx.config.max_misses);
  }
  assert_true(ctx.sites.empty());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_tour_is_the_shortest_round),
      cmocka_unit_test(test_no_tour_without_reachable_food),
      cmocka_unit_test(test_dark_site_is_missed_then_forgotten),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
