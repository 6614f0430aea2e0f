// Reactive obstacle avoidance from the 8 raw IR proximity values, which
// overrides the path follower near obstacles.
//
// Sensor order (hardware sheet section 1): 0 left side, 1 left diagonal,
// 2 front left, 3 front right, 4 right diagonal, 5 right side, 6 rear right,
// 7 rear left. Values 0..1023, larger = nearer; a white wall reads about 1023
// at 8 mm, 450 at 20 mm, 190 at 40 mm, 100 at 80 mm, and every sensor has its
// own far-field floor (0..200 in the calibration data, hardware sheet
// section 3). So each sensor is first referred to its own floor:
//
//   IrBaseline: baseline_i = the lowest reading seen (starting at, and never
//   above, max_baseline), allowed to creep up by rise_per_s so that a single
//   low outlier does not bias it for good. signal_i = max(0, raw_i -
//   baseline_i). Nominal signal on a white wall: 920 at 10 mm, 370 at 20 mm,
//   195 at 30 mm, 110 at 40 mm, 70 at 50 mm.
//
// Avoidance then maps each signal to a nearness n_i = clamp((signal_i -
// caution_i) / (stop_i - caution_i), 0, 1) and changes the wanted twist:
//   forward (v > 0): v *= 1 - max(n_1..n_4) (the side sensors 0 and 5 only
//     steer: they see the walls the robot drives along); the turn rate
//     becomes turn_rad_s * (push_right - push_left) + omega * (1 - push),
//     push_left = max(n_0, n_1, n_2), push_right = max(n_3, n_4, n_5),
//     push = max(push_left, push_right), i.e. away from the nearer side;
//     head-on (both front sensors at stop and the sides balanced) it turns
//     toward the freer side, ties broken toward the wanted turn, else left.
//   backward (v < 0): v *= 1 - max(n_6, n_7).
//   turning in place (v == 0): unchanged (the body is round).
// The thresholds carry a wide margin because sensors differ by +-50 % in
// gain; all of them are configurable.
// This is a Braitenberg-style reactive layer (V. Braitenberg, "Vehicles",
// MIT Press 1984), not a planner: the mission replans when it has pushed
// the robot off its path.
#pragma once

#include <array>
#include <cstdint>

#include "khep/control/drive.hpp"

namespace khep::control {

constexpr int kIrCount = 8;
using IrReadings = std::array<uint16_t, kIrCount>;
using IrSignals = std::array<int, kIrCount>;

struct IrBaselineParams {
  // A floor above this is not believed (e.g. the robot started beside a
  // wall); the sources' floors reach 164, the simulator's 200.
  int max_baseline = 220;
  double rise_per_s = 1.0;  // counts per second the baseline may creep up
};

class IrBaseline {
 public:
  explicit IrBaseline(const IrBaselineParams& params = {});
  // Fold in one sample; dt_ms is the robot time since the previous sample.
  void Update(const IrReadings& raw, uint32_t dt_ms);
  // Readings referred to the baselines (>= 0).
  IrSignals Signals(const IrReadings& raw) const;
  double baseline(int i) const { return baseline_[i]; }

 private:
  IrBaselineParams params_;
  std::array<double, kIrCount> baseline_;
};

struct AvoidanceParams {
  // Signal where sensor i starts to act, and where it demands the full
  // effect (stop forward motion / full turn). Defaults: front pair from
  // about 45 mm down to 25 mm, diagonals from 35 mm to 15 mm, sides only
  // within about 15 mm, rear from 35 mm to 18 mm (nominal white wall).
  std::array<int, kIrCount> caution = {500, 160, 90, 90, 160, 500, 160, 160};
  std::array<int, kIrCount> stop = {950, 650, 280, 280, 650, 950, 450, 450};
  double turn_rad_s = 2.0;  // turn rate at full nearness
  uint32_t hold_ms = 400;   // recently_active stays true this long after
};

struct AvoidanceOutput {
  Twist twist;                   // the twist to use
  bool active = false;           // this call changed the wanted twist
  bool recently_active = false;  // active within the last hold_ms
  double front = 0;              // max(n_1..n_4), 0..1
  bool front_blocked = false;    // front >= 1
  bool rear_blocked = false;     // max(n_6, n_7) >= 1
  std::array<double, kIrCount> nearness{};
};

class Avoidance {
 public:
  explicit Avoidance(const AvoidanceParams& params = {}) : params_(params) {}
  // signals from IrBaseline::Signals; want from the follower; t_ms robot time.
  AvoidanceOutput Apply(const IrSignals& signals, const Twist& want, uint32_t t_ms);
  const AvoidanceParams& params() const { return params_; }

 private:
  AvoidanceParams params_;
  bool ever_active_ = false;
  uint32_t last_active_ms_ = 0;
};

}  // namespace khep::control
