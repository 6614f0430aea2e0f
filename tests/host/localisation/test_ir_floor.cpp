// IrFloorParams: the per-sensor floor is a lower envelope of the readings.
// A robot driving beside a wall while not confident (a global start in a
// 0.6 x 0.4 m room) must not learn the wall as floor: the wall-facing
// sensor's floor stays where its open-floor readings settled it. Readings a
// few counts above the floor (noise, drift) still lift it, readings below
// it pull it down, and a floor seeded at 0 (a frame before the sensor's
// first refresh) still climbs to the real one.
#include <cstdint>

#include "khep/localisation/localiser.hpp"
#include "small_room.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using loc::testing::SmallRoom;
using loc::testing::SmallRoomConfig;

// Sensor 5's floor (raw counts) after `updates` motion-gated updates of 5 mm
// straight moves from a global start: 11 readings of 60 on every sensor
// (open floor) first, then sensor 5 reads `side_raw`.
double FloorAfter(uint16_t side_raw, int updates) {
  loc::Localiser l(SmallRoom(), SmallRoomConfig());
  l.StartGlobal();
  loc::Pose odom{300000, 60000, 0};
  uint16_t raw[8] = {60, 60, 60, 60, 60, 60, 60, 60};
  uint32_t t_ms = 0;
  l.Update(t_ms, odom, raw, 8);   // seeds the floors at 60
  for (int k = 0; k < 10; k++) {  // and settles them
    odom.x_um += 5000;
    t_ms += 50;
    l.Update(t_ms, odom, raw, 8);
  }
  raw[5] = side_raw;
  for (int k = 0; k < updates; k++) {
    odom.x_um += 5000;
    t_ms += 50;
    l.Update(t_ms, odom, raw, 8);
    assert_false(l.estimate().confident && side_raw > 100);
  }
  return l.ir_floor_q8(5) / 256.0;
}

void test_a_wall_beside_the_robot_is_not_learned_as_floor(void** state) {
  (void)state;
  const double floor = FloorAfter(320, 80);
  print_message("sensor 5 reads 320 for 80 updates (0.4 m): floor %.1f counts\n", floor);
  assert_true(floor >= 59.0 && floor <= 61.0);
}

void test_a_floor_a_few_counts_higher_is_followed(void** state) {
  (void)state;
  const double floor = FloorAfter(75, 80);
  print_message("sensor 5 reads 75 for 80 updates: floor %.1f counts\n", floor);
  assert_true(floor > 70.0 && floor <= 75.0);
}

void test_a_lower_floor_pulls_it_down(void** state) {
  (void)state;
  const double floor = FloorAfter(20, 40);
  print_message("sensor 5 reads 20 for 40 updates: floor %.1f counts\n", floor);
  assert_true(floor <= 21.0);
}

void test_a_floor_seeded_at_zero_climbs(void** state) {
  (void)state;
  loc::Localiser l(SmallRoom(), SmallRoomConfig());
  l.StartGlobal();
  loc::Pose odom{300000, 200000, 0};
  uint16_t raw[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  l.Update(0, odom, raw, 8);  // the frame before the first refresh seeds 0
  for (uint16_t& r : raw) r = 150;
  for (int k = 1; k <= 400; k++) {
    odom.x_um += k % 40 < 20 ? 2500 : -2500;  // to and fro in the middle of the room
    odom.theta += 0x01000000u;
    l.Update(static_cast<uint32_t>(k) * 50, odom, raw, 8);
  }
  const double floor = l.ir_floor_q8(5) / 256.0;
  print_message("seeded at 0, then reads 150 for 400 updates: floor %.1f counts\n", floor);
  assert_true(floor > 140.0 && floor <= 150.0);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_a_wall_beside_the_robot_is_not_learned_as_floor),
      cmocka_unit_test(test_a_floor_a_few_counts_higher_is_followed),
      cmocka_unit_test(test_a_lower_floor_pulls_it_down),
      cmocka_unit_test(test_a_floor_seeded_at_zero_climbs),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
