// LocaliserConfig::gate_injection_on_scan: after a global start in a
// 0.6 x 0.4 m room, a robot crossing open floor (no sensor sees a wall)
// gets no injected particles with the gate on, and does without it; with
// the gate on, a scan that sees a wall still injects.
#include <cstdint>

#include "khep/localisation/localiser.hpp"
#include "small_room.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using loc::testing::SmallRoom;
using loc::testing::SmallRoomConfig;

loc::LocaliserConfig Config(bool gate) {
  loc::LocaliserConfig c = SmallRoomConfig();
  c.gate_injection_on_scan = gate;
  return c;
}

// Injected particles over 60 updates of 5 mm straight moves from a global
// start, every sensor reading `raw` (20: the floor, nothing seen).
int InjectedAfterGlobalStart(bool gate, uint16_t front_raw) {
  loc::Localiser l(SmallRoom(), Config(gate));
  l.StartGlobal();
  loc::Pose odom{300000, 200000, 0};
  uint16_t raw[8] = {20, 20, 20, 20, 20, 20, 20, 20};
  raw[2] = raw[3] = front_raw;
  int injected = 0;
  uint32_t t_ms = 0;
  for (int k = 0; k < 61; k++) {
    odom.x_um += 5000;
    t_ms += 50;
    if (l.Update(t_ms, odom, raw, 8)) injected += static_cast<int>(l.last_resample().injected);
  }
  return injected;
}

void test_open_floor_injects_nothing_with_the_gate(void** state) {
  (void)state;
  const int off = InjectedAfterGlobalStart(false, 20);
  const int on = InjectedAfterGlobalStart(true, 20);
  print_message("open floor: injected %d without the gate, %d with it\n", off, on);
  assert_true(off > 0);
  assert_int_equal(on, 0);
}

void test_a_wall_in_view_still_injects(void** state) {
  (void)state;
  const int on = InjectedAfterGlobalStart(true, 600);
  print_message("wall ahead: injected %d with the gate\n", on);
  assert_true(on > 0);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_open_floor_injects_nothing_with_the_gate),
      cmocka_unit_test(test_a_wall_in_view_still_injects),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
