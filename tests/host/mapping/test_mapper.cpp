// The mapper: the footprint is cleared, a reading is integrated through the
// inverse model from the sensor's mounting pose, a masked sensor maps
// nothing, and the readings are integrated again only after enough motion.
#include <cstdint>
#include <vector>

#include "khep/mapping/mapper.hpp"
#include "khep/pose.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::kIrCount;
using khep::kPi;
using khep::Pose2;
using khep::PoseFx;
using khep::mapping::CellIndex;
using khep::mapping::kLogOddsUnknown;
using khep::mapping::Mapper;
using khep::mapping::OccupancyGrid;

// Raw values of the default response curve: 190 at 40 mm, 100 at 80 mm
// (beyond the inverse model's 60 mm: "nothing").
constexpr uint16_t kRaw40mm = 190;
constexpr uint16_t kRawFar = 100;

// One sensor 10 mm ahead of the centre, looking forward; 5 mm cells.
Mapper OneSensorMapper() { return Mapper(5000, std::vector<PoseFx>{{10000, 0, 0}}); }

std::vector<uint16_t> Readings(uint16_t first) {
  std::vector<uint16_t> ir(kIrCount, kRawFar);
  ir[0] = first;
  return ir;
}

// The robot at a cell centre, heading +x.
const Pose2 kAt{0.1025, 0.1025, 0};

void test_footprint_and_hit(void** state) {
  (void)state;
  Mapper m = OneSensorMapper();
  assert_true(m.Update(kAt, Readings(kRaw40mm).data(), 0));
  assert_int_equal(m.updates(), 1);
  const OccupancyGrid& g = m.grid();
  const CellIndex at = g.CellAt(102500, 102500);
  // Behind the robot only the 30 mm footprint (6 cells) is cleared.
  assert_int_equal(g.Get({at.x - 5, at.y}), g.l_miss());
  assert_int_equal(g.Get({at.x, at.y - 6}), g.l_miss());
  assert_int_equal(g.Get({at.x - 7, at.y}), kLogOddsUnknown);
  // The hit: 40 mm ahead of a sensor 10 mm ahead of the centre.
  assert_int_equal(g.Get({at.x + 10, at.y}), g.l_hit());
  assert_int_equal(g.Get({at.x + 12, at.y}), kLogOddsUnknown);
}

void test_masked_sensor_maps_nothing(void** state) {
  (void)state;
  Mapper m = OneSensorMapper();
  m.Update(kAt, Readings(kRaw40mm).data(), 0x01);
  const OccupancyGrid& g = m.grid();
  const CellIndex at = g.CellAt(102500, 102500);
  assert_int_equal(g.Get({at.x - 5, at.y}), g.l_miss());  // the footprint still
  assert_int_equal(g.Get({at.x + 10, at.y}), kLogOddsUnknown);
  assert_int_equal(g.Get({at.x + 7, at.y}), kLogOddsUnknown);
}

void test_nothing_in_range_clears_only(void** state) {
  (void)state;
  Mapper m = OneSensorMapper();
  m.Update(kAt, Readings(kRawFar).data(), 0);
  const OccupancyGrid& g = m.grid();
  const CellIndex at = g.CellAt(102500, 102500);
  assert_int_equal(g.Get({at.x + 7, at.y}), g.l_miss());
  for (int k = 0; k < 30; k++) assert_true(g.Get({at.x + k, at.y}) != g.l_hit());
}

void test_integrates_again_after_motion(void** state) {
  (void)state;
  Mapper m = OneSensorMapper();
  const std::vector<uint16_t> ir = Readings(kRaw40mm);
  assert_true(m.Update(kAt, ir.data(), 0));
  assert_false(m.Update(kAt, ir.data(), 0));
  assert_false(m.Update({kAt.x_m + 0.004, kAt.y_m, 0}, ir.data(), 0));
  assert_true(m.Update({kAt.x_m + 0.006, kAt.y_m, 0}, ir.data(), 0));
  // Turning: 4 deg is not enough, 6 deg is, also across the +-pi seam.
  const Pose2 p{kAt.x_m + 0.006, kAt.y_m, 0};
  assert_false(m.Update({p.x_m, p.y_m, 4 * kPi / 180}, ir.data(), 0));
  assert_true(m.Update({p.x_m, p.y_m, 6 * kPi / 180}, ir.data(), 0));
  assert_true(m.Update({p.x_m, p.y_m, kPi - 0.01}, ir.data(), 0));
  assert_false(m.Update({p.x_m, p.y_m, -kPi + 0.01}, ir.data(), 0));
  assert_int_equal(m.updates(), 4);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_footprint_and_hit),
      cmocka_unit_test(test_masked_sensor_maps_nothing),
      cmocka_unit_test(test_nothing_in_range_clears_only),
      cmocka_unit_test(test_integrates_again_after_motion),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
