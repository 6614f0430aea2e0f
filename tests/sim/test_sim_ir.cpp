// khep::sim sensors: the IR model against the published white-wall table
// (hardware sheet section 3), its noise and saturation, per-sensor spread,
// fault injection, and ambient light against the rnr-sdk lamp table.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/monotone_cubic.hpp"
#include "khep/sim/robot.hpp"
#include "sim_test_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

using khep::mapping::IrResponse;
using khep::sim::Pose2;
using khep::sim::SimRobot;
using khep::sim::World;
using khep::sim::testing::QuietBox;

namespace {

struct TablePoint {
  double d_mm;
  double value;
};
// rnr-sdk white-sheet table, as printed in the hardware sheet.
const TablePoint kTable[] = {{8, 1023}, {10, 1000}, {20, 450}, {30, 275}, {40, 190}, {50, 150},
                             {60, 125}, {70, 110},  {80, 100}, {90, 90},  {100, 80}};

// Robot facing the x = 1.0 wall with its front sensors (2, 3: 29 mm ahead)
// at d_mm from it.
Pose2 FacingWall(double d_mm) { return Pose2{1.0 - 0.029 - d_mm / 1000, 0.4, 0}; }

void test_curve_passes_through_table(void** state) {
  (void)state;
  // The simulated robot's default curve: the table, the contact point in
  // front, floor 80.
  const World w = khep::sim::MakeWorld(khep::sim::testing::BoxMap(1.0, 0.8), Pose2{0.5, 0.4, 0});
  const IrResponse& curve = w.ir.curve;
  assert_int_equal(curve.points().size(), 12);
  assert_int_equal(curve.RawAt(0), 1529);
  assert_int_equal(w.ir.curve_floor, 80);
  for (const auto& p : kTable)
    assert_int_equal(curve.RawAt(static_cast<int32_t>(p.d_mm * 1000)), static_cast<int>(p.value));
  // The sensors read it smooth between the points (a monotone cubic): it
  // passes through every point, never rises with distance, never leaves
  // the two neighbouring values, and is not the straight line between them.
  const khep::mapping::MonotoneCubic smooth = khep::mapping::SmoothCurveMm(curve);
  for (const auto& p : kTable) assert_true(std::fabs(smooth(p.d_mm) - p.value) < 1e-9);
  assert_true(std::fabs(smooth(0) - 1529) < 1e-9);
  double prev = smooth(0);
  for (double d = 0.25; d <= 120; d += 0.25) {
    const double v = smooth(d);
    assert_true(v <= prev + 1e-9);
    prev = v;
  }
  assert_true(smooth(15) < 1000 && smooth(15) > 450);
  assert_true(std::fabs(smooth(15) - curve.RawAt(15000)) > 5);
  assert_int_equal(curve.RawAt(15000), 725);  // the linear model: halfway from 1000 to 450
  assert_true(smooth(150) == 80);
  // Beyond the table the curve holds the floor: no reflected signal.
  assert_int_equal(curve.RawAt(100000), 80);
  assert_int_equal(curve.RawAt(150000), w.ir.curve_floor);
}

void test_robot_reads_its_world_curve(void** state) {
  (void)state;
  // A world with its own curve: the ray cone reads that curve, over that
  // curve's floor.
  World w = QuietBox(1.0, 0.8, FacingWall(30));
  w.ir.curve = IrResponse({{10000, 900}, {50000, 100}});
  w.ir.curve_floor = 100;
  SimRobot r(w, 1);
  for (int k : {2, 3}) assert_true(std::fabs(r.IrNominal(k) - 500) < 1e-9);
  assert_true(std::fabs(r.IrNominal(6) - 100) < 1e-9);
}

void test_ray_cone_matches_table_on_flat_wall(void** state) {
  (void)state;
  for (const auto& p : kTable) {
    World w = QuietBox(1.0, 0.8, FacingWall(p.d_mm));
    SimRobot r(w, 1);
    for (int k : {2, 3}) {
      const double v = r.IrNominal(k);
      assert_true(std::fabs(v - p.value) <= 0.005 * p.value);
    }
    // Sensors facing away see nothing.
    assert_true(std::fabs(r.IrNominal(6) - w.ir.curve_floor) < 1e-9);
  }
}

void test_table_report_with_noise(void** state) {
  (void)state;
  // The report of the closing note: nominal model, then the noisy readings
  // of a nominal sensor (gain 1, floor 80) with the default noise.
  std::printf("  d_mm  table  model  noisy_mean  noisy_std  (sensor 2, 4000 refreshes)\n");
  for (const auto& p : kTable) {
    World w = QuietBox(1.0, 0.8, FacingWall(p.d_mm));
    const World def = khep::sim::MakeWorld(w.map, w.start);
    w.ir.mult_noise = def.ir.mult_noise;
    w.ir.floor_noise = def.ir.floor_noise;
    SimRobot r(w, 7);
    double s = 0, s2 = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
      r.RefreshSensors();
      const double v = r.ir()[2];
      s += v;
      s2 += v * v;
    }
    const double mean = s / n, sd = std::sqrt(std::max(0.0, s2 / n - mean * mean));
    std::printf("  %4.0f  %5.0f  %5.1f  %10.1f  %9.1f\n", p.d_mm, p.value, r.IrNominal(2), mean,
                sd);
    if (p.value < 1000) {
      // Unsaturated: mean on the table, spread as configured.
      assert_true(std::fabs(mean - p.value) < 0.02 * p.value + 2);
      const double want_sd = std::hypot(w.ir.mult_noise * (p.value - 80), w.ir.floor_noise);
      assert_true(std::fabs(sd / want_sd - 1) < 0.15);
    } else {
      assert_true(mean > 950);
    }
  }
}

