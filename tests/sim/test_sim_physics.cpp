// khep::sim physics: straight line, spin in place, collision stop and
// slide (with the encoders still counting), slip statistics against the
// configured values.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "khep/sim/robot.hpp"
#include "sim_test_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

using khep::sim::Pose2;
using khep::sim::SimRobot;
using khep::sim::World;
using khep::sim::testing::QuietBox;

namespace {

constexpr double kUnit = 0.00008 / 0.01;  // m/s per speed unit

void Run(SimRobot* r, double seconds) {
  const int steps = static_cast<int>(seconds * 1000 + 0.5);
  for (int i = 0; i < steps; ++i) r->Step(0.001);
}

// Distance covered by a first-order lag reaching speed v after t seconds.
double LagDistance(double v, double t, double tau) {
  return v * (t - tau * (1 - std::exp(-t / tau)));
}

void test_straight_line(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.2, 0.4, 0});
  SimRobot r(w, 1);
  r.SetWheelCommand(10, 10);
  Run(&r, 2.0);
  const double want = LagDistance(10 * kUnit, 2.0, w.robot.speed_tau_s);
  std::printf("straight: x %.6f m (analytic %.6f), y %.2e, theta %.2e, pulses %d/%d\n",
              r.pose().x_m - 0.2, want, r.pose().y_m - 0.4, r.pose().theta_rad, r.left_pulses(),
              r.right_pulses());
  assert_true(std::fabs(r.pose().x_m - 0.2 - want) < 0.0002);
  assert_true(std::fabs(r.pose().y_m - 0.4) < 1e-9);
  assert_true(std::fabs(r.pose().theta_rad) < 1e-9);
  // Encoders: floor of the travel in pulses (quantised, never ahead).
  const int pulses = static_cast<int>(std::floor(want / w.robot.pulse_m));
  assert_true(std::abs(r.left_pulses() - pulses) <= 2);
  assert_int_equal(r.left_pulses(), r.right_pulses());
  // Steady state: the speed has converged to the command.
  assert_true(std::fabs(r.left_speed_units() - 10) < 0.01);
  assert_false(r.blocked());
}

void test_first_order_response(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.2, 0.4, 0});
  SimRobot r(w, 1);
  r.SetWheelCommand(40, 40);
  Run(&r, w.robot.speed_tau_s);
  // One time constant: 1 - 1/e of the step.
  assert_true(std::fabs(r.left_speed_units() - 40 * (1 - std::exp(-1.0))) < 0.2);
}

void test_spin_in_place(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.5, 0.4, 0});
  SimRobot r(w, 1);
  r.SetWheelCommand(-10, 10);
  const double t = 1.0;
  Run(&r, t);
  const double want = 2 * LagDistance(10 * kUnit, t, w.robot.speed_tau_s) / w.robot.wheel_base_m;
  std::printf("spin: theta %.6f rad (analytic %.6f), drift %.2e m\n", r.pose().theta_rad, want,
              std::hypot(r.pose().x_m - 0.5, r.pose().y_m - 0.4));
  // The discrete lag leads the continuous one by half a step (0.04 mm a wheel).
  assert_true(std::fabs(r.pose().theta_rad - want) < 3e-3);
  assert_true(std::hypot(r.pose().x_m - 0.5, r.pose().y_m - 0.4) < 1e-9);
  assert_true(r.left_pulses() < 0 && r.right_pulses() > 0);
  assert_true(std::abs(r.left_pulses() + r.right_pulses()) <= 1);
}

