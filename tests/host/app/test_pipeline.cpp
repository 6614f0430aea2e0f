// The pipeline on synthetic events: dead reckoning with khep_odom beside
// the firmware pose, mission time across a robot restart, the wander
// behaviour and command rate on robot time, determinism. Closed-loop runs
// of the localisation, mapping and mission stages: test_pipeline_sim.cpp.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/robot.h"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::Config;
using khep::app::Pipeline;
using khep::link::LinkEvent;
using khep::link::Message;

Config TestConfig(khep::app::DriveMode mode = khep::app::DriveMode::kIdle) {
  Config c;
  khep::app::ResolveDefaults(&c);
  c.drive_mode = mode;
  return c;
}

LinkEvent Up(khep::link::Protocol p = khep::link::Protocol::kBinary) {
  khep::link::SessionUp up;
  up.protocol = p;
  up.info.period_ms = 20;
  return up;
}

LinkEvent Tel(uint32_t t_ms, int32_t l, int32_t r, bool stock = false, uint16_t front_ir = 0) {
  khep_telemetry t{};
  t.t_ms = t_ms;
  t.left_pulses = l;
  t.right_pulses = r;
  t.ir[2] = front_ir;
  t.ir[3] = front_ir;
  t.x_um = 7;
  return khep::link::Received{Message(t), t_ms, stock};
}

std::vector<Message> Feed(Pipeline& p, const LinkEvent& e) {
  std::vector<Message> out;
  p.OnEvent(e, &out);
  return out;
}

void test_straight_drive_dead_reckoning(void** state) {
  (void)state;
  Pipeline p(TestConfig());
  Feed(p, Up());
  for (int i = 0; i < 101; i++) Feed(p, Tel(1000 + 20u * i, 10 * i, 10 * i));
  // 100 steps of 10 pulses at 80 um a pulse.
  assert_int_equal(p.host_pose().x_um, 100 * 10 * static_cast<int>(KHEP_PULSE_NM / 1000));
  assert_int_equal(p.host_pose().y_um, 0);
  assert_int_equal(p.host_pose().theta, 0);
  // Mission time is robot time (sim time in khep-sim) until a restart.
  assert_int_equal(p.mission_t_ms(), 3000);
  assert_true(p.firmware_pose_valid());
  assert_int_equal(p.firmware_pose().x_um, 7);
  assert_true(std::fabs(p.telemetry_rate_hz() - 50.0) < 1e-9);
}

void test_spin_in_place(void** state) {
  (void)state;
  Pipeline p(TestConfig());
  Feed(p, Up());
  // Half a turn: the wheels travel pi * wheel_base / 2 each, in opposite
  // directions.
  const double per_wheel_um = M_PI * KHEP_WHEEL_BASE_UM / 2.0;
  const int pulses = static_cast<int>(std::lround(per_wheel_um / (KHEP_PULSE_NM / 1000.0)));
  for (int i = 0; i <= 100; i++) {
    int d = pulses * i / 100;
    Feed(p, Tel(20u * i, -d, d));
  }
  int heading = static_cast<int>(p.host_pose().theta >> 16);
  assert_true(std::abs(heading - 32768) < 40);  // 40/65536 turn: 0.2 degrees
  assert_true(std::abs(p.host_pose().x_um) < 50);
  assert_true(std::abs(p.host_pose().y_um) < 50);
}

void test_restart_keeps_pose_and_time(void** state) {
  (void)state;
  Pipeline p(TestConfig());
  Feed(p, Up());
  for (int i = 0; i <= 50; i++) Feed(p, Tel(5000 + 20u * i, 10 * i, 10 * i));
  khep::PoseFx before = p.host_pose();
  uint64_t t_before = p.mission_t_ms();
  Feed(p, khep::link::SessionDown{"port closed"});
  Feed(p, Tel(100, 0, 0));  // no session: ignored
  assert_int_equal(p.mission_t_ms(), t_before);
  Feed(p, Up());
  // The robot restarted: clock and counters from zero.
  Feed(p, Tel(0, 0, 0));
  assert_int_equal(p.mission_t_ms(), t_before + 20);
  assert_int_equal(p.host_pose().x_um, before.x_um);
  for (int i = 1; i <= 10; i++) Feed(p, Tel(20u * i, 10 * i, 10 * i));
  assert_int_equal(p.mission_t_ms(), t_before + 20 + 200);
  assert_int_equal(p.host_pose().x_um, before.x_um + 10 * 10 * 80);
  std::string s = p.Summary();
  assert_true(s.find("robot_restarts: 1\n") != std::string::npos);
  assert_true(s.find("sessions: 2\n") != std::string::npos);
  assert_true(s.find("odometry_jumps: 0\n") != std::string::npos);
}

