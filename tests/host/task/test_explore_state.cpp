// task/explore_state: frontier legs, the round's exploration budget, and the
// end of a leg, on the walled box with only the start seen.
#include "khep/task/explore_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::BoxConfig;
using khep::testing::ContextFixture;

// Only the start seen: a frontier leg starts at once.
void test_first_leg_to_a_frontier(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(1000, {0.25, 0.35, 0});
  ctx.MarkCoverage();
  ExploreState e;
  assert_true(e.StartNextLeg(ctx, false, ReplanReason::kNewLeg) == ExploreState::NextLeg::kStarted);
  assert_false(e.frontiers().empty());
  assert_true(ctx.leg.kind == LegKind::kExplore);
  assert_true(ctx.leg.gain_m2 > 0);
  assert_int_equal(ctx.leg.start_ms, 1000);
  assert_int_equal(ctx.counters.replans, 1);
  assert_false(ctx.follower.path().empty());
}

// A round explores round_explore_legs legs, for at most round_explore_ms.
void test_round_budget(void** state) {
  (void)state;
  MissionConfig c = BoxConfig();
  c.round_explore_legs = 1;
  ContextFixture f(c);
  MissionContext& ctx = f.At(1000, {0.25, 0.35, 0});
  ctx.MarkCoverage();
  ExploreState e;
  e.StartRound(1000);
  assert_true(e.StartNextLeg(ctx, true, ReplanReason::kDropOff) == ExploreState::NextLeg::kStarted);
  assert_int_equal(ctx.counters.replans_drop_off, 1);
  // The leg times out: counted, its goal blacklisted, and the round is over.
  f.At(1000 + c.leg_timeout_ms, {0.25, 0.35, 0});
  assert_true(e.LegDone(ctx));
  assert_int_equal(ctx.counters.explore_legs, 1);
  assert_true(ctx.leg.kind == LegKind::kNone);
  assert_true(e.StartNextLeg(ctx, true, ReplanReason::kNewLeg) ==
              ExploreState::NextLeg::kRoundDone);
  // Outside a round (explore_first) there is no budget.
  assert_true(e.StartNextLeg(ctx, false, ReplanReason::kNewLeg) == ExploreState::NextLeg::kStarted);
  // A new round, out of time at once.
  c.round_explore_ms = 0;
  ContextFixture g(c);
  ExploreState e2;
  e2.StartRound(1000);
  assert_true(e2.StartNextLeg(g.At(1000, {0.25, 0.35, 0}), true, ReplanReason::kNewLeg) ==
              ExploreState::NextLeg::kRoundDone);
}

// A leg that is neither done nor timed out goes on.
void test_leg_goes_on(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(1000, {0.25, 0.35, 0});
  ctx.MarkCoverage();
  ExploreState e;
  assert_true(e.StartNextLeg(ctx, false, ReplanReason::kNewLeg) == ExploreState::NextLeg::kStarted);
  f.At(1020, {0.25, 0.35, 0});
  assert_false(e.LegDone(ctx));
  assert_true(ctx.leg.kind == LegKind::kExplore);
  assert_int_equal(ctx.counters.explore_legs, 0);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_first_leg_to_a_frontier),
      cmocka_unit_test(test_round_budget),
      cmocka_unit_test(test_leg_goes_on),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