void test_collision_stops_encoders_count(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.85, 0.4, 0});
  SimRobot r(w, 1);
  r.SetWheelCommand(20, 20);
  Run(&r, 3.0);
  const double stop_x = 1.0 - w.robot.body_radius_m;
  std::printf("collision: x %.5f (wall contact at %.5f), pulses %d (%.3f m of wheel travel)\n",
              r.pose().x_m, stop_x, r.left_pulses(), r.left_pulses() * w.robot.pulse_m);
  assert_true(r.blocked());
  assert_true(std::fabs(r.pose().x_m - stop_x) < 0.001);
  // The wheels spin on: the encoders count the full commanded travel.
  const double travel = LagDistance(20 * kUnit, 3.0, w.robot.speed_tau_s);
  assert_true(std::fabs(r.left_pulses() * w.robot.pulse_m - travel) < 0.001);
  assert_true(r.left_pulses() * w.robot.pulse_m > 3 * (r.pose().x_m - 0.85));
  // One contact, one event.
  int collisions = 0;
  for (const auto& e : r.TakeEvents())
    if (e.kind == "collision") {
      ++collisions;
      assert_non_null(std::strstr(e.detail.c_str(), "mode=stop"));
    }
  assert_int_equal(collisions, 1);
  // Backing off works.
  r.SetWheelCommand(-20, -20);
  Run(&r, 0.5);
  assert_false(r.blocked());
  assert_true(r.pose().x_m < stop_x - 0.02);
}

void test_collision_slides_along_wall(void** state) {
  (void)state;
  // Heading 30 degrees into the top wall: the robot slides along it.
  World w = QuietBox(1.0, 0.8, Pose2{0.3, 0.72, 30 * khep::sim::kDegToRad});
  SimRobot r(w, 1);
  r.SetWheelCommand(20, 20);
  Run(&r, 1.0);
  const double x1 = r.pose().x_m;
  Run(&r, 1.0);
  std::printf("slide: y %.5f (contact at %.5f), x advanced %.4f m in 1 s\n", r.pose().y_m,
              0.8 - w.robot.body_radius_m, r.pose().x_m - x1);
  assert_true(r.blocked());
  assert_true(std::fabs(r.pose().y_m - (0.8 - w.robot.body_radius_m)) < 0.001);
  // Along the wall the robot moves at about v cos(30 deg).
  assert_true(r.pose().x_m - x1 > 0.5 * 20 * kUnit * std::cos(30 * khep::sim::kDegToRad));
  bool slid = false;
  for (const auto& e : r.TakeEvents())
    if (e.kind == "collision" && std::strstr(e.detail.c_str(), "mode=slide")) slid = true;
  assert_true(slid);
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}
double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

void test_slip_systematic_draws(void** state) {
  (void)state;
  World w = khep::sim::MakeWorld(khep::sim::testing::BoxMap(1.0, 0.8), Pose2{0.5, 0.4, 0});
  std::vector<double> base, left, right;
  for (uint64_t seed = 1; seed <= 400; ++seed) {
    SimRobot r(w, seed);
    base.push_back(r.drawn().wheel_base_error);
    left.push_back(r.drawn().left_scale_error);
    right.push_back(r.drawn().right_scale_error);
  }
  std::printf(
      "systematic draws over 400 seeds: wheel base std %.4f (configured %.4f), "
      "scale std %.4f / %.4f (configured %.4f)\n",
      Std(base), w.slip.wheel_base_sigma, Std(left), Std(right), w.slip.wheel_scale_sigma);
  assert_true(std::fabs(Std(base) / w.slip.wheel_base_sigma - 1) < 0.15);
  assert_true(std::fabs(Std(left) / w.slip.wheel_scale_sigma - 1) < 0.15);
  assert_true(std::fabs(Std(right) / w.slip.wheel_scale_sigma - 1) < 0.15);
  assert_true(std::fabs(Mean(base)) < 3 * w.slip.wheel_base_sigma / std::sqrt(400.0));
}

void test_slip_systematic_effect(void** state) {
  (void)state;
  // A fixed +2 % left / -1 % right scale error bends a straight run.
  World w = QuietBox(1.0, 0.8, Pose2{0.1, 0.4, 0});
  w.slip.left_scale_error = 0.02;
  w.slip.right_scale_error = -0.01;
  SimRobot r(w, 1);
  r.SetWheelCommand(20, 20);
  Run(&r, 2.0);
  const double enc = r.left_pulses() * w.robot.pulse_m;  // both wheels alike
  const double dth_want = enc * (-0.01 - 0.02) / w.robot.wheel_base_m;
  std::printf("scale error: heading %.4f rad (expected %.4f)\n", r.pose().theta_rad, dth_want);
  assert_true(std::fabs(r.pose().theta_rad - dth_want) < 0.002);
}

