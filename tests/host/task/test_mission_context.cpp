// task/mission_context: the legs every state starts and the coverage it
// marks, on the walled box.
#include "khep/task/mission_context.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::BoxArena;
using khep::testing::ContextFixture;

// A leg with a route: current, on the follower, counted under its reason;
// a goal without one (inside a wall): a route failure, the leg unchanged.
void test_start_leg_counts_routes_and_failures(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(1000, {0.6, 0.35, 0});
  assert_true(ctx.StartLeg(LegKind::kSite, {0.9, 0.5}, ReplanReason::kOffPath, 4));
  assert_true(ctx.leg.kind == LegKind::kSite);
  assert_int_equal(ctx.leg.site, 4);
  assert_int_equal(ctx.leg.start_ms, 1000);
  assert_int_equal(ctx.leg.progress_ms, 1000);
  assert_int_equal(ctx.path_version, 1);
  assert_int_equal(ctx.counters.replans, 1);
  assert_int_equal(ctx.counters.replans_off_path, 1);
  assert_true(ctx.out.replanned == ReplanReason::kOffPath);
  assert_false(ctx.follower.path().empty());
  assert_false(ctx.StartLeg(LegKind::kNest, {0.005, 0.005}, ReplanReason::kNewLeg));
  assert_int_equal(ctx.counters.route_failures, 1);
  assert_int_equal(ctx.counters.replans, 1);
  assert_true(ctx.leg.kind == LegKind::kSite);
  ctx.ClearLeg();
  assert_true(ctx.leg.kind == LegKind::kNone);
  assert_false(ctx.follower.has_path());
}

// Coverage: only on a confident estimate, not again within 1 cm, and kept
// across a new map.
void test_coverage_needs_confidence_and_survives_a_new_map(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(1000, {0.6, 0.35, 0}, false);
  ctx.MarkCoverage();
  assert_int_equal(ctx.coverage.seen_count(), 0);
  f.At(1020, {0.6, 0.35, 0});
  ctx.MarkCoverage();
  const size_t seen = ctx.coverage.seen_count();
  assert_true(seen > 0);
  f.At(1040, {0.605, 0.35, 0});
  ctx.MarkCoverage();
  assert_int_equal(ctx.coverage.seen_count(), seen);
  f.At(1060, {0.65, 0.35, 0});
  ctx.MarkCoverage();
  const size_t more = ctx.coverage.seen_count();
  assert_true(more > seen);
  ctx.SetMap(BoxArena());
  assert_int_equal(ctx.coverage.seen_count(), more);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_start_leg_counts_routes_and_failures),
      cmocka_unit_test(test_coverage_needs_confidence_and_survives_a_new_map),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
