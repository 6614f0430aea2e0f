// Online odometry calibration (odom_calibration.hpp): the fit from
// anchor-to-anchor heading changes, its outlier gate and clamps, and the
// correction it applies to one step; then the same inside the Localiser,
// whose motion model must see odometry with the fitted turn and, once the
// fit rests on enough turning, less turn noise.
#include <khep/fixed.h>

#include <cmath>
#include <cstdint>

#include "exact_scan.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/localisation/odom_calibration.hpp"
#include "khep/localisation/particles.hpp"
#include "small_room.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;

constexpr double kA32PerRad = 4294967296.0 / (2.0 * M_PI);

int32_t A32(double rad) { return static_cast<int32_t>(std::lround(rad * kA32PerRad)); }

// A robot whose true turn is k_rot * odometry turn + k_drift * travel:
// between anchors it turns `turn_rad` by odometry (in 20 steps) and drives
// `travel_m`; the anchor heading is the true one plus `noise_rad`.
struct Robot {
  double k_rot, k_drift;
  double true_theta = 0;
  void Interval(loc::OdomCalibration* c, double turn_rad, double travel_m, double noise_rad) {
    for (int i = 0; i < 20; i++) {
      const double dth = turn_rad / 20, ds = travel_m / 20;
      c->Step(A32(dth), std::lround(ds * 1e6));
      true_theta += k_rot * dth + k_drift * ds;
    }
    c->Observe(static_cast<uint32_t>(A32(std::remainder(true_theta + noise_rad, 2 * M_PI))), true);
  }
};

void test_fit_recovers_turn_scale_and_drift(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Robot r{0.97, 0.35};  // wheel base 3 % long, 0.35 rad/m (20 deg/m) drift
  c.Observe(0, true);   // first anchor
  const double noise[] = {0.02, -0.03, 0.01, 0.0, -0.02, 0.03, -0.01, 0.02};
  for (int k = 0; k < 24; k++) {
    // Spins and crossings, both signs: the two unknowns are told apart.
    const double turn = (k % 3 == 0 ? 6.2 : k % 3 == 1 ? -2.0 : 0.4) * (k % 2 ? 1 : -1);
    const double travel = k % 3 == 0 ? 0.05 : 0.6;
    r.Interval(&c, turn, travel, noise[k % 8]);
  }
  const double rot = c.rot_q16() / 65536.0, drift = c.drift_urad_per_m() * 1e-6;
  print_message(
      "24 intervals: turn scale %.4f (true 0.97), drift %.3f rad/m (true 0.35), %u equations\n",
      rot, drift, c.equations());
  assert_int_equal(c.equations(), 24);
  assert_true(std::fabs(rot - 0.97) < 0.005);
  assert_true(std::fabs(drift - 0.35) < 0.03);

  // The fitted correction of one step: 0.1 rad turned and 10 mm driven.
  const double step = c.Corrected(A32(0.1), 10000) / kA32PerRad;
  assert_true(std::fabs(step - (rot * 0.1 + drift * 0.01)) < 1e-4);
}

void test_short_intervals_wait_and_outliers_are_dropped(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Robot r{1.0, 0.0};
  c.Observe(0, true);
  r.Interval(&c, 0.5, 0.1, 0);  // below 1.5 rad and 0.25 m: not yet an equation
  assert_int_equal(c.equations(), 0);
  r.Interval(&c, 1.5, 0.0, 0);  // now 2 rad since the anchor
  assert_int_equal(c.equations(), 1);
  r.Interval(&c, 3.0, 0.0, 0.6);  // an anchor 0.6 rad off (a wrong cluster)
  assert_int_equal(c.equations(), 1);
  assert_int_equal(c.rejected(), 1);
  // Not an anchor: nothing recorded, the interval keeps growing.
  c.Step(A32(3.0), 0);
  c.Observe(0, false);
  assert_int_equal(c.equations(), 1);
  assert_int_equal(c.rot_q16(), 65536);  // both kept equations said 1
}