void test_slip_random_statistics(void** state) {
  (void)state;
  // Random slip only: after D metres of wheel travel each wheel's ground
  // travel has std k sqrt(D), so the distance (mean of the wheels) has
  // std k sqrt(D / 2) and the heading k sqrt(2 D) / b.
  World w = QuietBox(1.0, 0.8, Pose2{0.1, 0.4, 0});
  w.slip.noise_m_per_sqrt_m = 0.003;
  const int runs = 300;
  std::vector<double> dist, head;
  double travel = 0;
  for (int s = 1; s <= runs; ++s) {
    SimRobot r(w, static_cast<uint64_t>(s));
    r.SetWheelCommand(50, 50);
    Run(&r, 1.5);
    travel = r.left_pulses() * w.robot.pulse_m;
    dist.push_back(std::hypot(r.pose().x_m - 0.1, r.pose().y_m - 0.4) - travel);
    head.push_back(r.pose().theta_rad);
  }
  const double k = w.slip.noise_m_per_sqrt_m;
  const double want_d = k * std::sqrt(travel / 2);
  const double want_h = k * std::sqrt(2 * travel) / w.robot.wheel_base_m;
  std::printf(
      "random slip over %d runs of %.3f m: distance std %.5f m (model %.5f), "
      "heading std %.5f rad (model %.5f), distance mean %.5f\n",
      runs, travel, Std(dist), want_d, Std(head), want_h, Mean(dist));
  assert_true(std::fabs(Std(dist) / want_d - 1) < 0.2);
  assert_true(std::fabs(Std(head) / want_h - 1) < 0.2);
  assert_true(std::fabs(Mean(dist)) < 4 * want_d / std::sqrt(static_cast<double>(runs)) + 0.0002);
}

void test_slip_independent_of_step_rate(void** state) {
  (void)state;
  // The noise model is a random walk in distance: 2 kHz gives the same spread.
  World w = QuietBox(1.0, 0.8, Pose2{0.1, 0.4, 0});
  w.slip.noise_m_per_sqrt_m = 0.003;
  std::vector<double> a, b;
  for (int s = 1; s <= 200; ++s) {
    SimRobot r1(w, s), r2(w, s + 1000);
    r1.SetWheelCommand(50, 50);
    r2.SetWheelCommand(50, 50);
    for (int i = 0; i < 1500; ++i) r1.Step(0.001);
    for (int i = 0; i < 3000; ++i) r2.Step(0.0005);
    a.push_back(r1.pose().theta_rad);
    b.push_back(r2.pose().theta_rad);
  }
  std::printf("heading std 1 kHz %.5f, 2 kHz %.5f\n", Std(a), Std(b));
  assert_true(std::fabs(Std(a) / Std(b) - 1) < 0.25);
}

void test_kidnap_and_encoder_preset(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.5, 0.4, 0});
  SimRobot r(w, 1);
  r.SetEncoders(1000, -5);
  assert_int_equal(r.left_pulses(), 1000);
  assert_int_equal(r.right_pulses(), -5);
  r.Teleport(Pose2{0.2, 0.2, 1.0});
  assert_true(r.pose().x_m == 0.2 && r.pose().y_m == 0.2);
  const auto ev = r.TakeEvents();
  assert_int_equal(ev.size(), 1);
  assert_string_equal(ev[0].kind.c_str(), "kidnap");
}

