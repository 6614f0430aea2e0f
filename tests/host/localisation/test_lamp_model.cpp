// host/localisation lamp model: the likelihood of the eight ambient readings
// given a pose and the known lamps. Hand-written readings (a lamp ahead
// lights the front sensors) score a pose facing the lamp above one facing
// away; two lamps pin a pose in a symmetric room where the IR scan cannot
// tell it from its half turn; a reading brighter than expected costs less
// than one darker; a wall hides a lamp; and a localiser with no lamp is the
// same filter, bit for bit, as one never given ambient readings.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/lamp_model.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/ir_response.hpp"
#include "small_room.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using loc::testing::SmallRoom;
using loc::testing::SmallRoomConfig;

template <class F>
bool Throws(F f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
    return true;
  }
  return false;
}

uint32_t Deg(int d) { return loc::Angle32FromMdeg(static_cast<int64_t>(d) * 1000); }

struct Fixture {
  loc::BeamMap beams{SmallRoom(), loc::BeamMapParams{}};
  loc::LampModel model{&beams, loc::LampModelParams{}};
};

loc::LampModel::Input Readings(std::initializer_list<uint16_t> raw, int32_t dark = 490) {
  loc::LampModel::Input z;
  for (uint16_t v : raw) {
    z.dark[z.count] = dark;
    z.raw[z.count++] = v;
  }
  return z;
}

// What the model expects at pose x, as readings.
loc::LampModel::Input ExpectedAt(const loc::LampModel& m, const loc::Pose& x, int32_t dark = 490) {
  loc::LampModel::Input z;
  z.count = 8;
  for (int k = 0; k < 8; k++) {
    z.dark[k] = dark;
    z.raw[k] = static_cast<uint16_t>(m.ExpectedRaw(x, k, dark));
  }
  return z;
}

// The response: brighter nearer, the sheet's table at its points.
void test_curve_follows_the_lamp_table(void** state) {
  (void)state;
  Fixture f;
  const loc::LampModel& m = f.model;
  assert_int_equal(m.LightAtDistance(200000), 250);
  assert_int_equal(m.LightAtDistance(550000), 100);
  assert_true(std::abs(m.LightAtDistance(100000) - 400) <= 1);
  // Carried on past the ends: dimmer beyond 900 mm, full light near.
  assert_true(m.LightAtDistance(1200000) < 50);
  assert_true(m.LightAtDistance(1200000) >= 0);
  assert_int_equal(m.LightAtDistance(5000), 450);
  for (int32_t d = 20000; d < 1500000; d += 10000)
    assert_true(m.LightAtDistance(d) >= m.LightAtDistance(d + 10000));
}

// A lamp 200 mm straight ahead of the robot at (0.20, 0.20): the front
// sensors read bright, the sides less, the rear dark (hand-written: 250 at
// 200 mm from the table, dark 490).
void test_facing_the_lamp_scores_higher(void** state) {
  (void)state;
  Fixture f;
  assert_int_equal(f.model.SetLamps({{400000, 200000, 5000}}), 1);
  const loc::LampModel::Input z = Readings({420, 330, 250, 250, 330, 420, 480, 480});
  const loc::Pose facing{200000, 200000, Deg(0)};
  const loc::Pose away{200000, 200000, Deg(180)};
  const loc::Pose side{200000, 200000, Deg(90)};
  const q16_16_t l_facing = f.model.PoseLogLikelihood(z, facing);
  const q16_16_t l_away = f.model.PoseLogLikelihood(z, away);
  const q16_16_t l_side = f.model.PoseLogLikelihood(z, side);
  assert_true(l_facing > l_side);
  assert_true(l_side > l_away);
  // By a clear margin: more than a bit of the weighted product per ambient
  // sample (10 a second while the robot moves).
  assert_true(l_facing - l_away > (1 << 16));
  // And the expected readings themselves: the front sensor brighter than
  // the rear one when facing the lamp.
  assert_true(f.model.ExpectedRaw(facing, 2, 490) < f.model.ExpectedRaw(facing, 6, 490));
  assert_true(f.model.ExpectedRaw(away, 2, 490) > f.model.ExpectedRaw(away, 6, 490));
}

