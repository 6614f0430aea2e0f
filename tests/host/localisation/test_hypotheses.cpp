// host/localisation hypotheses: the modes of hand-made particle sets (one
// blob; two blobs 1 m apart with unequal weight; a blob across the +-pi
// heading wrap; the same set in another order), and the motion that splits
// two modes in small hand-made rooms: an L-shaped room where the modes are
// mirror images (only a turn to the side tells them apart) and a rectangle
// where they are the same pose turned by 180 deg (nothing does).
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/hypotheses.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/mapping/cell_map.hpp"
#include "split_rooms.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using khep::mapping::CellMap;

constexpr uint32_t kDeg = 11930465u;  // angle32 per degree, rounded

// A 7 x 7 grid of particles 4 mm apart and 7 headings 1 deg apart around
// (x, y, theta): 343 particles, each with log-weight log_w.
void AddBlob(loc::ParticleSet* ps, int32_t x_um, int32_t y_um, uint32_t theta, q16_16_t log_w) {
  for (int i = -3; i <= 3; i++) {
    for (int j = -3; j <= 3; j++) {
      for (int k = -3; k <= 3; k++) {
        const size_t n = ps->size();
        ps->resize(n + 1);
        ps->x_um[n] = x_um + 4000 * i;
        ps->y_um[n] = y_um + 4000 * j;
        ps->theta[n] = theta + static_cast<uint32_t>(k * static_cast<int32_t>(kDeg));
        ps->log_w[n] = log_w;
      }
    }
  }
}

int32_t HeadingErrorMdeg(uint32_t a, uint32_t b) {
  return static_cast<int32_t>(static_cast<int64_t>(static_cast<int32_t>(a - b)) * 360000 /
                              4294967296LL);
}

void test_one_blob_is_one_mode(void** /*state*/) {
  loc::ParticleSet ps;
  AddBlob(&ps, 300000, 200000, 30 * kDeg, 0);
  const loc::Hypotheses h = loc::FindModes(ps);
  assert_int_equal(h.count, 1);
  assert_int_equal(h.particles, 343);
  assert_int_equal(h.modes[0].particles, 343);
  assert_true(h.modes[0].share_q16 >= 65535);
  assert_int_equal(h.rest_share_q16, 0);
  assert_true(std::abs(h.modes[0].mean.x_um - 300000) <= 1);
  assert_true(std::abs(h.modes[0].mean.y_um - 200000) <= 1);
  assert_true(std::abs(HeadingErrorMdeg(h.modes[0].mean.theta, 30 * kDeg)) <= 1);
  // sqrt(var x + var y) of a 7-point grid 4 mm apart: 4 mm * sqrt(2 * 4) = 11.31 mm.
  assert_true(std::abs(h.modes[0].sd_xy_um - 11314) <= 20);
  // 7 headings 1 deg apart: 2 deg = 34.9 mrad.
  assert_true(std::abs(h.modes[0].sd_theta_mrad - 35) <= 1);
}

void test_two_blobs_a_metre_apart(void** /*state*/) {
  loc::ParticleSet ps;
  // The lighter blob first in the set; each of its particles weighs half.
  AddBlob(&ps, 1300000, 400000, 90 * kDeg, -(1 << 16));
  AddBlob(&ps, 300000, 400000, 90 * kDeg, 0);
  const loc::Hypotheses h = loc::FindModes(ps);
  assert_int_equal(h.count, 2);
  // 2 : 1 in weight.
  assert_true(std::abs(static_cast<int>(h.modes[0].share_q16) - 43691) <= 2);
  assert_true(std::abs(static_cast<int>(h.modes[1].share_q16) - 21845) <= 2);
  assert_true(std::abs(h.modes[0].mean.x_um - 300000) <= 1);
  assert_true(std::abs(h.modes[1].mean.x_um - 1300000) <= 1);
  assert_true(std::abs(h.modes[1].sd_xy_um - 11314) <= 20);
  assert_int_equal(h.CountAtLeast(6554), 2);
  assert_int_equal(h.CountAtLeast(30000), 1);
}

