// task/unstuck_state: the back-off-and-turn manoeuvre as the mission runs
// it, and when it gives up the leg.
#include "khep/task/unstuck_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::ContextFixture;

// Runs the manoeuvre with the wheels stuck (the phases end on their
// timeouts); returns the last step and the turn rate seen.
UnstuckState::Step RunToDone(ContextFixture& f, UnstuckState& u, uint32_t t0_ms,
                             double* omega_rad_s) {
  UnstuckState::Step s;
  for (uint32_t t = t0_ms; t < t0_ms + 20000; t += 20) {
    s = u.Update(f.At(t, f.ctx.pose));
    if (s.twist.omega_rad_s != 0) *omega_rad_s = s.twist.omega_rad_s;
    if (s.done) break;
  }
  return s;
}

// Backs off first, turns away from the more crowded side, then is done;
// counted, also on the leg.
void test_backs_off_turns_away_and_resumes(void** state) {
  (void)state;
  for (const int crowded_left : {1, 0}) {
    ContextFixture f;
    MissionContext& ctx = f.At(1000, {0.6, 0.35, 0});
    for (int i = 0; i < 3; ++i) ctx.in.ir_signal[crowded_left ? i : 3 + i] = 600;
    UnstuckState u(ctx.config);
    u.Start(ctx, State::kExplore);
    assert_int_equal(ctx.counters.unstuck, 1);
    assert_int_equal(ctx.leg.unstucks, 1);
    const UnstuckState::Step first = u.Update(f.At(1020, ctx.pose));
    assert_false(first.done);
    assert_true(first.twist.v_m_s < 0);
    double omega = 0;
    const UnstuckState::Step last = RunToDone(f, u, 1040, &omega);
    assert_true(last.done);
    assert_false(last.abandon_leg);
    assert_true(u.resume_state() == State::kExplore);
    assert_true(crowded_left ? omega < 0 : omega > 0);
  }
}

// The leg's max_leg_unstucks-th manoeuvre gives the leg up, except when it
// interrupted a relocalisation.
void test_too_many_on_one_leg_abandons_it(void** state) {
  (void)state;
  for (const State resume : {State::kGoToFood, State::kRelocalise}) {
    ContextFixture f;
    MissionContext& ctx = f.At(1000, {0.6, 0.35, 0});
    ctx.leg.unstucks = ctx.config.max_leg_unstucks - 1;
    UnstuckState u(ctx.config);
    u.Start(ctx, resume);
    double omega = 0;
    const UnstuckState::Step last = RunToDone(f, u, 1020, &omega);
    assert_true(last.done);
    assert_int_equal(last.abandon_leg, resume != State::kRelocalise);
  }
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_backs_off_turns_away_and_resumes),
      cmocka_unit_test(test_too_many_on_one_leg_abandons_it),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
