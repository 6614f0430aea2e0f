// khep-sim --kidnap T:random (kidnap.hpp): the place drawn is one the
// robot's disc fits with its clearance, reachable from where it stood (not
// in a closed-off room), at least 0.3 m away when the arena allows, the
// same for the same seed, and the farthest quarter in an arena too small.

#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include "khep/sim/kidnap.hpp"
#include "sim_test_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

using khep::sim::kKidnapClearanceM;
using khep::sim::kKidnapMinDistanceM;
using khep::sim::Pose2;
using khep::sim::RandomKidnapPlace;
using khep::sim::Rng;
using khep::sim::testing::BoxMap;

namespace {

constexpr double kRadiusM = 0.0265;

double DistanceM(const Pose2& a, const Pose2& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

// A 1.0 x 0.6 m box; a wall at x = 0.70 .. 0.72 m closes off its right part.
khep::mapping::MapImage TwoRoomsNoDoor() {
  khep::mapping::MapImage m = BoxMap(1.0, 0.6);
  for (int iy = 0; iy < m.height; ++iy) {
    for (int ix = 72; ix < 74; ++ix) {  // cells of x in [0.70, 0.72) m
      m.cells[static_cast<size_t>(iy) * m.width + ix] = khep::mapping::kMapOccupied;
    }
  }
  return m;
}

void test_place_fits_is_reachable_and_far(void** state) {
  (void)state;
  const khep::world::Grid grid(TwoRoomsNoDoor());
  const Pose2 from{0.15, 0.30, 0};
  Rng rng(7);
  std::set<std::pair<long, long>> seen;
  for (int i = 0; i < 200; ++i) {
    const std::optional<Pose2> to = RandomKidnapPlace(grid, kRadiusM, from, &rng);
    assert_true(to.has_value());
    // Clear of the walls (by the clearance) and in the left room only.
    const double r = kRadiusM + kKidnapClearanceM;
    assert_true(to->x_m - r >= -1e-9 && to->y_m - r >= -1e-9 && to->y_m + r <= 0.6 + 1e-9);
    assert_true(to->x_m + r <= 0.70 + 1e-9);
    assert_true(grid.DiscContact(to->x_m, to->y_m, r).penetration_m <= 0);
    assert_true(DistanceM(*to, from) >= kKidnapMinDistanceM);
    assert_true(std::fabs(to->theta_rad) <= 3.1416);
    seen.insert({std::lround(to->x_m * 100), std::lround(to->y_m * 100)});
  }
  // Drawn over the room, not one place.
  assert_true(seen.size() > 100);
}

void test_same_seed_same_place(void** state) {
  (void)state;
  const khep::world::Grid grid(BoxMap(1.0, 0.6));
  const Pose2 from{0.5, 0.3, 0};
  Rng a(42), b(42), c(43);
  const Pose2 pa = *RandomKidnapPlace(grid, kRadiusM, from, &a);
  const Pose2 pb = *RandomKidnapPlace(grid, kRadiusM, from, &b);
  const Pose2 pc = *RandomKidnapPlace(grid, kRadiusM, from, &c);
  assert_true(pa.x_m == pb.x_m && pa.y_m == pb.y_m && pa.theta_rad == pb.theta_rad);
  assert_false(pa.x_m == pc.x_m && pa.y_m == pc.y_m && pa.theta_rad == pc.theta_rad);
}

void test_small_arena_takes_the_farthest_quarter(void** state) {
  (void)state;
  // 0.2 x 0.2 m: no place is 0.3 m from the centre.
  const khep::world::Grid grid(BoxMap(0.2, 0.2));
  const Pose2 from{0.1, 0.1, 0};
  Rng rng(1);
  for (int i = 0; i < 50; ++i) {
    const std::optional<Pose2> to = RandomKidnapPlace(grid, kRadiusM, from, &rng);
    assert_true(to.has_value());
    // The centres that fit form a square of about 12 x 12 cells around
    // (0.1, 0.1); about 78 of them lie within 0.05 m of it, so the farthest
    // 36 all lie farther.
    assert_true(DistanceM(*to, from) > 0.05);
  }
}

void test_no_room_no_place(void** state) {
  (void)state;
  // 0.05 m square: the 53 mm disc does not fit anywhere.
  const khep::world::Grid grid(BoxMap(0.05, 0.05));
  Rng rng(1);
  assert_false(RandomKidnapPlace(grid, kRadiusM, Pose2{0.025, 0.025, 0}, &rng).has_value());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_place_fits_is_reachable_and_far),
      cmocka_unit_test(test_same_seed_same_place),
      cmocka_unit_test(test_small_arena_takes_the_farthest_quarter),
      cmocka_unit_test(test_no_room_no_place),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