void test_stock_has_no_firmware_pose(void** state) {
  (void)state;
  Pipeline p(TestConfig());
  Feed(p, Up(khep::link::Protocol::kStock));
  for (int i = 0; i < 5; i++) Feed(p, Tel(100u * i, i, i, true));
  assert_false(p.firmware_pose_valid());
  assert_true(p.Summary().find("firmware_pose: none") != std::string::npos);
}

void test_idle_commands_on_robot_time(void** state) {
  (void)state;
  Pipeline p(TestConfig());
  Feed(p, Up());
  int commands = 0;
  for (int i = 0; i < 50; i++) {  // one second of mission time
    for (const Message& m : Feed(p, Tel(20u * i, 0, 0))) {
      const auto& s = std::get<khep_set_speed>(m);
      assert_int_equal(s.left, 0);
      assert_int_equal(s.right, 0);
      commands++;
    }
  }
  assert_int_equal(commands, 10);  // at 0, 100, ..., 900 ms
  // A new session commands again at once.
  Feed(p, Up());
  assert_int_equal(Feed(p, Tel(990, 0, 0)).size(), 1);
}

void test_wander_avoids_the_front(void** state) {
  (void)state;
  Config c = TestConfig(khep::app::DriveMode::kWander);
  Pipeline p(c);
  Feed(p, Up());
  std::vector<Message> m = Feed(p, Tel(0, 0, 0));
  assert_int_equal(m.size(), 1);
  assert_int_equal(std::get<khep_set_speed>(m[0]).left, c.cruise);
  assert_int_equal(std::get<khep_set_speed>(m[0]).right, c.cruise);
  m = Feed(p, Tel(20, 0, 0, false, 900));  // wall ahead: spin at once
  assert_int_equal(m.size(), 1);
  const auto& spin = std::get<khep_set_speed>(m[0]);
  assert_int_equal(spin.left, -spin.right);
  assert_true(spin.left != 0);
  assert_int_equal(Feed(p, Tel(40, 0, 0, false, 900)).size(), 0);  // unchanged, not due
  m = Feed(p, Tel(60, 0, 0, false, 0));                            // clear again: cruise
  assert_int_equal(std::get<khep_set_speed>(m.at(0)).left, c.cruise);
}

void test_deterministic_outputs(void** state) {
  (void)state;
  std::string summaries[2];
  std::string tum[2];
  for (int run = 0; run < 2; run++) {
    Pipeline p(TestConfig(khep::app::DriveMode::kWander));
    std::ostringstream host, fw;
    p.set_trajectory_outputs(&host, &fw);
    Feed(p, Up());
    for (int i = 0; i < 500; i++) {
      Feed(p, Tel(20u * i, 7 * i + (i % 3), 9 * i, false, static_cast<uint16_t>((i * 37) % 1024)));
    }
    summaries[run] = p.Summary();
    tum[run] = host.str() + fw.str();
  }
  assert_string_equal(summaries[0].c_str(), summaries[1].c_str());
  assert_true(tum[0] == tum[1]);
  assert_true(summaries[0].find("commands: 0") == std::string::npos);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_straight_drive_dead_reckoning),
      cmocka_unit_test(test_spin_in_place),
      cmocka_unit_test(test_restart_keeps_pose_and_time),
      cmocka_unit_test(test_stock_has_no_firmware_pose),
      cmocka_unit_test(test_idle_commands_on_robot_time),
      cmocka_unit_test(test_wander_avoids_the_front),
      cmocka_unit_test(test_deterministic_outputs),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