void test_blob_across_the_heading_wrap(void** /*state*/) {
  loc::ParticleSet ps;
  // Headings 177..183 deg: half of them read as -177..-180.
  AddBlob(&ps, 500000, 500000, 180 * kDeg, 0);
  const loc::Hypotheses h = loc::FindModes(ps);
  assert_int_equal(h.count, 1);
  assert_true(std::abs(HeadingErrorMdeg(h.modes[0].mean.theta, 180 * kDeg)) <= 1);
  assert_true(std::abs(h.modes[0].sd_theta_mrad - 35) <= 1);
  // And at 0 deg (headings 357..3 deg), which the heading bins centre on.
  loc::ParticleSet zero;
  AddBlob(&zero, 500000, 500000, 0, 0);
  const loc::Hypotheses z = loc::FindModes(zero);
  assert_int_equal(z.count, 1);
  assert_true(std::abs(HeadingErrorMdeg(z.modes[0].mean.theta, 0)) <= 1);
  assert_true(std::abs(z.modes[0].sd_theta_mrad - 35) <= 1);
}

void test_heading_alone_splits_modes(void** /*state*/) {
  loc::ParticleSet ps;
  AddBlob(&ps, 500000, 500000, 0, 0);
  AddBlob(&ps, 500000, 500000, 180 * kDeg, 0);
  const loc::Hypotheses h = loc::FindModes(ps);
  assert_int_equal(h.count, 2);
  assert_true(std::abs(static_cast<int>(h.modes[0].share_q16) - 32768) <= 1);
}

void test_order_does_not_matter(void** /*state*/) {
  loc::ParticleSet ps;
  AddBlob(&ps, 300000, 300000, 10 * kDeg, 0);
  AddBlob(&ps, 900000, 300000, 190 * kDeg, -(1 << 15));
  AddBlob(&ps, 600000, 900000, 100 * kDeg, -(2 << 16));
  loc::ParticleSet rev;
  for (size_t i = ps.size(); i-- > 0;) {
    const size_t n = rev.size();
    rev.resize(n + 1);
    rev.set_pose(n, ps.pose(i));
    rev.log_w[n] = ps.log_w[i];
  }
  loc::ModeFinder finder;
  const loc::Hypotheses a = finder.Find(ps);
  const loc::Hypotheses b = finder.Find(rev);
  assert_int_equal(a.count, 3);
  assert_int_equal(b.count, 3);
  for (int m = 0; m < 3; m++) {
    const loc::Mode& ma = a.modes[static_cast<size_t>(m)];
    const loc::Mode& mb = b.modes[static_cast<size_t>(m)];
    assert_int_equal(ma.mean.x_um, mb.mean.x_um);
    assert_int_equal(ma.mean.y_um, mb.mean.y_um);
    assert_int_equal(ma.mean.theta, mb.mean.theta);
    assert_int_equal(ma.share_q16, mb.share_q16);
    assert_int_equal(ma.sd_xy_um, mb.sd_xy_um);
  }
}

void test_light_modes_are_rest(void** /*state*/) {
  loc::ParticleSet ps;
  AddBlob(&ps, 300000, 300000, 0, 0);
  AddBlob(&ps, 900000, 300000, 0, -(6 << 16));  // 1/64 of the weight each: 1.5 %
  const loc::Hypotheses h = loc::FindModes(ps);
  assert_int_equal(h.count, 1);
  assert_true(h.rest_share_q16 > 900 && h.rest_share_q16 < 1100);
}

