// The pose now from a pose estimate that is older: the localiser updates its
// estimate only after enough motion (and not at all while a scan is gated),
// but every decision wants the pose of this TELEMETRY. The extrapolator
// keeps the odometry at the estimate's last update (the anchor) and moves
// the estimate on by the odometry since then, expressed in the robot frame
// of the anchor, so an odometry frame that has drifted from the map frame
// does not matter: only the increment is used.
//
// Doubles (the result feeds decisions and outputs, never the filter); the
// same inputs give the same bits on every run, so a replay reproduces it.
#ifndef KHEP_HOST_STATE_POSE_EXTRAPOLATOR_HPP_
#define KHEP_HOST_STATE_POSE_EXTRAPOLATOR_HPP_

#include "khep/pose.hpp"

namespace khep::state {

class PoseExtrapolator {
 public:
  // One TELEMETRY's odometry (any fixed frame; heading angle32). The anchor
  // becomes this odometry when estimate_updated (the estimate is as of
  // now) or when there is no anchor yet (first call, or after Reset).
  void Update(const PoseFx& odom, bool estimate_updated);
  // Drops the anchor: the next Update sets it whatever estimate_updated
  // says (a new estimator whose estimate is as of that call).
  void Reset() { anchored_ = false; }
  bool anchored() const { return anchored_; }
  const PoseFx& anchor() const { return anchor_; }

  // estimate (map frame, as of the anchor) composed with the odometry from
  // the anchor to odom; theta wrapped into (-pi, pi]. Without an anchor the
  // increment is taken from a zero pose (call Update first).
  Pose2 PoseNow(const PoseFx& estimate, const PoseFx& odom) const;

 private:
  PoseFx anchor_;
  bool anchored_ = false;
};

}  // namespace khep::state

#endif  // KHEP_HOST_STATE_POSE_EXTRAPOLATOR_HPP_
