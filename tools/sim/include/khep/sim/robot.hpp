// SimRobot: one simulated Khepera II in a World. Differential-drive
// physics with speed-controller lag, encoder quantisation, seeded wheel
// slip and wall collisions; IR proximity and ambient sensors.
//
// The caller owns time: Step(dt) advances the physics (call it at 1 kHz or
// faster), RefreshSensors() recomputes the 8 proximity and 8 ambient values
// (the BIOS does it every 20 ms). Nothing here does I/O or reads a clock,
// so khep-sim, khep-eval and tests drive it the same way.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "khep/mapping/monotone_cubic.hpp"
#include "khep/sim/grid.hpp"
#include "khep/sim/rng.hpp"
#include "khep/sim/world.hpp"

namespace khep::sim {

// Something that happened, for the ground-truth event log.
struct Event {
  double t_s = 0;      // sim time
  std::string kind;    // "collision", "lamp", "nest", "pickup", "delivery", "kidnap", ...
  std::string detail;  // "key=value ..." pairs
};

// Per-run draws from the seed (written to params.yaml by --out).
struct DrawnParams {
  double wheel_base_error = 0;   // relative
  double left_scale_error = 0;   // relative
  double right_scale_error = 0;  // relative
  std::array<double, kIrCount> ir_gain{};
  std::array<double, kIrCount> ir_floor{};
  std::array<double, kIrCount> ambient_dark{};
};

class SimRobot {
 public:
  // seed: the run's master seed (World::seed or --seed).
  SimRobot(const World& world, uint64_t seed);

  // Wheel speed set points, pulses per 10 ms (what hal_wheels_set_speed
  // receives). Each wheel's speed follows its set point with the first-order
  // lag RobotParams::speed_tau_s.
  void SetWheelCommand(int16_t left, int16_t right);

  // Advance the physics by dt_s (<= 1 ms for the contract "1 kHz or faster").
  void Step(double dt_s);

  // Recompute proximity and ambient readings at the current pose.
  void RefreshSensors();

  // Teleport (kidnap). The wheels keep their speeds; logs a "kidnap" event.
  void Teleport(const Pose2& to);

  // Preset the encoder counters (stock command G).
  void SetEncoders(int32_t left, int32_t right);

  // Force proximity sensor k to a fixed reading (fault injection: 0 dead,
  // 1023 stuck); -1 clears.
  void ForceIr(int k, int value);

  double t_s() const { return t_s_; }
  const Pose2& pose() const { return pose_; }
  // Cumulative encoder counters, two's-complement wrapped to 32 bits.
  int32_t left_pulses() const;
  int32_t right_pulses() const;
  // Wheel speeds now, in pulses per 10 ms (stock command E).
  double left_speed_units() const;
  double right_speed_units() const;
  const std::array<uint16_t, kIrCount>& ir() const { return ir_; }
  const std::array<uint16_t, kIrCount>& ambient() const { return ambient_; }
  // Whether the last Step was blocked by a wall (the robot stopped or slid).
  bool blocked() const { return blocked_; }
  const DrawnParams& drawn() const { return drawn_; }
  const World& world() const { return world_; }
  const Grid& grid() const { return grid_; }

  // Events since the last call, oldest first.
  std::vector<Event> TakeEvents();

  // The noiseless reading of sensor k for a nominal sensor (gain 1, floor
  // world().ir.curve_floor) at the current pose: the ray-cone model alone,
  // through the robot's curve (world().ir.curve, smooth). For tests
  // and the IR table report.
  double IrNominal(int k) const;

 private:
  double IrConeSignal(int k) const;
  void CheckZones();
  void Log(const std::string& kind, const std::string& detail);

  World world_;
  Grid grid_;
  Rng slip_rng_, ir_rng_, amb_rng_;
  DrawnParams drawn_;
  // world_.ir.curve, smooth between its points: raw against distance in mm.
  mapping::MonotoneCubic white_wall_;
  double true_wheel_base_m_ = 0;

  double t_s_ = 0;
  Pose2 pose_;
  int16_t cmd_left_ = 0, cmd_right_ = 0;
  double v_left_ = 0, v_right_ = 0;      // wheel surface speeds, m/s
  double enc_left_ = 0, enc_right_ = 0;  // encoder travel, pulses (fractional)
  int64_t enc_off_left_ = 0, enc_off_right_ = 0;
  std::array<int, kIrCount> forced_ir_{};
  std::array<uint16_t, kIrCount> ir_{};
  std::array<uint16_t, kIrCount> ambient_{};

  bool blocked_ = false;
  bool in_contact_ = false;  // debounced collision state for events
  double free_since_s_ = 0;
  std::vector<bool> in_lamp_;
  bool in_nest_ = false;
  // Food (CheckZones): lamp i's, picked up and not yet delivered.
  std::vector<bool> carrying_;
  bool at_rest_ = false;     // both wheels below kRestSpeedMS
  double rest_since_s_ = 0;  // when the robot came to rest
  std::vector<Event> events_;
};

}  // namespace khep::sim
