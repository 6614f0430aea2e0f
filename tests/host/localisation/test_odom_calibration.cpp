// Online odometry calibration (odom_calibration.hpp): the fit from
// anchor-to-anchor heading changes, its outlier gate and clamps, and the
// correction it applies to one step; then the same inside the Localiser,
// whose motion model must see odometry with the fitted turn and, once the
// fit rests on enough turning, less turn noise. The distance scale: fitted
// from pinned anchors, left alone by anchors spread along the travel,
// clamped, applied only once it rests on enough travel, and learnt by the
// Localiser from runs between two end walls.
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

// A robot that travels k_dist times what its odometry says: legs of
// `dist_m` along heading `dir_rad` (in 10 steps, a turn on the spot before
// each), then anchors at its true pose (standing) with covariance
// `sd_along_um`^2 along the leg and (5 mm)^2 across it, pinned in the
// directions `pinned`.
struct Traveller {
  double k_dist;
  double x_m = 0.3, y_m = 0.2, theta = 0;
  uint16_t pinned = 0xFFFF;
  loc::CalibrationAnchor Anchor(double sd_along_um) const {
    loc::CalibrationAnchor a;
    a.pinned = pinned;
    a.x_um = static_cast<int32_t>(std::lround(x_m * 1e6));
    a.y_um = static_cast<int32_t>(std::lround(y_m * 1e6));
    a.theta = static_cast<uint32_t>(A32(theta));
    const double c = std::cos(theta), s = std::sin(theta);
    const double va = sd_along_um * sd_along_um, vc = 5000.0 * 5000.0;
    a.cov_xx_um2 = std::llround(c * c * va + s * s * vc);
    a.cov_yy_um2 = std::llround(s * s * va + c * c * vc);
    a.cov_xy_um2 = std::llround(c * s * (va - vc));
    return a;
  }
  void Leg(loc::OdomCalibration* cal, double dir_rad, double dist_m, double sd_along_um) {
    const double turn = std::remainder(dir_rad - theta, 2 * M_PI);
    cal->Step(A32(turn), 0);
    theta = dir_rad;
    for (int i = 0; i < 10; i++) {
      cal->Step(0, std::lround(dist_m / 10 * 1e6));
      x_m += k_dist * dist_m / 10 * std::cos(theta);
      y_m += k_dist * dist_m / 10 * std::sin(theta);
    }
    // Standing at the end: the arrival must stay pinned for a few anchors.
    for (uint32_t k = 0; k < cal->params().dist_pinned_updates; k++)
      cal->Observe(Anchor(sd_along_um), true);
  }
};

void test_distance_scale_from_pinned_anchors(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Traveller t{1.04};  // the sloppy robot: 4 % further per pulse than assumed
  c.Observe(t.Anchor(5000), true);
  const double dirs[] = {0, M_PI, M_PI / 2, -M_PI / 2, M_PI / 4, -3 * M_PI / 4};
  for (int k = 0; k < 6; k++) {
    t.Leg(&c, dirs[k], 0.4, 5000);
    // Until the fit rests on 2 m, the step's travel stays as measured.
    if (k < 4) assert_int_equal(c.DistanceQ16(), 65536);
  }
  const double k = c.dist_q16() / 65536.0;
  // Least squares with the prior, one equation of 0.25 m at 1.
  const double ideal = (6 * 0.16 * 1.04 + 0.0625) / (6 * 0.16 + 0.0625);
  print_message(
      "6 legs of 0.4 m: distance scale %.4f (true 1.04, ideal with the prior %.4f), "
      "%u equations, applied %.4f\n",
      k, ideal, c.dist_equations(), c.DistanceQ16() / 65536.0);
  assert_int_equal(c.dist_equations(), 6);
  assert_true(std::fabs(k - ideal) < 0.001);
  assert_int_equal(c.DistanceQ16(), c.dist_q16());
  // The heading fit is untouched: every turn and travel was exact.
  assert_true(std::abs(c.rot_q16() - 65536) < 70 && std::abs(c.drift_urad_per_m()) < 2000);
}

void test_distance_scale_ignores_unpinned_travel(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Traveller t{1.04};
  c.Observe(t.Anchor(5000), true);
  // A slide along a wall: the anchors are spread along the travel (15 mm).
  for (int k = 0; k < 8; k++) t.Leg(&c, k % 2 ? M_PI : 0, 0.4, 15000);
  assert_int_equal(c.dist_equations(), 0);
  assert_int_equal(c.dist_q16(), 65536);
  // Tight anchors that see walls only across the travel (sectors 4 and 12:
  // +-90 deg) pin nothing along it.
  t.pinned = (1u << 4) | (1u << 12);
  for (int k = 0; k < 4; k++) t.Leg(&c, k % 2 ? M_PI : 0, 0.4, 5000);
  assert_int_equal(c.dist_equations(), 0);
  t.pinned = 0xFFFF;
  // A short leg waits, then a jump of 0.2 m (a wrong cluster) is rejected.
  t.Leg(&c, 0, 0.4, 5000);
  t.Leg(&c, M_PI, 0.1, 5000);
  assert_int_equal(c.dist_equations(), 0);
  t.Leg(&c, M_PI, 0.3, 5000);
  assert_int_equal(c.dist_equations(), 1);
  t.x_m += 0.2;
  t.Leg(&c, 0, 0.4, 5000);
  assert_int_equal(c.dist_equations(), 1);
  assert_int_equal(c.dist_rejected(), 1);
  // Dropping the anchor (the filter lost track) starts afresh.
  c.DropAnchor();
  t.Leg(&c, M_PI, 0.4, 5000);
  assert_int_equal(c.dist_equations(), 1);
}