// The 0.6 x 0.4 m room looks the same turned by 180 deg about its centre
// (0.30, 0.20): the IR scores a pose and its half turn alike. Two lamps,
// not placed symmetrically, tell them apart, and over every pose of the
// room (20 mm, 10 deg) the best ones lie near the truth.
void test_two_lamps_pin_a_pose_a_half_turn_would_not(void** state) {
  (void)state;
  Fixture f;
  const khep::mapping::IrResponse curve(khep::mapping::IrResponse::RnrSdkWhiteTable());
  loc::IrBeamModel ir(&f.beams, curve, loc::IrBeamParams{});
  f.model.SetLamps({{120000, 300000, 5000}, {420000, 280000, 5000}});
  const loc::Pose truth{200000, 120000, Deg(60)};
  const loc::Pose mirror{400000, 280000, Deg(240)};
  // The IR sees the same from both (a symmetric room, a scan with walls).
  loc::IrBeamModel::Input scan;
  scan.count = 8;
  for (int k = 0; k < 8; k++) scan.raw[k] = 80;
  scan.raw[5] = 200;
  const q16_16_t ir_truth = ir.PoseLogLikelihood(scan, truth);
  const q16_16_t ir_mirror = ir.PoseLogLikelihood(scan, mirror);
  assert_true(std::abs(ir_truth - ir_mirror) < (1 << 16));

  const loc::LampModel::Input z = ExpectedAt(f.model, truth);
  const q16_16_t at_truth = f.model.PoseLogLikelihood(z, truth);
  const q16_16_t at_mirror = f.model.PoseLogLikelihood(z, mirror);
  assert_true(at_truth - at_mirror > (3 << 16));

  // The best pose of the whole room lies within 60 mm and 30 deg of the truth.
  q16_16_t best = INT32_MIN;
  loc::Pose arg{};
  for (int32_t y = 30000; y <= 370000; y += 20000) {
    for (int32_t x = 30000; x <= 570000; x += 20000) {
      for (int d = 0; d < 360; d += 10) {
        const loc::Pose p{x, y, Deg(d)};
        const q16_16_t l = f.model.PoseLogLikelihood(z, p);
        if (l > best) {
          best = l;
          arg = p;
        }
      }
    }
  }
  const int64_t dx = arg.x_um - truth.x_um, dy = arg.y_um - truth.y_um;
  assert_true(dx * dx + dy * dy <= int64_t{60000} * 60000);
  const int32_t dth = static_cast<int32_t>(arg.theta - truth.theta);
  assert_true(std::abs(static_cast<int64_t>(dth)) <= static_cast<int64_t>(Deg(30)));
}

// Light the model does not know of (a lamp not yet found) makes a sensor
// brighter than expected; that costs less than the same error darker.
// Readings in full light are censored: below saturation all score alike.
void test_brighter_costs_less_than_darker(void** state) {
  (void)state;
  Fixture f;
  f.model.SetLamps({{400000, 200000, 5000}});
  const loc::Pose x{200000, 200000, Deg(90)};
  loc::LampModel::Input z = ExpectedAt(f.model, x);
  const q16_16_t as_expected = f.model.PoseLogLikelihood(z, x);
  loc::LampModel::Input bright = z, dark = z;
  for (int k = 0; k < 8; k++) {
    bright.raw[k] = static_cast<uint16_t>(z.raw[k] - 100);
    dark.raw[k] = static_cast<uint16_t>(z.raw[k] + 100);
  }
  const q16_16_t l_bright = f.model.PoseLogLikelihood(bright, x);
  const q16_16_t l_dark = f.model.PoseLogLikelihood(dark, x);
  assert_true(as_expected > l_bright);
  assert_true(l_bright > l_dark);
  // Heavy tails: even the darker readings cost a bounded amount per sensor.
  assert_true(as_expected - l_dark < 8 * (3 << 16));
  loc::LampModel::Input sat1 = z, sat2 = z;
  sat1.raw[2] = 40;
  sat2.raw[2] = 0;
  assert_int_equal(f.model.PoseLogLikelihood(sat1, x), f.model.PoseLogLikelihood(sat2, x));
}

// A wall between the robot and the lamp hides it (most of its light).
void test_a_wall_hides_a_lamp(void** state) {
  (void)state;
  khep::mapping::CellMap m = SmallRoom();
  // A wall at x = 0.30 m from the bottom to y = 0.20 m.
  for (int y = 0; y < 20; y++) m.cells[static_cast<size_t>(y) * 60 + 30] = 100;
  loc::BeamMap beams(m, loc::BeamMapParams{});
  loc::LampModel model(&beams, loc::LampModelParams{});
  model.SetLamps({{450000, 100000, 5000}});
  assert_true(model.Visible(0, 400000, 100000));
  assert_false(model.Visible(0, 150000, 100000));
  assert_true(model.Visible(0, 150000, 360000));  // past the wall's end
  const loc::Pose behind{150000, 100000, Deg(0)}, open{150000, 360000, Deg(-41)};
  // Lamp ahead, 0.30 m behind the wall, 0.40 m in the open: darker behind
  // the wall although nearer.
  assert_true(model.ExpectedRaw(behind, 2, 490) > model.ExpectedRaw(open, 2, 490));
}

void test_bad_parameters_throw(void** state) {
  (void)state;
  loc::BeamMap beams(SmallRoom(), loc::BeamMapParams{});
  loc::LampModelParams p;
  p.z_hit_pm = 900;  // 900 + 150 + 50 != 1000
  assert_true(Throws([&] { loc::LampModel m(&beams, p); }));
  p = loc::LampModelParams{};
  p.curve = {{100000, 100}, {200000, 300}};  // light rising with distance
  assert_true(Throws([&] { loc::LampModel m(&beams, p); }));
  p = loc::LampModelParams{};
  p.saturated_raw = 600;
  assert_true(Throws([&] { loc::LampModel m(&beams, p); }));
}

