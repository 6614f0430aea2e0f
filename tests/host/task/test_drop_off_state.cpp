// task/drop_off_state: what arriving at the nest leads to, and the delivery
// at the end of the drop-off pause.
#include <cmath>

#include "khep/task/drop_off_state.hpp"
#include "mission_fixture.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
using khep::testing::ContextFixture;

// An estimate not good enough to drop off on comes first, whatever is
// carried; then nothing carried means the next round; else the drop-off.
void test_arrival_checks_in_order(void** state) {
  (void)state;
  using A = DropOffState::Arrival;
  assert_true(DropOffState::OnArrival(false, false, 3) == A::kRetry);
  assert_true(DropOffState::OnArrival(false, false, 0) == A::kRetry);
  assert_true(DropOffState::OnArrival(false, true, 3) == A::kWait);
  assert_true(DropOffState::OnArrival(true, false, 0) == A::kNextRound);
  assert_true(DropOffState::OnArrival(true, false, 2) == A::kDropOff);
}

// The box arena's inner walls are at 0.02 m and 1.18 m (x), 0.02 m and
// 0.68 m (y). Seen: 5 to 7.5 cm from the nearest wall cell; the launch
// point for a nest in the open is the nearest seen point in sight of it.
void test_wall_seen_and_launch_point(void** state) {
  (void)state;
  ContextFixture f;
  const khep::mapping::MapImage& map = f.ctx.map;
  // Wall cells end at x = 0.02 m; distance is to the nearest wall cell's
  // centre (the inner one at x = 0.015 m).
  assert_false(DropOffState::WallSeen_m(map, {0.055, 0.355}).has_value());  // 4 cm: too close
  const auto seen = DropOffState::WallSeen_m(map, {0.085, 0.355});
  assert_true(seen.has_value());
  assert_true(std::fabs(*seen - 0.07) < 1e-9);
  assert_false(DropOffState::WallSeen_m(map, {0.125, 0.355}).has_value());  // 11 cm: open
  // A nest 0.2 m from the left wall and mid-height: cross from the left
  // wall, straight along y = 0.35 (row order picks the lowest row of equals).
  khep::task::MissionConfig c = khep::testing::BoxConfig();
  c.nest.centre = {0.215, 0.355};
  ContextFixture g(c);
  const auto launch = DropOffState::LaunchPoint(g.ctx);
  assert_true(launch.has_value());
  assert_true(DropOffState::WallSeen_m(g.ctx.map, *launch).has_value());
  assert_true(std::fabs(launch->y_m - 0.355) < 1e-9);
  assert_true(std::fabs(launch->x_m - 0.085) < 1e-9);  // the last cell within 7.5 cm
  // A nest that is seen itself needs no crossing.
  c.nest.centre = {0.085, 0.355};
  ContextFixture h(c);
  assert_false(DropOffState::LaunchPoint(h.ctx).has_value());
}

// The pause lasts dropoff_ms; then everything carried is delivered, the
// round counted and recorded at the pose the pause began with, and every
// site is available again.
void test_finish_delivers_everything_carried(void** state) {
  (void)state;
  ContextFixture f;
  MissionContext& ctx = f.At(10000, {0.26, 0.35, 0});
  ctx.sites.Add({0.8, 0.3}, 0).carried = true;
  ctx.sites.Add({1.0, 0.5}, 0).carried = true;
  ctx.sites.Add({0.6, 0.5}, 0);
  DropOffState d;
  d.Start(ctx.pose);
  assert_false(d.Due(f.At(10000 + ctx.config.dropoff_ms - 20, {0.9, 0.9, 0}), 10000));
  assert_true(d.Due(f.At(10000 + ctx.config.dropoff_ms, {0.9, 0.9, 0}), 10000));
  const DropOff r = d.Finish(ctx);
  assert_int_equal(r.food, 2);
  assert_int_equal(r.round, 1);
  assert_int_equal(r.t_ms, 12000);
  assert_true(std::fabs(r.pose.x_m - 0.26) < 1e-12);  // the pose at the start
  assert_true(std::fabs(r.nest_distance_m - 0.01) < 1e-9);
  assert_int_equal(ctx.counters.food_delivered, 2);
  assert_int_equal(ctx.counters.rounds, 1);
  assert_true(ctx.out.drop_off.has_value());
  assert_int_equal(ctx.sites.carried(), 0);
  assert_int_equal(ctx.sites.available(), 3);

  ctx.sites.Find(3)->carried = true;
  d.Start(f.At(30000, {0.25, 0.36, 0}).pose);
  const DropOff r2 = d.Finish(f.At(32000, {0.25, 0.36, 0}));
  assert_int_equal(r2.food, 1);
  assert_int_equal(r2.round, 2);
  assert_int_equal(ctx.counters.food_delivered, 3);
  assert_int_equal(d.drop_offs().size(), 2);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_arrival_checks_in_order),
      cmocka_unit_test(test_wall_seen_and_launch_point),
      cmocka_unit_test(test_finish_delivers_everything_carried),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
