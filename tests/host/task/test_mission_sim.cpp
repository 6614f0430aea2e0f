// task/mission against khep::sim's physics and sensor models (IR cones with
// per-sensor gain and floor, ambient light with directivity and occlusion,
// wheel slip, collisions) on the shipped iar2016 world, without the
// firmware or the link: the pose estimate is the simulator's true pose, or
// the true pose plus a slowly wandering 3 cm / 0.05 rad error standing in
// for localisation. Drop-off distances are the TRUE ones.
#include <cmath>
#include <cstdio>
#include <string>

#include "khep/sim/robot.hpp"
#include "khep/sim/world_io.hpp"
#include "khep/task/mission.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;

struct SimRun {
  int rounds = 0, delivered = 0, known = 0, drop_offs = 0, within_10cm = 0;
  int contacts_following = 0;  // wall contacts while tracking a path
  double worst_m = 0;          // worst true drop-off distance
};

SimRun RunIar2016(uint64_t seed, bool pose_error, double minutes) {
  const sim::World world = sim::LoadWorld("../tools/sim/worlds/iar2016.yaml");
  sim::SimRobot robot(world, seed);
  task::MissionConfig cfg;
  cfg.nest.centre = {world.nest.x_m, world.nest.y_m};
  task::Mission mission(cfg, world.map);
  SimRun run;
  task::Outputs out;
  control::IrBaseline ir_floor;  // the floors khep::state keeps for the mission
  const uint32_t end_ms = static_cast<uint32_t>(minutes * 60000);
  for (uint32_t t = 0; t < end_ms; t += 20) {
    robot.RefreshSensors();
    task::Inputs in;
    in.t_ms = t;
    in.left_pulses = robot.left_pulses();
    in.right_pulses = robot.right_pulses();
    for (int i = 0; i < kIrCount; ++i) in.ir[i] = robot.ir()[i];
    ir_floor.Update(in.ir, 20);
    in.ir_signal = ir_floor.Signals(in.ir);
    in.has_ambient = t % 100 == 0;
    for (int i = 0; i < 8; ++i) in.ambient[i] = robot.ambient()[i];
    const sim::Pose2& p = robot.pose();
    in.estimate.pose = {p.x_m, p.y_m, p.theta_rad};
    if (pose_error) {
      const double s = t / 1000.0;
      in.estimate.pose.x_m += 0.03 * std::sin(s / 3.1);
      in.estimate.pose.y_m += 0.03 * std::cos(s / 4.3);
      in.estimate.pose.theta_rad += 0.05 * std::sin(s / 2.3);
    }
    in.estimate.confident = true;
    out = mission.Step(in);
    if (out.drop_off) {
      const double d = std::hypot(p.x_m - world.nest.x_m, p.y_m - world.nest.y_m);
      run.worst_m = std::fmax(run.worst_m, d);
      ++run.drop_offs;
      run.within_10cm += d <= 0.10;
    }
    robot.SetWheelCommand(out.wheels.left, out.wheels.right);
    for (int k = 0; k < 20; ++k) robot.Step(0.001);
    for (const auto& e : robot.TakeEvents()) {
      run.contacts_following +=
          e.kind == "collision" &&
          (out.follow == control::FollowMode::kTrack || out.follow == control::FollowMode::kFinal);
    }
  }
  run.rounds = out.counters.rounds;
  run.delivered = out.counters.food_delivered;
  run.known = out.counters.food_known;
  std::printf(
      "iar2016 seed %llu %s, %.0f min: %d rounds, %d delivered (%.1f/min), %d of 5 lamps "
      "known, %d/%d drop-offs within 10 cm, worst %.1f mm, %d contacts while following\n",
      static_cast<unsigned long long>(seed), pose_error ? "3 cm pose error" : "true pose", minutes,
      run.rounds, run.delivered, run.delivered / minutes, run.known, run.within_10cm, run.drop_offs,
      run.worst_m * 1e3, run.contacts_following);
  return run;
}

void test_iar2016_true_pose(void** state) {
  (void)state;
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    const SimRun r = RunIar2016(seed, false, 5);
    assert_true(r.rounds >= 5);
    assert_true(r.delivered >= 2 * r.rounds);
    assert_true(r.known >= 3);
    assert_int_equal(r.within_10cm, r.drop_offs);
    assert_true(r.worst_m < 0.01);
    assert_int_equal(r.contacts_following, 0);
  }
}

void test_iar2016_with_pose_error(void** state) {
  (void)state;
  const SimRun r = RunIar2016(3, true, 5);
  assert_true(r.rounds >= 4);
  assert_int_equal(r.within_10cm, r.drop_offs);
  assert_true(r.worst_m < 0.06);  // the estimate's error, plus the 1 cm tolerance
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_iar2016_true_pose),
      cmocka_unit_test(test_iar2016_with_pose_error),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
