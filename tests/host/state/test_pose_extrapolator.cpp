// The pose extrapolator: the estimate moved on by the odometry since the
// anchor, in the anchor's robot frame; the anchor moves only on an update
// (or when there is none); Reset re-anchors.
#include <cmath>
#include <cstdint>

#include "khep/pose.hpp"
#include "khep/state/pose_extrapolator.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::Angle32FromRad;
using khep::kPi;
using khep::Pose2;
using khep::PoseFx;
using khep::state::PoseExtrapolator;

void test_no_motion_gives_the_estimate(void** state) {
  (void)state;
  PoseExtrapolator x;
  const PoseFx odom{123456, -7890, Angle32FromRad(1.0)};
  x.Update(odom, false);  // no anchor yet: anchors anyway
  assert_true(x.anchored());
  const PoseFx est{500000, 250000, Angle32FromRad(-0.5)};
  const Pose2 p = x.PoseNow(est, odom);
  assert_true(std::fabs(p.x_m - 0.5) < 1e-12);
  assert_true(std::fabs(p.y_m - 0.25) < 1e-12);
  assert_true(std::fabs(p.theta_rad - (-0.5)) < 1e-8);
}

// The odometry frame is turned 90 deg against the map: driving 10 cm along
// odometry +y (the robot's heading there) is 10 cm along the estimate's
// heading, here map +x.
void test_increment_in_the_robot_frame(void** state) {
  (void)state;
  PoseExtrapolator x;
  const PoseFx anchor{0, 0, Angle32FromRad(kPi / 2)};
  x.Update(anchor, true);
  const PoseFx now{0, 100000, Angle32FromRad(kPi / 2 + 0.25)};
  x.Update(now, false);  // no update: the anchor stays
  assert_int_equal(x.anchor().y_um, 0);
  const PoseFx est{1000000, 2000000, 0};
  const Pose2 p = x.PoseNow(est, now);
  assert_true(std::fabs(p.x_m - 1.1) < 1e-6);
  assert_true(std::fabs(p.y_m - 2.0) < 1e-6);
  assert_true(std::fabs(p.theta_rad - 0.25) < 1e-8);
}

void test_update_moves_the_anchor_and_reset_drops_it(void** state) {
  (void)state;
  PoseExtrapolator x;
  x.Update({0, 0, 0}, true);
  x.Update({50000, 0, 0}, true);
  assert_int_equal(x.anchor().x_um, 50000);
  const Pose2 p = x.PoseNow({0, 0, 0}, {80000, 0, 0});
  assert_true(std::fabs(p.x_m - 0.03) < 1e-9);
  x.Reset();
  assert_false(x.anchored());
  x.Update({90000, 0, 0}, false);
  assert_int_equal(x.anchor().x_um, 90000);
}

// The heading wraps into (-pi, pi] across the seam.
void test_heading_wraps(void** state) {
  (void)state;
  PoseExtrapolator x;
  x.Update({0, 0, 0}, true);
  const Pose2 p = x.PoseNow({0, 0, Angle32FromRad(3.0)}, {0, 0, Angle32FromRad(0.5)});
  assert_true(std::fabs(p.theta_rad - (3.5 - 2 * kPi)) < 1e-8);
  assert_true(p.theta_rad > -kPi && p.theta_rad <= kPi);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_no_motion_gives_the_estimate),
      cmocka_unit_test(test_increment_in_the_robot_frame),
      cmocka_unit_test(test_update_moves_the_anchor_and_reset_drops_it),
      cmocka_unit_test(test_heading_wraps),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
