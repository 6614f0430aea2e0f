// How far the mission trusts the pose estimate, from one step to the next.
//
// Fed every step with localisation's estimate and the encoders, it keeps:
//   - the confident flag and the robot time it last changed;
//   - tight(): the estimate's position spread sqrt(var x + var y) is at most
//     tight_sd_xy_m (an all-zero covariance counts as unknown, so not tight);
//   - wall_seen(): a front or side sensor saw a wall within the last
//     wall_seen_hold_ms (fed by NoteWall);
//   - dropoff_sure(): the estimate is good enough to drop off on. That needs
//     no jump (the estimate moving jump_m farther than the wheels did in one
//     step) within dropoff_settled_ms; the estimate sure to be in the nest
//     (InNest: its distance from the centre plus dropoff_k_sd sd within
//     nest.radius_m), and either the confident flag or, with a covariance
//     given, the flag seen within the last dropoff_recent_ms (MissionConfig
//     says why each clause is there). Without a covariance (all zero) the
//     flag decides with the distance from the centre alone.
// Lost() and Regained() are the relocalisation's start and end conditions.
//
// Deterministic, robot time only; the thresholds come from the
// MissionConfig passed to each call.
#pragma once

#include <cstdint>

#include "khep/task/mission_types.hpp"

namespace khep::task {

class EstimateTrust {
 public:
  // The first sample: the flag as it is now, counted from now_ms.
  void Start(bool confident, uint32_t now_ms);
  // One step's estimate and cumulative encoder counts at now_ms.
  void Update(const MissionConfig& config, const PoseEstimate& estimate, int32_t left_pulses,
              int32_t right_pulses, uint32_t now_ms);
  // Whether the IR sees a wall at this step (WallFollower::SeesWall).
  void NoteWall(const MissionConfig& config, bool sees_wall, uint32_t now_ms);

  // Not confident for longer than the patience of the moment:
  // low_confidence_tight_ms while tight, else low_confidence_wall_ms while a
  // wall is seen, else low_confidence_ms.
  bool Lost(const MissionConfig& config, uint32_t now_ms) const;
  // Confident for at least confident_ms.
  bool Regained(const MissionConfig& config, uint32_t now_ms) const;

  bool confident() const { return confident_; }
  uint32_t confidence_since_ms() const { return confidence_since_ms_; }
  bool tight() const { return tight_; }
  bool wall_seen() const { return wall_seen_; }
  bool dropoff_sure() const { return dropoff_sure_; }
  // Everything dropoff_sure() needs holds but the settling after a jump:
  // standing still a little longer will do.
  bool dropoff_settling() const { return dropoff_settling_; }

  // The position at `pose`, with var_xy = var x + var y (m^2), is sure to
  // be within the nest: distance from nest.centre + dropoff_k_sd *
  // sqrt(var_xy / 2) <= nest.radius_m.
  static bool InNest(const MissionConfig& config, const Pose2& pose, double var_xy);

 private:
  bool confident_ = false;
  uint32_t confidence_since_ms_ = 0;  // robot time the flag last changed
  bool tight_ = false;
  bool dropoff_sure_ = false;
  bool dropoff_settling_ = false;
  bool was_confident_ = false;      // the flag was seen at least once...
  uint32_t last_confident_ms_ = 0;  // ...last at this robot time
  bool jumped_ = false;             // the estimate jumped at least once...
  uint32_t last_jump_ms_ = 0;       // ...last at this robot time
  bool have_last_ = false;          // the previous step's pose and encoders are set
  Pose2 last_pose_;
  int32_t last_left_pulses_ = 0;
  int32_t last_right_pulses_ = 0;
  bool wall_seen_ = false;
  uint32_t wall_seen_ms_ = 0;  // robot time a wall was last seen
};

}  // namespace khep::task
