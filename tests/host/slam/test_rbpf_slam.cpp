// RbpfSlam: the forward model on a hand-set map (the nearest wall over the
// cone, a cell's centre, unknown cells), weights that stay equal with
// nothing mapped in view, tiles shared between particles, determinism, the
// loop scenario closing its loop, and parameters refused.
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "khep/slam/rbpf_slam.hpp"
#include "slam_scenario.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
namespace mp = khep::mapping;
using khep::slam::RbpfSlam;
using khep::slam::SlamParams;

// One particle whose map holds a wall, the column of 5 mm cells x in
// [30, 35) mm, y in [-100, 100) mm, seen across free cells from x = -100 mm.
RbpfSlam WallAhead() {
  SlamParams p;
  p.particles = 1;
  RbpfSlam s(p, mp::IrResponse());
  s.Start({0, 0, 0});
  mp::OccupancyGrid* g = s.mutable_map(0);
  for (int32_t y = -20; y < 20; y++) {
    for (int32_t x = -20; x < 6; x++) g->Set({x, y}, g->l_min());
    g->Set({6, y}, g->l_max());
  }
  return s;
}

void test_expected_range_is_the_nearest_wall_over_the_cone(void** /*state*/) {
  RbpfSlam s = WallAhead();
  // Straight at it: the first wall cell's centre, 32.5 mm along the axis.
  assert_int_equal(s.ExpectedRange(0, 0, 0, 0), 32500);
  // 60 deg off: on the axis the wall is 65 mm away, beyond the 60 mm range;
  // the ray 7.5 deg nearer the normal meets it at about 53 mm.
  const int32_t r = s.ExpectedRange(0, 0, 0, loc::Angle32FromMdeg(60000));
  assert_true(r != RbpfSlam::kNoHit);
  assert_in_range(r, 45000, 60000);
  // Away from it: nothing.
  assert_int_equal(s.ExpectedRange(0, 0, 0, loc::Angle32FromMdeg(180000)), RbpfSlam::kNoHit);
  // A cell never observed stops the cast: what lies behind it is not known.
  s.mutable_map(0)->Set({3, 0}, mp::kLogOddsUnknown);
  assert_int_equal(s.ExpectedRange(0, 0, 0, 0), RbpfSlam::kNoHit);
}

void test_a_doubtful_or_unknown_cell_is_not_a_wall(void** /*state*/) {
  SlamParams p;
  p.particles = 1;
  RbpfSlam s(p, mp::IrResponse());
  s.Start({0, 0, 0});
  mp::OccupancyGrid* g = s.mutable_map(0);
  for (int32_t x = 0; x < 6; x++) g->Set({x, 0}, g->l_min());
  g->Set({6, 0}, mp::LogOddsFromProbability(0.55));  // below wall_p_pm (0.6)
  assert_int_equal(s.ExpectedRange(0, 0, 0, 0), RbpfSlam::kNoHit);
  g->Set({6, 0}, mp::LogOddsFromProbability(0.65));
  assert_int_equal(s.ExpectedRange(0, 0, 0, 0), 32500);
}

// Readings of "nothing" on every sensor (60 counts is below the curve's
// value at 60 mm) while driving 5 mm steps across open floor: no wall in
// any particle's map, so the weights stay within a bit of each other (the
// beams that cross free space to the range's end and those that meet a
// cell never seen score a few hundredths of a bit apart) and nothing is
// resampled.
void test_nothing_in_view_keeps_the_weights_equal(void** /*state*/) {
  SlamParams p;
  p.particles = 16;
  RbpfSlam s(p, mp::IrResponse());
  s.Start({0, 0, 0});
  const uint16_t raw[8] = {60, 60, 60, 60, 60, 60, 60, 60};
  loc::Pose odom{0, 0, 0};
  int ran = 0;
  for (int k = 0; k < 40; k++) {
    if (s.Update(odom, raw, 8, 0)) ran++;
    odom.x_um += 5000;
  }
  assert_int_equal(ran, 40);
  assert_int_equal(s.resamples(), 0);
  assert_true(s.estimate().ess >= 15);
  for (size_t i = 0; i < s.particles().size(); i++)
    assert_true(s.particles().log_w[i] > -(1 << 16));
  // The particles spread (the proposal's noise) about the odometry.
  assert_true(s.estimate().spread_um > 1000);
  assert_in_range(s.estimate().mean.x_um, 195000 - 10000, 195000 + 10000);
}