void test_distance_scale_is_clamped(void** state) {
  (void)state;
  loc::OdomCalibration c;
  Traveller t{1.075};  // beyond the hardware sheet's range, within the outlier gate
  c.Observe(t.Anchor(5000), true);
  for (int k = 0; k < 20; k++) t.Leg(&c, k % 2 ? M_PI : 0, 0.5, 5000);
  print_message("true distance scale 1.075: fit %.4f (clamp 1.06), %u equations, %u rejected\n",
                c.dist_q16() / 65536.0, c.dist_equations(), c.dist_rejected());
  assert_int_equal(c.dist_q16(), 65536 + int64_t{60000} * 65536 / 1000000);
  // Off: nothing fitted, nothing applied.
  loc::OdomCalibrationParams p;
  p.fit_distance = false;
  loc::OdomCalibration off(p);
  Traveller u{1.04};
  off.Observe(u.Anchor(5000), true);
  for (int k = 0; k < 10; k++) u.Leg(&off, k % 2 ? M_PI : 0, 0.5, 5000);
  assert_int_equal(off.dist_equations(), 0);
  assert_int_equal(off.DistanceQ16(), 65536);
}

// The Localiser in the small room, the odometry counting 4 % short (the
// wheels roll 1/12 mm per pulse, the firmware assumes 0.08 mm): runs
// between the two end walls, which the front and back sensors see, pin
// both ends of every run.
void test_localiser_learns_the_distance_per_pulse(void** state) {
  (void)state;
  loc::LocaliserConfig cfg = loc::testing::SmallRoomConfig();
  loc::Localiser l(loc::testing::SmallRoom(), cfg);
  const loc::BeamMap& bm = l.beam_map();
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const khep::mapping::IrResponse curve;
  // 50 mm from the left wall's inner face, 40 mm from the bottom one.
  loc::Pose truth{70000, 60000, 0};
  loc::Pose odom = truth;
  l.StartAt(truth);
  uint32_t t_ms = 0;
  const int32_t step = static_cast<int32_t>(loc::Angle32FromMdeg(3000));
  double odo_x = odom.x_um, odo_y = odom.y_um;
  auto tick = [&](int32_t turn, int32_t fwd_um) {
    truth.theta += static_cast<uint32_t>(turn);
    odom.theta += static_cast<uint32_t>(turn);
    const double c = angle32_cos(truth.theta) / 1073741824.0;
    const double s = angle32_sin(truth.theta) / 1073741824.0;
    truth.x_um += static_cast<int32_t>(std::lround(fwd_um * c));
    truth.y_um += static_cast<int32_t>(std::lround(fwd_um * s));
    odo_x += fwd_um * c / 1.04;
    odo_y += fwd_um * s / 1.04;
    odom.x_um = static_cast<int32_t>(std::lround(odo_x));
    odom.y_um = static_cast<int32_t>(std::lround(odo_y));
    uint16_t raw[8];
    loc::testing::ExactScan(bm, sensors, curve, truth, 60, raw);
    t_ms += 20;
    l.Update(t_ms, odom, raw, 8);
  };
  for (int run = 0; run < 20; run++) {
    for (int k = 0; k < 230; k++) tick(0, 2000);  // 0.46 m to 50 mm before the far wall
    for (int k = 0; k < 60; k++) tick(step, 0);   // half a turn on the spot
  }
  const loc::OdomCalibration& c = l.odom_calibration();
  const loc::Estimate& e = l.estimate();
  const double err_mm = std::hypot(e.mean.x_um - truth.x_um, e.mean.y_um - truth.y_um) / 1000.0;
  print_message(
      "odometry 4 %% short: fitted distance scale %.4f (ideal 1.04), %u equations, %u rejected, "
      "applied %.4f, estimate %.1f mm from the truth\n",
      c.dist_q16() / 65536.0, c.dist_equations(), c.dist_rejected(), c.DistanceQ16() / 65536.0,
      err_mm);
  assert_true(c.dist_equations() >= 5);
  assert_true(std::fabs(c.dist_q16() / 65536.0 - 1.04) < 0.01);
  assert_int_equal(c.DistanceQ16(), c.dist_q16());
  assert_true(err_mm < 20);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fit_recovers_turn_scale_and_drift),
      cmocka_unit_test(test_short_intervals_wait_and_outliers_are_dropped),
      cmocka_unit_test(test_fit_is_clamped_to_the_hardware_range),
      cmocka_unit_test(test_disabled_changes_nothing),
      cmocka_unit_test(test_localiser_learns_a_short_wheel_base),
      cmocka_unit_test(test_distance_scale_from_pinned_anchors),
      cmocka_unit_test(test_distance_scale_ignores_unpinned_travel),
      cmocka_unit_test(test_distance_scale_is_clamped),
      cmocka_unit_test(test_localiser_learns_the_distance_per_pulse),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
