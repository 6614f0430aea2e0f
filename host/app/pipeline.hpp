// The pipeline: decoded link events in, commands out. `khepd run` feeds it
// from a SerialLink and sends what it returns; `khepd replay` feeds it the
// same events from a ReplayLink and drops what it returns. It never looks
// at a clock: robot time (TELEMETRY t_ms, made continuous across robot
// resets as "mission time") drives every decision, so a replay reproduces
// a run's outputs bit for bit (DESIGN.md 3).
//
// Stages per TELEMETRY, in order:
//   1. mission time     t_ms plus an offset that keeps time increasing when
//                       the robot restarts (its clock and counters go to 0);
//   2. dead reckoning   host odometry from the encoder counts (khep_odom,
//                       the firmware's integrator), beside the firmware pose;
//   3. localisation     (later issue: AMCL on the known map; slot here)
//   4. mapping          (later issue: occupancy grid update; slot here)
//   5. behaviour        for now a reactive IR wander or idle; the task
//                       state machine and planner of later issues replace it
//   6. command          SET_SPEED on change or every command_period_ms.
// Nothing here throws; untrusted values are clamped.
#ifndef KHEP_HOST_APP_PIPELINE_HPP_
#define KHEP_HOST_APP_PIPELINE_HPP_

#include <cstdint>
#include <deque>
#include <ostream>
#include <string>
#include <vector>

#include "dead_reckoning.hpp"
#include "khepd_config.hpp"
#include "link.hpp"

namespace khep::app {

class Pipeline {
 public:
  explicit Pipeline(const Config& config);

  // Pose tracks in TUM format, one line per TELEMETRY (mission time):
  // host dead reckoning and, for the binary protocol, the firmware pose.
  // Either may be null. The streams must outlive the pipeline.
  void set_trajectory_outputs(std::ostream* host, std::ostream* firmware) {
    host_tum_ = host;
    firmware_tum_ = firmware;
  }

  // Feeds one event, in link order; appends the commands to send to *out.
  void OnEvent(const link::LinkEvent& e, std::vector<link::Message>* out);

  uint64_t mission_t_ms() const { return mission_t_ms_; }
  uint64_t telemetry() const { return telemetry_; }
  bool session_up() const { return session_up_; }
  link::Protocol protocol() const { return protocol_; }
  PoseUm host_pose() const { return dr_.pose(); }
  PoseUm firmware_pose() const { return fw_pose_; }
  bool firmware_pose_valid() const { return fw_pose_valid_; }
  // TELEMETRY per second over the last second of mission time.
  double telemetry_rate_hz() const;
  uint64_t commands() const { return commands_; }

  // Deterministic "key: value" lines: counts, final poses, a digest of
  // every command produced (equal for a run and its replays).
  std::string Summary() const;

 private:
  void OnTelemetry(const ::khep_telemetry& t, bool stock,
                   std::vector<link::Message>* out);
  void Decide(const ::khep_telemetry& t, std::vector<link::Message>* out);
  void Digest(const link::Message& m);

  Config config_;
  DeadReckoning dr_;
  std::ostream* host_tum_ = nullptr;
  std::ostream* firmware_tum_ = nullptr;

  bool session_up_ = false;
  link::Protocol protocol_ = link::Protocol::kBinary;
  uint32_t period_ms_ = 20;      // TELEMETRY period (INFO), for restarts
  bool have_time_ = false;
  uint32_t last_robot_t_ms_ = 0;
  int64_t offset_ms_ = 0;        // mission time = robot time + offset
  uint64_t mission_t_ms_ = 0;
  std::deque<uint64_t> recent_;  // mission times of the last second

  PoseUm fw_pose_;
  bool fw_pose_valid_ = false;

  bool have_cmd_ = false;
  int16_t cmd_left_ = 0;
  int16_t cmd_right_ = 0;
  uint64_t cmd_t_ms_ = 0;
  int spin_ = 0;                 // wander: -1 spinning left, +1 right

  uint64_t telemetry_ = 0;
  uint64_t ambient_ = 0;
  uint64_t sessions_ = 0;
  uint64_t downs_ = 0;
  uint64_t restarts_ = 0;
  uint64_t faults_ = 0;
  uint64_t watchdog_faults_ = 0;
  uint64_t commands_ = 0;
  uint64_t digest_ = 1469598103934665603ull;  // FNV-1a offset basis
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_PIPELINE_HPP_