// Lamps with a place known worse than max_lamp_sd_um are left out.
void test_vague_lamps_are_left_out(void** state) {
  (void)state;
  Fixture f;
  assert_int_equal(f.model.SetLamps({{100000, 100000, 70000}, {400000, 200000, 20000}}), 1);
  assert_int_equal(f.model.lamps()[0].x_um, 400000);
}

// Drives a localiser along the room with IR readings of nothing seen and
// ambient readings of a lamp ahead; returns the filter's particle hash.
uint64_t Run(bool ambient, const std::vector<loc::LampLandmark>& lamps, uint32_t* lamp_updates) {
  loc::Localiser l(SmallRoom(), SmallRoomConfig());
  l.StartAt({150000, 200000, 0});
  l.SetLamps(lamps);
  const uint16_t ir[8] = {80, 80, 80, 80, 80, 80, 80, 80};
  const uint16_t amb[8] = {450, 400, 300, 300, 400, 450, 480, 480};
  for (int i = 0; i < 40; i++) {
    const loc::Pose odom{i * 4000, 0, 0};
    l.Update(static_cast<uint32_t>(i * 20), odom, ir, 8);
    if (ambient && i % 5 == 0) l.UpdateLamps(amb, 8);
  }
  *lamp_updates = l.lamp_updates();
  return l.filter().Hash();
}

void test_no_lamp_means_no_change(void** state) {
  (void)state;
  uint32_t n0 = 0, n1 = 0, n2 = 0;
  const uint64_t without = Run(false, {}, &n0);
  const uint64_t no_lamp = Run(true, {}, &n1);
  assert_int_equal(no_lamp, without);
  assert_int_equal(n1, 0);
  const uint64_t with_lamp = Run(true, {{450000, 200000, 10000}}, &n2);
  assert_true(with_lamp != without);
  assert_int_equal(n2, 8);
}

// A robot standing still sees the same light again: one lamp update per
// filter correction, not per ambient sample.
void test_standing_still_updates_once(void** state) {
  (void)state;
  loc::Localiser l(SmallRoom(), SmallRoomConfig());
  l.StartAt({150000, 200000, 0});
  l.SetLamps({{450000, 200000, 10000}});
  const uint16_t ir[8] = {80, 80, 80, 80, 80, 80, 80, 80};
  const uint16_t amb[8] = {450, 400, 300, 300, 400, 450, 480, 480};
  l.Update(0, {0, 0, 0}, ir, 8);
  l.Update(20, {5000, 0, 0}, ir, 8);
  assert_true(l.UpdateLamps(amb, 8));
  assert_false(l.UpdateLamps(amb, 8));
  l.Update(40, {5000, 0, 0}, ir, 8);  // no motion: no correction
  assert_false(l.UpdateLamps(amb, 8));
  l.Update(60, {10000, 0, 0}, ir, 8);
  assert_true(l.UpdateLamps(amb, 8));
  assert_int_equal(l.lamp_updates(), 2);
}

// Dark levels: seeded by the first reading, following noise, not light.
void test_dark_levels_ignore_light(void** state) {
  (void)state;
  loc::AmbientDarkLevels d(500, 450);
  assert_int_equal(d.dark_raw(0), 500);
  const uint16_t first[2] = {470, 300};
  d.Update(first, 2);
  assert_int_equal(d.dark_raw(0), 470);
  assert_int_equal(d.dark_raw(1), 450);  // never below the floor
  const uint16_t lit[2] = {200, 200};
  for (int i = 0; i < 100; i++) d.Update(lit, 2);
  assert_int_equal(d.dark_raw(0), 470);
  const uint16_t dark[2] = {480, 460};
  for (int i = 0; i < 200; i++) d.Update(dark, 2);
  assert_true(std::abs(d.dark_raw(0) - 480) <= 1);
  assert_true(std::abs(d.dark_raw(1) - 460) <= 1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_curve_follows_the_lamp_table),
      cmocka_unit_test(test_facing_the_lamp_scores_higher),
      cmocka_unit_test(test_two_lamps_pin_a_pose_a_half_turn_would_not),
      cmocka_unit_test(test_brighter_costs_less_than_darker),
      cmocka_unit_test(test_a_wall_hides_a_lamp),
      cmocka_unit_test(test_bad_parameters_throw),
      cmocka_unit_test(test_vague_lamps_are_left_out),
      cmocka_unit_test(test_no_lamp_means_no_change),
      cmocka_unit_test(test_standing_still_updates_once),
      cmocka_unit_test(test_dark_levels_ignore_light),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