void test_lamp_and_nest_events(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.2, 0.4, 0});
  w.nest = khep::sim::Nest{0.2, 0.4, 0.1};
  w.food.push_back(khep::sim::Lamp{0.6, 0.4, 1.0, 0.1});
  SimRobot r(w, 1);
  r.SetWheelCommand(40, 40);  // 0.32 m/s: past the lamp, back home
  Run(&r, 1.9);               // to x = 0.8: beyond the lamp's exit radius (1.5 x reach)
  r.SetWheelCommand(-40, -40);
  Run(&r, 2.2);
  int lamps = 0, nests = 0;
  for (const auto& e : r.TakeEvents()) {
    std::printf("event %.3f %s %s\n", e.t_s, e.kind.c_str(), e.detail.c_str());
    if (e.kind == "lamp") {
      ++lamps;
      assert_non_null(std::strstr(e.detail.c_str(), "index=0"));
      // 0.3 m to the reach circle at 0.32 m/s; back from x = 0.8 after 1.9 s.
      assert_true((e.t_s > 0.9 && e.t_s < 1.2) || (e.t_s > 2.2 && e.t_s < 2.5));
    }
    if (e.kind == "nest") ++nests;
    // Driving through a lamp and the nest picks up and delivers nothing.
    assert_string_not_equal(e.kind.c_str(), "pickup");
    assert_string_not_equal(e.kind.c_str(), "delivery");
  }
  assert_int_equal(lamps, 2);  // out past it, and back
  assert_int_equal(nests, 1);  // left at the start (no event), came back once
}

// Events of kind k taken from r, their details.
std::vector<std::string> Taken(SimRobot* r, const char* k) {
  std::vector<std::string> out;
  for (const auto& e : r->TakeEvents()) {
    std::printf("event %.3f %s %s\n", e.t_s, e.kind.c_str(), e.detail.c_str());
    if (e.kind == k) out.push_back(e.detail);
  }
  return out;
}

void test_food_is_picked_up_and_delivered_by_stopping(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.2, 0.4, 0});
  w.nest = khep::sim::Nest{0.2, 0.4, 0.1};
  w.food.push_back(khep::sim::Lamp{0.6, 0.4, 1.0, 0.1});
  w.food.push_back(khep::sim::Lamp{0.6, 0.7, 1.0, 0.1});
  SimRobot r(w, 1);
  r.SetWheelCommand(40, 40);  // 0.32 m/s for 1.25 s: over lamp 0
  Run(&r, 1.25);
  r.SetWheelCommand(0, 0);
  Run(&r, 0.6);  // stopped, but not for a second yet
  assert_int_equal(Taken(&r, "pickup").size(), 0);
  Run(&r, 1.0);
  std::vector<std::string> up = Taken(&r, "pickup");
  assert_int_equal(up.size(), 1);
  assert_non_null(std::strstr(up[0].c_str(), "index=0"));
  Run(&r, 2.0);  // carried once, however long it stays
  assert_int_equal(Taken(&r, "pickup").size(), 0);
  r.SetWheelCommand(-40, -40);  // back to the nest
  Run(&r, 1.25);
  r.SetWheelCommand(0, 0);
  Run(&r, 0.6);
  assert_int_equal(Taken(&r, "delivery").size(), 0);
  Run(&r, 1.0);
  std::vector<std::string> del = Taken(&r, "delivery");
  assert_int_equal(del.size(), 1);
  assert_non_null(std::strstr(del[0].c_str(), "food=1 lamps=0 "));
  Run(&r, 2.0);  // nothing left to deliver
  assert_int_equal(Taken(&r, "delivery").size(), 0);
}

void test_encoder_wraps_32_bit(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{0.5, 0.4, 0});
  SimRobot r(w, 1);
  r.SetEncoders(2147483647, -2147483647 - 1);
  r.SetWheelCommand(10, -10);
  Run(&r, 0.2);
  assert_true(r.left_pulses() < 0);   // wrapped past INT32_MAX
  assert_true(r.right_pulses() > 0);  // wrapped past INT32_MIN
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_straight_line),
      cmocka_unit_test(test_first_order_response),
      cmocka_unit_test(test_spin_in_place),
      cmocka_unit_test(test_collision_stops_encoders_count),
      cmocka_unit_test(test_collision_slides_along_wall),
      cmocka_unit_test(test_slip_systematic_draws),
      cmocka_unit_test(test_slip_systematic_effect),
      cmocka_unit_test(test_slip_random_statistics),
      cmocka_unit_test(test_slip_independent_of_step_rate),
      cmocka_unit_test(test_kidnap_and_encoder_preset),
      cmocka_unit_test(test_lamp_and_nest_events),
      cmocka_unit_test(test_food_is_picked_up_and_delivered_by_stopping),
      cmocka_unit_test(test_encoder_wraps_32_bit),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
