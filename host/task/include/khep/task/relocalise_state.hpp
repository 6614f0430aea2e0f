// The relocalise state, entered when EstimateTrust::Lost(): the lost robot
// does not use its pose estimate at all (a place chosen on the map from a
// wrong pose leads anywhere). It finds a wall with the IR and follows it
// (control/wall_follow.hpp): straight on until a front or side sensor sees
// something, then along it at about 2 cm, turning at corners, for up to
// wall_follow.follow_max_m or relocalise_bout_ms; then it turns away from
// that wall (relocalise_turn_rad at relocalise_turn_rad_s) and seeks
// another, up to relocalise_attempts bouts. It ends as soon as the estimate
// has been confident for confident_ms (EstimateTrust::Regained()), and the
// interrupted state resumes with its leg.
//
// That recipe is for one hypothesis. When the particle cloud holds several
// modes (Inputs::hypotheses, at least split.min_share_q16 each) and the
// ray table is known (SetSplitModel), a bout first evaluates the candidate
// motions (localisation::ChooseSplitMotion: turn on the spot by a multiple
// of 360 / split.headings deg, then straight on until a front or side
// sensor sees a wall) and drives the one whose predicted IR readings differ
// most between the modes, safe for the heavier ones and short: the turn
// (measured by the encoders, at relocalise_turn_rad_s), then the wall
// follower's seek. When the seek meets a wall, the recipe's bout follows
// it (the readings along it are what tests the modes) and evaluates again
// after relocalise_split_follow_m of wall; a seek that has driven
// split.max_drive_um (or for relocalise_bout_ms) without a wall evaluates
// at once. Another split motion may follow; with one mode left, or none
// that splits, the recipe goes on. The mode count changing under a
// motion, and staying changed for relocalise_replan_ms, also evaluates
// again. An
// evaluation that finds no safe motion splitting the modes (a rectangle
// turned by 180 deg looks the same) is counted (relocalise_unsplittable)
// and leaves the robot to the recipe: the filter keeps the mode it
// prefers. At most relocalise_split_max split motions per relocalisation.
#pragma once

#include <cstdint>
#include <vector>

#include "khep/control/wall_follow.hpp"
#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/hypotheses.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/task/estimate_trust.hpp"
#include "khep/task/mission_context.hpp"

namespace khep::task {

class RelocaliseState {
 public:
  struct Step {
    control::Twist twist;
    bool done = false;  // over (regained or given up): resume resume_state()
  };

  explicit RelocaliseState(const MissionConfig& config);

  // The localiser's ray table (not owned; must outlive the state, or be
  // reset before it goes) and its IR sensors' mounting poses: without them
  // (the default) every bout is the wall recipe.
  void SetSplitModel(const localisation::BeamMap* map,
                     const std::vector<localisation::IrSensorPose>& sensors) {
    beam_map_ = map;
    sensors_ = sensors;
  }

  // Relocalisation interrupts `resume` on the current leg, which is kept
  // for later and cleared now.
  void Start(MissionContext& ctx, State resume);
  // One bout: follow the wall the IR sees now, or seek one straight ahead.
  void StartBout(MissionContext& ctx);
  // One step. When done, the interrupted leg is current again.
  Step Update(MissionContext& ctx, const EstimateTrust& trust);

  State resume_state() const { return resume_; }
  // What it does now and chose last (Outputs::relocalise).
  const RelocaliseStatus& status() const { return status_; }

 private:
  enum class Phase : uint8_t { kWalls, kTurnAway, kSplitTurn, kSplitDrive };

  // Evaluates the candidate motions for the modes of this step; true when a
  // split motion was chosen and started.
  bool TryPlan(MissionContext& ctx);
  // Starts a turn in place by turn_rad (sign: counter-clockwise).
  void StartTurn(MissionContext& ctx, double turn_rad, Phase phase);
  // Turned far enough, or the turn's time is up.
  bool TurnDone(const MissionContext& ctx) const;
  int ModesNow(const MissionContext& ctx) const;
  void SetPhase(Phase p);

  control::WallFollower wall_;
  Phase phase_ = Phase::kWalls;
  uint32_t phase_start_ms_ = 0;
  int32_t turn_left0_ = 0;  // encoders at the turn's start
  int32_t turn_right0_ = 0;
  int turn_sign_ = 1;              // +1 counter-clockwise
  double turn_rad_ = 0;            // the turn's size
  int attempts_ = 0;               // bouts that ended still lost
  int splits_ = 0;                 // split motions in this relocalisation
  bool follow_then_plan_ = false;  // a split drive met its wall: evaluate after following it
  int eval_modes_ = 0;             // mode count at the last evaluation (or bout start)...
  bool differs_ = false;           // ...and the count now has differed from it...
  uint32_t differs_ms_ = 0;        // ...since this robot time
  const localisation::BeamMap* beam_map_ = nullptr;
  std::vector<localisation::IrSensorPose> sensors_;
  RelocaliseStatus status_;
  State resume_ = State::kExploreFirst;
  Leg saved_leg_;  // the leg relocalisation interrupted
};

}  // namespace khep::task
