// Host dead reckoning: the firmware's own integrator (khep/odom.h, the
// same C code and fixed-point arithmetic) run on the encoder counts of each
// TELEMETRY, so the host pose can be compared with the firmware's pose and
// survives a robot reset (the firmware's pose does not).
#ifndef KHEP_HOST_STATE_DEAD_RECKONING_HPP_
#define KHEP_HOST_STATE_DEAD_RECKONING_HPP_

#include <cstdint>

#include "khep/odom.h"
#include "khep/pose.hpp"

namespace khep::state {

class DeadReckoning {
 public:
  explicit DeadReckoning(const ::khep_odom_params& params);

  // Folds cumulative counters into the pose. The first call after
  // construction or Rebase() only takes them as the reference. Returns
  // false when khep_odom_update refused the step as a jump (more than
  // KHEP_ODOM_MAX_STEP_PULSES: a counter reset or garbage); the counters
  // then become the new reference and the pose stays.
  bool Update(int32_t left_pulses, int32_t right_pulses);

  // The counters restart (robot reset): the next Update takes new
  // reference counters and the pose is kept (rounded to um and angle16).
  void Rebase() { seeded_ = false; }

  // The pose in the odometry frame (origin at the start), as the
  // integrator reports it: micrometres and the heading rounded to angle16
  // (the wire's unit), widened to angle32 (the low 16 bits are 0).
  PoseFx pose() const;
  // The heading as a 32-bit binary angle (2^32 = one turn): the top bits of
  // the integrator's 56-bit heading, for the localiser's odometry input.
  uint32_t heading_a32() const { return static_cast<uint32_t>(odom_.heading_q56 >> 24); }
  uint64_t jumps() const { return jumps_; }

 private:
  ::khep_odom_params params_;
  ::khep_odom odom_;
  bool seeded_ = false;
  bool ever_seeded_ = false;
  uint64_t jumps_ = 0;
};

}  // namespace khep::state

#endif  // KHEP_HOST_STATE_DEAD_RECKONING_HPP_