void test_fit_is_clamped_to_the_hardware_range(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Robot r{1.12, 0.0};  // outside 1 +- 8 %
  c.Observe(0, true);
  for (int k = 0; k < 40; k++) {
    // Each interval's residual stays below the outlier gate (0.24 rad of
    // the 2 rad turned at first, less as the fit follows).
    r.Interval(&c, 2.0 * (k % 2 ? 1 : -1), 0.0, 0);
  }
  print_message("true turn scale 1.12: fit %.4f (clamp 1.08), %u equations\n",
                c.rot_q16() / 65536.0, c.equations());
  assert_int_equal(c.equations(), 40);
  assert_int_equal(c.rot_q16(), 65536 + int64_t{80000} * 65536 / 1000000);
}

void test_disabled_changes_nothing(void** state) {
  (void)state;
  loc::OdomCalibrationParams p;
  p.enabled = false;
  loc::OdomCalibration c(p);
  Robot r{0.9, 0.5};
  c.Observe(0, true);
  for (int k = 0; k < 5; k++) r.Interval(&c, 3.0, 0.5, 0);
  assert_int_equal(c.equations(), 0);
  assert_int_equal(c.Corrected(A32(0.1), 10000), A32(0.1));
}

// The Localiser with a small room: odometry whose every turn is 6 % too
// large (wheel base 6 % short) while the robot turns on the spot beside a
// wall, then runs along it. The fit must approach 1 / 1.06.
void test_localiser_learns_a_short_wheel_base(void** state) {
  (void)state;
  loc::LocaliserConfig cfg = loc::testing::SmallRoomConfig();
  loc::Localiser l(loc::testing::SmallRoom(), cfg);
  const loc::BeamMap& bm = l.beam_map();
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const khep::mapping::IrResponse curve;
  loc::Pose truth{300000, 80000, 0};  // 60 mm above the bottom wall (inner face at 20 mm)
  loc::Pose odom = truth;
  l.StartAt(truth);
  uint32_t t_ms = 0;
  const int32_t step = static_cast<int32_t>(loc::Angle32FromMdeg(3000));
  auto tick = [&](int32_t turn, int32_t fwd_um) {
    auto move = [fwd_um](loc::Pose* p, int32_t t) {
      p->theta += static_cast<uint32_t>(t);
      p->x_um += static_cast<int32_t>((static_cast<int64_t>(fwd_um) * angle32_cos(p->theta)) >> 30);
      p->y_um += static_cast<int32_t>((static_cast<int64_t>(fwd_um) * angle32_sin(p->theta)) >> 30);
    };
    move(&truth, turn);
    move(&odom, turn + turn * 6 / 100);
    uint16_t raw[8];
    loc::testing::ExactScan(bm, sensors, curve, truth, 60, raw);
    t_ms += 20;
    l.Update(t_ms, odom, raw, 8);
  };
  for (int round = 0; round < 6; round++) {
    for (int k = 0; k < 120; k++) tick(round % 2 ? -step : step, 0);  // one turn on the spot
    for (int k = 0; k < 20; k++) tick(0, round % 2 ? -2000 : 2000);   // 40 mm along the wall
  }
  const loc::OdomCalibration& c = l.odom_calibration();
  const double rot = c.rot_q16() / 65536.0;
  print_message(
      "odometry turns 6 %% too much: fitted turn scale %.4f (ideal %.4f), %u equations, "
      "%u rejected\n",
      rot, 1 / 1.06, c.equations(), c.rejected());
  assert_true(c.equations() >= 3);
  assert_true(std::fabs(rot - 1 / 1.06) < 0.02);
  // Six turns of information: the motion model's turn noise came down.
  const int32_t alpha1 = l.motion_model().params().alpha1;
  print_message("alpha1 %.4f (configured %.4f, floor %.4f)\n", alpha1 / 65536.0,
                cfg.motion.alpha1 / 65536.0, cfg.calibrated_alpha1 / 65536.0);
  assert_true(alpha1 < cfg.motion.alpha1 / 2 && alpha1 >= cfg.calibrated_alpha1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fit_recovers_turn_scale_and_drift),
      cmocka_unit_test(test_short_intervals_wait_and_outliers_are_dropped),
      cmocka_unit_test(test_fit_is_clamped_to_the_hardware_range),
      cmocka_unit_test(test_disabled_changes_nothing),
      cmocka_unit_test(test_localiser_learns_a_short_wheel_base),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