void test_bad_parameters_throw(void** /*state*/) {
  loc::HypothesesParams p;
  p.heading_bits = 0;
  bool threw = false;
  try {
    loc::ModeFinder f(p);
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  assert_true(threw);
}

using khep::testing::Room;
using khep::testing::TwoModes;

int PredictedSplit(const loc::Hypotheses& h, uint32_t turn, const loc::BeamMap& map,
                   const std::vector<loc::IrSensorPose>& sensors) {
  // One candidate alone: a chooser with that single heading, turned first.
  loc::Hypotheses t = h;
  for (int m = 0; m < t.count; m++) t.modes[static_cast<size_t>(m)].mean.theta += turn;
  loc::SplitMotionParams p;
  p.headings = 1;
  p.min_split = 0;
  return loc::ChooseSplitMotion(t, map, sensors, p).split_q8;
}

// An L: a 1.04 m square room, floor where x < 34 cm or y < 34 cm (a 30 cm
// wide corridor each way from the corner). Mode a stands in the upright
// arm 10 cm from its left wall, facing up; mode b is its mirror image in
// the other arm, 10 cm from its right wall, facing +x. Nothing is in the
// sensors' reach, ahead lies the same 35 cm for both and behind the same
// corner: only turning to a side finds a wall at different distances.
void test_l_room_splits_by_a_turn_to_the_side(void** /*state*/) {
  const CellMap room = Room(104, 104, [](int x, int y) { return x < 32 || y < 32; });
  loc::BeamMapParams bp;
  const loc::BeamMap map(room, bp);
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const loc::Pose a{120000, 670000, 90 * kDeg};
  const loc::Pose b{670000, 120000, 0};
  const loc::Hypotheses h = TwoModes(a, b);
  const loc::SplitMotion s = loc::ChooseSplitMotion(h, map, sensors);
  assert_true(s.found);
  assert_false(s.unsplittable);
  assert_int_equal(s.modes, 2);
  // A turn toward a side wall: 67.5..112.5 deg either way.
  assert_true(std::abs(s.turn_mdeg) >= 67500 && std::abs(s.turn_mdeg) <= 112500);
  assert_true(s.split_q8 >= 4 * 256);
  // Straight on and straight back see the same for both modes.
  assert_true(PredictedSplit(h, 0, map, sensors) < 4 * 256);
  assert_true(PredictedSplit(h, 180 * kDeg, map, sensors) < 4 * 256);
  // The chosen motion as each mode predicts it: both reach a wall, at
  // distances that differ by about 10 cm.
  const uint32_t turn = loc::Angle32FromMdeg(s.turn_mdeg);
  const loc::DrivePrediction da = loc::PredictDrive(a, turn, map, sensors, {});
  const loc::DrivePrediction db = loc::PredictDrive(b, turn, map, sensors, {});
  assert_true(da.reached_wall && db.reached_wall && da.safe && db.safe);
  assert_true(std::abs(da.length_um - db.length_um) >= 60000);
}

// A rectangle, 0.8 x 0.5 m: a pose and the same pose turned by 180 deg
// about the centre look alike whatever the robot does.
void test_rectangle_turned_by_half_a_turn_is_unsplittable(void** /*state*/) {
  const CellMap room = Room(84, 54, [](int, int) { return true; });
  const loc::BeamMap map(room, loc::BeamMapParams{});
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  // The interior spans 20..820 mm by 20..520 mm: the centre is (420, 270) mm.
  const loc::Pose a{250000, 180000, 30 * kDeg};
  const loc::Pose b{590000, 360000, 210 * kDeg};
  const loc::SplitMotion s = loc::ChooseSplitMotion(TwoModes(a, b), map, sensors);
  assert_false(s.found);
  assert_true(s.unsplittable);
  assert_true(s.safe_candidates > 0);
  // Not the same pose turned (b moved 10 cm along x): now motions split.
  const loc::Pose c{690000, 360000, 210 * kDeg};
  const loc::SplitMotion t = loc::ChooseSplitMotion(TwoModes(a, c), map, sensors);
  assert_true(t.found);
}

// A drive ends at the first wall a front or side sensor sees, or after
// max_drive_um on open floor.
void test_drive_into_free_space_only(void** /*state*/) {
  const CellMap room = Room(100, 60, [](int, int) { return true; });
  const loc::BeamMap map(room, loc::BeamMapParams{});
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const loc::DrivePrediction d =
      loc::PredictDrive({300000, 300000, 0}, 0, map, sensors, loc::SplitMotionParams{});
  // Straight to the wall at x = 980 mm: stops with a sensor 0..5 within 50 mm.
  assert_true(d.reached_wall);
  assert_true(d.safe);
  assert_true(d.length_um > 560000 && d.length_um < 660000);
  assert_int_equal(d.ranges_um.size(), static_cast<size_t>(d.length_um / 10000 + 1));
  // Too short a drive: ends open.
  loc::SplitMotionParams shortp;
  shortp.max_drive_um = 100000;
  const loc::DrivePrediction s = loc::PredictDrive({300000, 300000, 0}, 0, map, sensors, shortp);
  assert_false(s.reached_wall);
  assert_true(s.length_um <= 100000);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_one_blob_is_one_mode),
      cmocka_unit_test(test_two_blobs_a_metre_apart),
      cmocka_unit_test(test_blob_across_the_heading_wrap),
      cmocka_unit_test(test_heading_alone_splits_modes),
      cmocka_unit_test(test_order_does_not_matter),
      cmocka_unit_test(test_light_modes_are_rest),
      cmocka_unit_test(test_bad_parameters_throw),
      cmocka_unit_test(test_l_room_splits_by_a_turn_to_the_side),
      cmocka_unit_test(test_rectangle_turned_by_half_a_turn_is_unsplittable),
      cmocka_unit_test(test_drive_into_free_space_only),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
