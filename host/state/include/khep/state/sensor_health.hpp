// IR sensor health: which of the eight proximity sensors khepd still
// believes. A Khepera II sensor can die (reads its floor or 0 for ever) or
// stick (reads one value, typically 1023, whatever is in front of it);
// khep-sim does both (--dead-sensor, --stuck-sensor). A stuck front sensor
// is a wall that moves with the robot: avoidance stops forward motion,
// unstuck backs off for ever, the mission never reaches food.
//
// What a healthy sensor cannot do (hardware sheet section 3: each reading
// carries about 10 % multiplicative noise on the reflected part plus a few
// counts of floor noise, every sensor with its own gain and floor) is read
// the same value, to within a count or two, for a long time while the robot
// moves. So the monitor follows, per sensor, the current "frozen run": the
// samples since the reading last left the run's first value by more than
// frozen_tolerance_raw, and how much the robot moved during it (odometry:
// turn and drive, summed as absolute increments). A run proves a fault once
// the robot has turned turn_mdeg or driven drive_um in it:
//  - STUCK when the frozen value is at or above stuck_min_raw (far above any
//    sensor's floor). Turning is the strong evidence: the body is round, so
//    rotation in place is never blocked by a wall, and a sensor that keeps
//    a wall within a centimetre while the robot turns a full circle is not
//    seeing a wall. Driving counts too but needs a longer run: the encoders
//    count wheel rotation, so a robot pushing a wall "drives" on the spot
//    (the mission's unstuck backs off long before a metre of that), and a
//    robot sliding along a wall keeps its side sensor on it; so a run
//    proved by driving alone needs the neighbours to disagree (no wall in
//    their view, see DEAD, on at least half of its samples).
//  - DEAD when the frozen value is below stuck_min_raw and, during the run,
//    walls were there to see: a trusted neighbour (ring order 0..7) read at
//    least neighbour_signal_raw above its own floor (and its reading changed
//    within live_samples: a stuck neighbour is no witness), or the map at a
//    confident estimate put a wall close in front of the sensor, on at least
//    wall_samples samples. A healthy sensor with a floor near 0 reads
//    exactly 0 in open space too, but not next to a wall its neighbours see.
// A flagged sensor is trusted again when it varies plausibly: at least
// recover_changes sample-to-sample changes larger than the tolerance, none
// more than recover_window_ms after the previous one.
//
// Robot (mission) time and odometry only, integers only: a replay of a
// .klog takes the same decisions.
#ifndef KHEP_HOST_STATE_SENSOR_HEALTH_HPP_
#define KHEP_HOST_STATE_SENSOR_HEALTH_HPP_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "khep/pose.hpp"

namespace khep::state {

struct IrHealthParams {
  int32_t frozen_tolerance_raw = 2;    // |raw - run value| <= this: unchanged
  int32_t stuck_min_raw = 250;         // frozen at or above: stuck, below: dead
  uint32_t turn_mdeg = 360000;         // a frozen run proves a fault after this turn
  int64_t drive_um = 1000000;          // ... or this much driving
  int32_t neighbour_signal_raw = 120;  // a neighbour this far above its floor sees a wall
  uint32_t wall_samples = 50;          // dead: samples with a wall in view during the run
  uint32_t live_samples = 25;          // a neighbour unchanged this long is no evidence
  int32_t recover_changes = 8;         // changes that make a flagged sensor trusted again
  uint32_t recover_window_ms = 1000;   // ... each within this of the previous one
};

enum class IrFault : uint8_t { kNone, kStuck, kDead };
const char* IrFaultName(IrFault f);  // "ok", "stuck", "dead"

// A change of one sensor's state: flagged (fault != kNone) or trusted again.
struct IrHealthEvent {
  uint64_t t_ms = 0;  // mission time
  int sensor = 0;
  IrFault fault = IrFault::kNone;
  int32_t value_raw = 0;   // the frozen value (flag) or the reading (recovery)
  uint32_t turn_mdeg = 0;  // the frozen run's turning and driving (flag)
  int64_t drive_um = 0;
};
// "t 12.340 s: IR sensor 2 stuck at 1023 (unchanged over 360 deg turned,
// 12 mm driven): ignored" / "... IR sensor 2 varies again (reads 85): trusted".
std::string IrHealthEventText(const IrHealthEvent& e);

class IrHealthMonitor {
 public:
  explicit IrHealthMonitor(const IrHealthParams& params = {});

  // One TELEMETRY: mission time, the odometry pose (any fixed frame: only
  // increments are used; heading as a binary angle, 2^32 = one turn), the
  // raw readings, the same readings referred to the robot's IR floors
  // (signal_raw: raw minus floor, >= 0; khep::state keeps the one floor
  // estimate, control::IrBaseline fed the raw readings), and
  // wall_expected_mask (bit k: the map at a confident estimate has a wall
  // close in front of sensor k; 0 without a map).
  void Update(uint64_t t_ms, int32_t x_um, int32_t y_um, uint32_t heading_a32, const uint16_t* raw,
              const int* signal_raw, uint8_t wall_expected_mask);

  // Bit k set while sensor k is flagged.
  uint8_t ignored_mask() const { return mask_; }
  IrFault fault(int k) const { return s_[k].fault; }
  // Every change so far, in order.
  const std::vector<IrHealthEvent>& events() const { return events_; }
  // Per sensor: times flagged stuck / dead, times trusted again, mission
  // time spent flagged (up to the last Update).
  uint32_t stuck_flags(int k) const { return s_[k].stuck_flags; }
  uint32_t dead_flags(int k) const { return s_[k].dead_flags; }
  uint32_t recoveries(int k) const { return s_[k].recoveries; }
  uint64_t flagged_ms(int k) const { return s_[k].flagged_ms; }
  const IrHealthParams& params() const { return p_; }

 private:
  struct Sensor {
    // The frozen run.
    int32_t run_value = -1;     // -1: no sample yet
    uint64_t run_turn_a32 = 0;  // sum of |heading increments|, binary angle units
    int64_t run_drive_um = 0;
    uint32_t run_wall_samples = 0;  // samples with a wall in view (neighbour or map)
    uint32_t run_samples = 0;
    // Flagged state and recovery.
    IrFault fault = IrFault::kNone;
    int32_t last_raw = -1;
    int32_t changes = 0;
    uint64_t last_change_ms = 0;
    uint32_t stuck_flags = 0, dead_flags = 0, recoveries = 0;
    uint64_t flagged_ms = 0;
  };
  IrHealthParams p_;
  std::array<Sensor, kIrCount> s_{};
  uint8_t mask_ = 0;
  bool have_pose_ = false;
  uint64_t last_t_ms_ = 0;
  int32_t last_x_um_ = 0, last_y_um_ = 0;
  uint32_t last_heading_a32_ = 0;
  uint64_t turn_a32_needed_;
  std::vector<IrHealthEvent> events_;
};

}  // namespace khep::state

#endif  // KHEP_HOST_STATE_SENSOR_HEALTH_HPP_
