// The robot-state stage: the robot's frames in (TELEMETRY, AMBIENT, the
// session's period), a plain RobotState out, the same for a live run and a
// replay of its log. Per TELEMETRY, in order:
//   1. mission time     t_ms plus an offset (0 until the robot restarts, so
//                       mission time is robot time, = sim time in khep-sim)
//                       that keeps time increasing when the robot restarts
//                       (its clock and counters go to 0);
//   2. dead reckoning   host odometry from the encoder counts (khep_odom,
//                       the firmware's integrator), beside the firmware
//                       pose; in the map frame it starts at the start pose;
//   3. IR health        the monitor (sensor_health.hpp) on the raw
//                       readings, the odometry and the caller's
//                       wall_expected_mask;
//   4. trusted IR       a sensor the monitor has flagged reads "nothing
//                       seen": its current lower-envelope floor
//                       (control::IrBaseline), so a behaviour's own
//                       baseline, fed the same values, gives it no signal;
//   5. referred IR      the trusted readings referred to each sensor's
//                       floor and put back on the response curve's floor
//                       (the per-sensor floors differ by more than the
//                       curve's whole far range, hardware sheet section 3,
//                       so raw values would read as walls to the mapper).
// The pose now starts as the dead reckoning; a localiser's estimate replaces
// it through Extrapolate (pose_extrapolator.hpp).
//
// Robot time only, never a clock: a replay reproduces every field bit for
// bit. Untrusted values are clamped, nothing throws.
#ifndef KHEP_HOST_STATE_ROBOT_STATE_HPP_
#define KHEP_HOST_STATE_ROBOT_STATE_HPP_

#include <array>
#include <cstdint>
#include <deque>

#include "khep/control/avoidance.hpp"
#include "khep/pose.hpp"
#include "khep/proto.h"
#include "khep/state/dead_reckoning.hpp"
#include "khep/state/pose_extrapolator.hpp"
#include "khep/state/sensor_health.hpp"

namespace khep::state {

using IrValues = std::array<uint16_t, kIrCount>;

// What the later stages (localiser, mapper, behaviour) know of the robot
// after one TELEMETRY.
struct RobotState {
  uint64_t t_ms = 0;        // mission time
  uint32_t dt_ms = 0;       // mission time since the previous TELEMETRY (the
                            // session's period for the first, at most 60 s)
  int32_t left_pulses = 0;  // cumulative encoder counts, as received
  int32_t right_pulses = 0;
  // Dead reckoning, odometry frame, heading at the integrator's full
  // angle32 resolution (the localiser's odometry input).
  PoseFx odom;
  // Dead reckoning in the map frame: the start pose composed with the
  // odometry (heading rounded to angle16, as the integrator reports it).
  Pose2 dead_reckoning;
  // The pose now, map frame: dead_reckoning, or a localiser's estimate
  // moved on by the odometry since its update (Tracker::Extrapolate).
  Pose2 pose;
  // The firmware's own pose (odometry frame, angle16 heading widened to
  // angle32); not valid on the stock protocol.
  PoseFx firmware_pose;
  bool firmware_pose_valid = false;
  IrValues ir_raw{};  // as received
  IrValues ir{};      // trusted: a flagged sensor reads its floor
  IrValues ir_ref{};  // trusted, referred to the floors (mapper input)
  // Trusted readings minus their floors (>= 0): what the behaviours react to.
  control::IrSignals ir_signal{};
  uint8_t ignored_mask = 0;  // bit k: sensor k flagged by the health monitor
  // The last AMBIENT frame's readings; has_ambient when one arrived since
  // the previous TELEMETRY.
  IrValues ambient{};
  bool has_ambient = false;
};

struct TrackerConfig {
  ::khep_odom_params odom{};  // the robot constants of the integrator
  Pose2 start;                // map frame pose of the odometry origin
  // The response curve's floor (its last point's raw value): referred
  // readings are signal + this.
  int32_t ir_curve_floor_raw = 0;
  IrHealthParams health;
  control::IrBaselineParams ir_baseline;
};

class Tracker {
 public:
  explicit Tracker(const TrackerConfig& config);

  // The session's TELEMETRY period (INFO): the mission time a restart is
  // assumed to have taken and the first TELEMETRY's dt_ms.
  void SetPeriod(uint32_t period_ms) { period_ms_ = period_ms; }
  // The link now carries the stock protocol: no firmware pose.
  void OnStockSession() { state_.firmware_pose_valid = false; }
  void OnAmbient(const ::khep_ambient& a);
  // One TELEMETRY (stock: from the stock protocol, whose frames carry no
  // pose). wall_expected_mask: bit k, the known map at a confident
  // estimate has a wall close in front of sensor k (0 without one).
  const RobotState& OnTelemetry(const ::khep_telemetry& t, bool stock, uint8_t wall_expected_mask);
  // A localiser's estimate (map frame, as of its last update) after this
  // TELEMETRY: the pose now becomes it moved on by the odometry since that
  // update (estimate_updated: the update was this TELEMETRY). Returns it.
  const Pose2& Extrapolate(const PoseFx& estimate, bool estimate_updated);
  // The estimator was replaced: its next estimate is anchored afresh.
  void ResetExtrapolation() { extrapolator_.Reset(); }

  const RobotState& state() const { return state_; }
  uint32_t period_ms() const { return period_ms_; }
  uint64_t telemetry() const { return telemetry_; }
  uint64_t ambient_frames() const { return ambient_frames_; }
  uint64_t restarts() const { return restarts_; }
  // TELEMETRY per second over the last second of mission time.
  double telemetry_rate_hz() const;
  const DeadReckoning& dead_reckoning() const { return dr_; }
  const IrHealthMonitor& ir_health() const { return health_; }
  const control::IrBaseline& ir_baseline() const { return ir_baseline_; }

 private:
  void AdvanceTime(uint32_t robot_t_ms);
  void RefineIr(uint8_t wall_expected_mask);

  TrackerConfig config_;
  DeadReckoning dr_;
  IrHealthMonitor health_;
  control::IrBaseline ir_baseline_;
  PoseExtrapolator extrapolator_;
  RobotState state_;

  uint32_t period_ms_ = 20;
  bool have_time_ = false;
  uint32_t last_robot_t_ms_ = 0;
  int64_t offset_ms_ = 0;        // mission time = robot time + offset
  std::deque<uint64_t> recent_;  // mission times of the last second
  bool ambient_pending_ = false;
  uint64_t telemetry_ = 0;
  uint64_t ambient_frames_ = 0;
  uint64_t restarts_ = 0;
};

// The map-frame pose of an odometry-frame pose whose origin is start.
Pose2 MapFromOdometry(const Pose2& start, const PoseFx& odom);

}  // namespace khep::state

#endif  // KHEP_HOST_STATE_ROBOT_STATE_HPP_
