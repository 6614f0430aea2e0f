// task/relocalise_state: wall bouts while lost, the turn between them, and
// the end (confident again, or given up) with the interrupted leg back;
// with a two-mode cloud, the motion that splits the modes (an L-shaped
// room: a turn toward a side wall), and none in a rectangle whose modes are
// the same pose turned by 180 deg.
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/hypotheses.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/task/relocalise_state.hpp"
#include "mission_fixture.hpp"
#include "split_rooms.hpp"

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

namespace loc = khep::localisation;
constexpr uint32_t kDeg = 11930465u;  // angle32 per degree

using khep::testing::Room;
using khep::testing::TwoModes;

// Encoders after turning in place by turn_rad (counter-clockwise > 0).
void Turned(MissionContext& ctx, double turn_rad) {
  const double wheel_m = turn_rad * ctx.config.drive.wheel_base_m / 2;
  const int32_t pulses =
      static_cast<int32_t>(std::lround(wheel_m * 1e3 / ctx.config.drive.mm_per_pulse)) +
      (turn_rad < 0 ? -1 : 1);  // a pulse beyond, past rounding
  ctx.in.left_pulses = -pulses;
  ctx.in.right_pulses = pulses;
}

// The L of test_hypotheses (a 1.04 m square, floor where x < 32 or y < 32
// cells): mode a 10 cm from the left wall of the upright arm facing up,
// mode b its mirror image in the other arm. Relocalisation turns toward a
// side wall (the only motions that tell them apart), then drives straight
// on; when the IR meets the wall with one mode left, the recipe follows it.
void test_two_modes_turn_toward_the_wall_that_splits_them(void** state) {
  (void)state;
  const loc::BeamMap map(Room(104, 104, [](int x, int y) { return x < 32 || y < 32; }));
  ContextFixture f;
  MissionContext& ctx = f.At(0, {0.12, 0.67, 1.5708}, false);
  ctx.in.hypotheses = TwoModes({120000, 670000, 90 * kDeg}, {670000, 120000, 0});
  RelocaliseState r(ctx.config);
  r.SetSplitModel(&map, loc::KheperaIrSensorPoses());
  r.Start(ctx, State::kExplore);
  r.StartBout(ctx);
  const RelocaliseStatus& st = r.status();
  assert_true(st.planned && st.split);
  assert_int_equal(st.plan_modes, 2);
  assert_true(std::abs(st.turn_mdeg) >= 67500 && std::abs(st.turn_mdeg) <= 112500);
  assert_string_equal(st.phase, "split_turn");
  assert_int_equal(ctx.counters.relocalise_plans, 1);
  assert_int_equal(ctx.counters.relocalise_split_motions, 1);
  EstimateTrust lost;
  lost.Start(false, 0);
  // Turning in place, the way the plan says.
  RelocaliseState::Step s = r.Update(f.At(20, ctx.pose, false), lost);
  assert_false(s.done);
  assert_true(s.twist.v_m_s == 0);
  assert_true(s.twist.omega_rad_s * st.turn_mdeg > 0);
  // Turned: straight on to the first wall.
  Turned(ctx, st.turn_mdeg * 3.14159265358979323846 / 180000.0);
  s = r.Update(f.At(1500, ctx.pose, false), lost);
  assert_true(s.twist.v_m_s > 0);
  assert_true(s.twist.omega_rad_s == 0);
  assert_string_equal(r.status().phase, "split_drive");
  // The wall ahead, and the filter down to one mode: the recipe follows it.
  ctx.in.ir_signal = {0, 0, 200, 200, 0, 0, 0, 0};
  loc::Hypotheses one = TwoModes({120000, 670000, 90 * kDeg}, {670000, 120000, 0});
  one.count = 1;
  one.modes[0].share_q16 = 65536;
  ctx.in.hypotheses = one;
  s = r.Update(f.At(2500, ctx.pose, false), lost);
  s = r.Update(f.At(2520, ctx.pose, false), lost);
  assert_false(s.done);
  assert_string_equal(r.status().phase, "walls");
  assert_int_equal(r.status().modes, 1);
  assert_int_equal(ctx.counters.relocalise_plans, 1);
}

// A rectangle, the two modes the same pose turned by 180 deg about its
// centre: no motion splits them. Counted, and the wall recipe drives.
void test_symmetric_modes_are_unsplittable(void** state) {
  (void)state;
  const loc::BeamMap map(Room(84, 54, [](int, int) { return true; }));
  ContextFixture f;
  MissionContext& ctx = f.At(0, {0.25, 0.18, 0.5236}, false);
  ctx.in.hypotheses = TwoModes({250000, 180000, 30 * kDeg}, {590000, 360000, 210 * kDeg});
  RelocaliseState r(ctx.config);
  r.SetSplitModel(&map, loc::KheperaIrSensorPoses());
  r.Start(ctx, State::kExplore);
  r.StartBout(ctx);
  assert_true(r.status().unsplittable);
  assert_false(r.status().split);
  assert_int_equal(ctx.counters.relocalise_plans, 1);
  assert_int_equal(ctx.counters.relocalise_unsplittable, 1);
  assert_int_equal(ctx.counters.relocalise_split_motions, 0);
  EstimateTrust lost;
  lost.Start(false, 0);
  const RelocaliseState::Step s = r.Update(f.At(20, ctx.pose, false), lost);
  assert_true(s.twist.v_m_s > 0);  // seeking a wall straight ahead, as the recipe does
  assert_string_equal(r.status().phase, "walls");
}

// One mode (or no split model): the recipe alone, nothing evaluated.
void test_one_mode_is_the_recipe(void** state) {
  (void)state;
  const loc::BeamMap map(Room(84, 54, [](int, int) { return true; }));
  ContextFixture f;
  MissionContext& ctx = f.At(0, {0.25, 0.18, 0}, false);
  loc::Hypotheses one = TwoModes({250000, 180000, 0}, {590000, 360000, 0});
  one.count = 1;
  ctx.in.hypotheses = one;
  RelocaliseState r(ctx.config);
  r.SetSplitModel(&map, loc::KheperaIrSensorPoses());
  r.Start(ctx, State::kExplore);
  r.StartBout(ctx);
  assert_int_equal(ctx.counters.relocalise_plans, 0);
  assert_int_equal(r.status().modes, 1);
  // Two modes but no split model: the recipe too.
  ctx.in.hypotheses = TwoModes({120000, 670000, 90 * kDeg}, {670000, 120000, 0});
  RelocaliseState bare(ctx.config);
  bare.Start(ctx, State::kExplore);
  bare.StartBout(ctx);
  assert_int_equal(ctx.counters.relocalise_plans, 0);
  assert_string_equal(bare.status().phase, "walls");
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_confident_again_restores_the_leg),
      cmocka_unit_test(test_bouts_then_gives_up),
      cmocka_unit_test(test_two_modes_turn_toward_the_wall_that_splits_them),
      cmocka_unit_test(test_symmetric_modes_are_unsplittable),
      cmocka_unit_test(test_one_mode_is_the_recipe),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
