// task/homing_state: steering onto a lamp from the ambient readings, the
// pick-up, and giving up, on scripted AMBIENT samples.
#include <cmath>

#include "khep/task/homing_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::ContextFixture;

AmbientReadings Dark() {
  AmbientReadings a;
  a.fill(470);
  return a;
}

// Two AMBIENT samples at t_ms (confirm_samples) for the ambient tracker.
void See(ContextFixture& f, uint32_t t_ms, const AmbientReadings& a) {
  MissionContext& ctx = f.At(t_ms, f.ctx.pose);
  ctx.ambient.Update(a, ctx.pose);
  ctx.ambient.Update(a, ctx.pose);
  ctx.in.has_ambient = true;
  ctx.in.ambient = a;
}

// The light is on the left (sensor 0, bearing 90 degrees): turn in place
// toward it; no AMBIENT for 2 s: give up, the light ignored where it was
// brightest for ignore_ms.
void test_turns_to_the_light_then_gives_up_when_it_is_gone(void** state) {
  (void)state;
  ContextFixture f;
  f.At(1000, {0.6, 0.3, 0});
  AmbientReadings a = Dark();
  a[0] = 150;
  See(f, 1000, a);
  HomingState h;
  h.Start(f.ctx, 0);
  HomingState::Step s = h.Update(f.ctx, 1000);
  assert_true(s.verdict == HomingState::Verdict::kSteer);
  assert_true(s.twist.v_m_s == 0);
  assert_true(s.twist.omega_rad_s > 0);
  s = h.Update(f.At(2980, {0.6, 0.3, 0.5}), 1000);
  assert_true(s.verdict == HomingState::Verdict::kSteer);
  assert_true(f.ctx.ignore.empty());
  s = h.Update(f.At(3000, {0.6, 0.3, 0.5}), 1000);
  assert_true(s.verdict == HomingState::Verdict::kGiveUp);
  assert_int_equal(f.ctx.ignore.size(), 1);
  assert_true(std::fabs(f.ctx.ignore[0].at.x_m - 0.6) < 1e-12);
  assert_int_equal(f.ctx.ignore[0].until_ms, 3000 + f.ctx.config.ignore_ms);
}

// Light ahead: drive at it, slower the more it is off the heading.
void test_drives_at_a_light_ahead(void** state) {
  (void)state;
  ContextFixture f;
  f.At(1000, {0.4, 0.35, 0});
  AmbientReadings a = Dark();
  a[2] = a[3] = 150;
  See(f, 1000, a);
  HomingState h;
  h.Start(f.ctx, 0);
  const HomingState::Step s = h.Update(f.ctx, 1000);
  assert_true(s.verdict == HomingState::Verdict::kSteer);
  assert_true(std::fabs(s.twist.v_m_s - f.ctx.config.homing_m_s) < 1e-9);
  assert_true(std::fabs(s.twist.omega_rad_s) < 1e-9);
}

// Below pickup_below on an AMBIENT step: pick up the site homed on.
void test_picks_up_at_the_food(void** state) {
  (void)state;
  ContextFixture f;
  f.At(1000, {0.6, 0.3, 0});
  HomingState h;
  h.Start(f.ctx, 3);
  AmbientReadings a = Dark();
  a[2] = 60;
  See(f, 1100, a);
  const HomingState::Step s = h.Update(f.ctx, 1000);
  assert_true(s.verdict == HomingState::Verdict::kPickUp);
  assert_int_equal(h.site(), 3);
}

// A new lamp where a site is already on board is that site's light: not
// food, ignored here.
void test_light_of_a_carried_site_is_not_food(void** state) {
  (void)state;
  ContextFixture f;
  f.At(1000, {0.6, 0.3, 0});
  f.ctx.sites.Add({0.62, 0.3}, 0).carried = true;
  HomingState h;
  h.Start(f.ctx, 0);
  AmbientReadings a = Dark();
  a[2] = 150;
  See(f, 1100, a);
  const HomingState::Step s = h.Update(f.ctx, 1000);
  assert_true(s.verdict == HomingState::Verdict::kGiveUp);
  assert_int_equal(f.ctx.ignore.size(), 1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_turns_to_the_light_then_gives_up_when_it_is_gone),
      cmocka_unit_test(test_drives_at_a_light_ahead),
      cmocka_unit_test(test_picks_up_at_the_food),
      cmocka_unit_test(test_light_of_a_carried_site_is_not_food),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
