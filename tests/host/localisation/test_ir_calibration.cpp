// host/localisation IR calibration: the shape table that undoes a sensor's
// gain and curve exponent (hand-worked values), and the localiser starting
// from a calibration (floors given, readings referred to the host's curve).
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "khep/localisation/ir_calibration.hpp"
#include "khep/localisation/localiser.hpp"
#include "small_room.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using loc::testing::SmallRoom;
using loc::testing::SmallRoomConfig;

void test_identity_calibration_changes_nothing(void** state) {
  (void)state;
  const loc::IrShapeTable t{loc::IrSensorCalibration{}};
  for (int m : {-5, 0, 1, 7, 100, 200, 555, 943, 1100}) assert_int_equal(t.ToReference(m), m);
  assert_int_equal(t.ToReference(5000), 1100);  // held at the table's end
}

void test_gain_and_exponent_are_undone(void** state) {
  (void)state;
  // gain 0.5: a reading of 100 counts above the floor is the curve's 200.
  loc::IrSensorCalibration g;
  g.gain_q16 = 32768;
  const loc::IrShapeTable half(g);
  assert_int_equal(half.ToReference(100), 200);
  assert_int_equal(half.ToReference(50), 100);
  // Exponent 1.5, gain 1: m = 200 (s / 200)^1.5, so s = 200 (m / 200)^(2/3):
  // m = 200 -> 200; m = 25 -> 200 / 4 = 50; m = 1600 is beyond the table.
  loc::IrSensorCalibration e;
  e.exponent_q16 = 98304;
  const loc::IrShapeTable steep(e);
  assert_int_equal(steep.ToReference(200), 200);
  assert_int_equal(steep.ToReference(25), 50);
  // m = 675: s = 200 * 3.375^(2/3) = 200 * 2.25 = 450.
  assert_int_equal(steep.ToReference(675), 450);
}

void test_calibration_bounds(void** state) {
  (void)state;
  loc::IrSensorCalibration c;
  assert_true(loc::IrCalibrationValid(c));
  c.gain_q16 = 1000;
  assert_false(loc::IrCalibrationValid(c));
  c = {};
  c.exponent_q16 = 3 * 65536;
  assert_false(loc::IrCalibrationValid(c));
  c = {};
  c.floor_raw = -1;
  assert_false(loc::IrCalibrationValid(c));
}

void test_localiser_starts_from_the_calibrated_floors(void** state) {
  (void)state;
  loc::LocaliserConfig cfg = SmallRoomConfig();
  cfg.ir_calibration.assign(8, loc::IrSensorCalibration{});
  for (int j = 0; j < 8; j++) cfg.ir_calibration[static_cast<size_t>(j)].floor_raw = 20 + 10 * j;
  loc::Localiser l(SmallRoom(), cfg);
  l.StartGlobal();
  const uint16_t raw[8] = {500, 500, 500, 500, 500, 500, 500, 500};
  l.Update(0, loc::Pose{300000, 200000, 0}, raw, 8);  // would seed the floors at 300
  for (int j = 0; j < 8; j++) assert_int_equal(l.ir_floor_q8(j), (20 + 10 * j) * 256);
  // The wrong number of entries is refused.
  cfg.ir_calibration.resize(3);
  bool threw = false;
  try {
    loc::Localiser bad(SmallRoom(), cfg);
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  assert_true(threw);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_identity_calibration_changes_nothing),
      cmocka_unit_test(test_gain_and_exponent_are_undone),
      cmocka_unit_test(test_calibration_bounds),
      cmocka_unit_test(test_localiser_starts_from_the_calibrated_floors),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