void test_saturation_and_contact(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, Pose2{1.0 - 0.035, 0.4, 0});  // touching the wall
  const World def = khep::sim::MakeWorld(w.map, w.start);
  w.ir.mult_noise = def.ir.mult_noise;
  w.ir.floor_noise = def.ir.floor_noise;
  SimRobot r(w, 3);
  // 6 mm from the sensors: the curve is above the ADC range, so the noisy
  // readings mostly clip at 1023 and never exceed it.
  std::printf("contact: sensor distance 6 mm, model %.0f before clipping\n", r.IrNominal(2));
  int max_seen = 0, saturated = 0, low = 1023;
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    r.RefreshSensors();
    for (int k : {2, 3}) {
      max_seen = std::max<int>(max_seen, r.ir()[k]);
      low = std::min<int>(low, r.ir()[k]);
      saturated += r.ir()[k] == 1023;
    }
  }
  std::printf("contact: %.1f %% of readings at 1023, lowest %d\n", 100.0 * saturated / (2 * n),
              low);
  assert_int_equal(max_seen, 1023);
  assert_true(saturated > 2 * n * 7 / 10);
  assert_true(low > 650);  // 10 % noise: 4.4 sigma below the model
}

void test_far_field_reads_the_floor(void** state) {
  (void)state;
  // Default noise and spread: with nothing in range each sensor reads its
  // own drawn floor.
  World w = khep::sim::MakeWorld(khep::sim::testing::BoxMap(1.0, 0.8), Pose2{0.5, 0.4, 0});
  SimRobot r(w, 11);
  std::vector<double> sum(8, 0);
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    r.RefreshSensors();
    for (int k = 0; k < 8; ++k) sum[k] += r.ir()[k];
  }
  for (int k = 0; k < 8; ++k) {
    const double floor_k = r.drawn().ir_floor[k];
    const double mean = sum[k] / n;
    // Clamping at 0 lifts the mean of a floor near 0.
    assert_true(std::fabs(mean - floor_k) < (floor_k < 15 ? 6.0 : 1.0));
  }
}

