// task/relocalise_state: wall bouts while lost, the turn between them, and
// the end (confident again, or given up) with the interrupted leg back.
#include "khep/task/relocalise_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::BoxConfig;
using khep::testing::ContextFixture;

// Seeking a wall straight ahead until the estimate has been confident for
// confident_ms; then the leg it interrupted is current again.
void test_confident_again_restores_the_leg(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(1000, {0.6, 0.35, 0});
  assert_true(ctx.StartLeg(LegKind::kNest, ctx.config.nest.centre, ReplanReason::kNewLeg));
  const Leg leg = ctx.leg;
  RelocaliseState r(ctx.config);
  r.Start(ctx, State::kReturnToNest);
  r.StartBout(ctx);
  assert_true(ctx.leg.kind == LegKind::kNone);
  assert_int_equal(ctx.counters.relocalisations, 1);
  EstimateTrust trust;
  trust.Start(true, 1000);
  RelocaliseState::Step s = r.Update(f.At(1980, {0.6, 0.35, 0}), trust);
  assert_false(s.done);
  assert_true(s.twist.v_m_s > 0);  // no wall seen: straight on
  s = r.Update(f.At(2000, {0.6, 0.35, 0}), trust);
  assert_true(s.done);
  assert_true(r.resume_state() == State::kReturnToNest);
  assert_true(ctx.leg.kind == LegKind::kNest);
  assert_int_equal(ctx.leg.start_ms, leg.start_ms);
  assert_int_equal(ctx.counters.relocalise_failures, 0);
}

// Still lost: a bout of relocalise_bout_ms, a turn away (counter-clockwise
// when no wall was followed) until relocalise_turn_rad or its timeout, a
// second bout, then it gives up.
void test_bouts_then_gives_up(void** state) {
  (void)state;
  MissionConfig c = BoxConfig();
  c.relocalise_bout_ms = 200;
  c.relocalise_attempts = 2;
  ContextFixture f(c);
  MissionContext& ctx = f.At(0, {0.6, 0.35, 0}, false);
  RelocaliseState r(c);
  r.Start(ctx, State::kExplore);
  r.StartBout(ctx);
  EstimateTrust lost;
  lost.Start(false, 0);
  RelocaliseState::Step s = r.Update(f.At(180, ctx.pose, false), lost);
  assert_true(s.twist.v_m_s > 0);
  s = r.Update(f.At(200, ctx.pose, false), lost);
  assert_false(s.done);
  assert_true(s.twist.v_m_s == 0);
  assert_true(s.twist.omega_rad_s == c.relocalise_turn_rad_s);
  // The wheels never turn: the turn ends on its timeout, 2 * 1.9 / 1.2 s.
  const uint32_t turn_ms =
      static_cast<uint32_t>(2 * c.relocalise_turn_rad / c.relocalise_turn_rad_s * 1000);
  s = r.Update(f.At(200 + turn_ms - 20, ctx.pose, false), lost);
  assert_true(s.twist.omega_rad_s > 0);
  s = r.Update(f.At(200 + turn_ms, ctx.pose, false), lost);
  assert_true(s.twist.v_m_s > 0);  // the second bout
  s = r.Update(f.At(200 + turn_ms + 200, ctx.pose, false), lost);
  assert_true(s.done);
  assert_true(r.resume_state() == State::kExplore);
  assert_int_equal(ctx.counters.relocalise_failures, 1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_confident_again_restores_the_leg),
      cmocka_unit_test(test_bouts_then_gives_up),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