void test_no_update_without_motion(void** /*state*/) {
  RbpfSlam s = WallAhead();
  const uint16_t raw[8] = {60, 60, 300, 300, 60, 60, 60, 60};
  assert_true(s.Update({0, 0, 0}, raw, 8, 0));      // the reference scan
  assert_false(s.Update({1000, 0, 0}, raw, 8, 0));  // 1 mm: below 5 mm
  assert_true(s.Update({6000, 0, 0}, raw, 8, 0));
  assert_int_equal(s.updates(), 2);
}

void test_loop_ends_nearer_than_odometry_and_shares_tiles(void** /*state*/) {
  // Odometry 3 % off in turns and 2 % short ends about 21 mm off after the
  // lap. Back on the walls it mapped first, the filter ends nearer in most
  // seeds, not all: over seeds 1-10 its median end error is below the
  // odometry's (14.8 mm at the time of writing; single seeds range from 4
  // to 58 mm: host/slam/README.md). With the scan weighted at 500 per
  // mille: at the default 50, one short lap of walls always in view does
  // not select the particles enough (median 38 mm; README.md).
  SlamParams p;
  p.particles = 20;
  p.scan_weight_pm = 500;
  std::vector<int64_t> err;
  khep::slam::testing::ScenarioResult r;
  for (uint64_t seed = 1; seed <= 10; seed++) {
    p.seed = seed;
    r = khep::slam::testing::RunLoop(p);
    err.push_back(r.slam_err_um);
  }
  std::sort(err.begin(), err.end());
  assert_true(r.odom_err_um > 15000);
  assert_true((err[4] + err[5]) / 2 < r.odom_err_um);
  assert_true(r.resamples > 0);
  // Shared tiles: fewer distinct tiles than the particles hold (the tiles
  // under the robot were just written by every particle; those behind it
  // are shared since the last resampling).
  assert_true(r.tile_bytes * 4 < r.tiles_all * mp::OccupancyGrid::kTileBytes * 3);
}

void test_same_seed_same_run(void** /*state*/) {
  SlamParams p;
  p.particles = 10;
  p.seed = 3;
  const uint64_t a = khep::slam::testing::RunLoop(p).hash;
  assert_true(a == khep::slam::testing::RunLoop(p).hash);
  p.seed = 4;
  assert_true(a != khep::slam::testing::RunLoop(p).hash);
}

void test_bad_parameters_are_refused(void** /*state*/) {
  auto refused = [](void (*set)(SlamParams*)) {
    SlamParams p;
    set(&p);
    try {
      RbpfSlam s(p, mp::IrResponse());
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  assert_true(refused([](SlamParams* p) { p->particles = 0; }));
  assert_true(refused([](SlamParams* p) { p->cone_rays = 2; }));
  assert_true(refused([](SlamParams* p) { p->resolution_um = 0; }));
  assert_true(refused([](SlamParams* p) { p->wall_p_pm = 400; }));
  assert_true(refused([](SlamParams* p) { p->resample_ess_pm = 1001; }));
  assert_false(refused([](SlamParams* /*p*/) {}));
}

}  // namespace

// argv: "--skip PATTERN" or "--only PATTERN" (CMocka's filters; the
// sanitize preset runs the ten-seed loop case apart, as a slow test).
int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--skip") cmocka_set_skip_filter(argv[2]);
  if (argc == 3 && std::string(argv[1]) == "--only") cmocka_set_test_filter(argv[2]);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_expected_range_is_the_nearest_wall_over_the_cone),
      cmocka_unit_test(test_a_doubtful_or_unknown_cell_is_not_a_wall),
      cmocka_unit_test(test_nothing_in_view_keeps_the_weights_equal),
      cmocka_unit_test(test_no_update_without_motion),
      cmocka_unit_test(test_loop_ends_nearer_than_odometry_and_shares_tiles),
      cmocka_unit_test(test_same_seed_same_run),
      cmocka_unit_test(test_bad_parameters_are_refused),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