void test_per_sensor_spread(void** state) {
  (void)state;
  World w = khep::sim::MakeWorld(khep::sim::testing::BoxMap(1.0, 0.8), Pose2{0.5, 0.4, 0});
  std::vector<double> g, f;
  for (uint64_t seed = 1; seed <= 100; ++seed) {
    SimRobot r(w, seed);
    for (int k = 0; k < 8; ++k) {
      g.push_back(r.drawn().ir_gain[k]);
      f.push_back(r.drawn().ir_floor[k]);
    }
  }
  auto sd = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (v.size() - 1));
  };
  std::printf(
      "per-sensor gain std %.3f (configured %.3f), floor std %.1f (configured %.1f, "
      "clamped to 0..200)\n",
      sd(g), w.ir.gain_sigma, sd(f), w.ir.floor_sigma);
  assert_true(std::fabs(sd(g) / w.ir.gain_sigma - 1) < 0.15);
  assert_true(std::fabs(sd(f) / w.ir.floor_sigma - 1) < 0.2);
  // Sensors of one robot differ.
  SimRobot r(w, 5);
  assert_true(r.drawn().ir_gain[0] != r.drawn().ir_gain[1]);
}

void test_dead_and_stuck_sensors(void** state) {
  (void)state;
  World w = QuietBox(1.0, 0.8, FacingWall(20));
  SimRobot r(w, 1);
  r.ForceIr(2, 0);
  r.ForceIr(6, 1023);
  r.RefreshSensors();
  assert_int_equal(r.ir()[2], 0);
  assert_int_equal(r.ir()[6], 1023);
  assert_true(std::abs(r.ir()[3] - 450) <= 1);
  r.ForceIr(2, -1);
  r.RefreshSensors();
  assert_true(std::abs(r.ir()[2] - 450) <= 1);
}

void test_ambient_dark_range(void** state) {
  (void)state;
  World w = khep::sim::MakeWorld(khep::sim::testing::BoxMap(1.0, 0.8), Pose2{0.5, 0.4, 0});
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SimRobot r(w, seed);
    std::vector<double> sum(8, 0);
    for (int i = 0; i < 200; ++i) {
      r.RefreshSensors();
      for (int k = 0; k < 8; ++k) sum[k] += r.ambient()[k];
    }
    for (int k = 0; k < 8; ++k) {
      const double mean = sum[k] / 200;
      assert_true(mean > 445 && mean < 525);
    }
  }
}

void test_ambient_lamp_table(void** state) {
  (void)state;
  // rnr-sdk 50 W lamp: 100 at 100 mm, 250 at 200 mm, 400 at 550 mm, 450 at 900 mm.
  const TablePoint lamp[] = {{75, 75}, {100, 100}, {200, 250}, {550, 400}, {900, 450}};
  std::printf("  lamp_mm  table  model(sensor 2, dark 500)\n");
  for (const auto& p : lamp) {
    World w = QuietBox(1.5, 0.8, Pose2{0.2, 0.4, 0});
    w.ambient.dark_min = w.ambient.dark_max = 500;
    // Lamp straight ahead of sensor 2 (at +29, +7 mm).
    w.food.push_back(khep::sim::Lamp{0.2 + 0.029 + p.d_mm / 1000, 0.407, 1.0, 0.1});
    SimRobot r(w, 1);
    r.RefreshSensors();
    std::printf("  %7.0f  %5.0f  %5d\n", p.d_mm, p.value, r.ambient()[2]);
    assert_true(std::abs(r.ambient()[2] - p.value) <= 2);
    // Sensors facing away from the lamp see less of it.
    assert_true(r.ambient()[6] > r.ambient()[2]);
  }
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_curve_passes_through_table),
      cmocka_unit_test(test_robot_reads_its_world_curve),
      cmocka_unit_test(test_ray_cone_matches_table_on_flat_wall),
      cmocka_unit_test(test_table_report_with_noise),
      cmocka_unit_test(test_saturation_and_contact),
      cmocka_unit_test(test_far_field_reads_the_floor),
      cmocka_unit_test(test_per_sensor_spread),
      cmocka_unit_test(test_dead_and_stuck_sensors),
      cmocka_unit_test(test_ambient_dark_range),
      cmocka_unit_test(test_ambient_lamp_table),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
