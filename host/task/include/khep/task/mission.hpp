// The food-collection mission: one entry point for khepd.
//
//   khep::task::Mission mission(config, map);     // startup (may throw nothing)
//   for each TELEMETRY sample, in robot-time order:
//     Inputs in = ...;                            // t_ms, encoders, IR, ambient, pose
//     Outputs out = mission.Step(in);
//     send SET_SPEED(out.wheels.left, out.wheels.right);
//     log / print out.state_name, out.counters, out.drop_off, ...
//
// Wiring notes for khepd:
//   - call Step() once per TELEMETRY frame (50 Hz), with that frame's t_ms;
//   - estimate.pose must be current at t_ms: the localiser only updates
//     after some motion, so pass its last estimate composed with the
//     odometry since then (map_from_odom * odom_now), not the stale pose;
//   - has_ambient/ambient: the latest AMBIENT frame, once (10 Hz);
//   - key_press: true for one step per space bar press;
//   - config.nest.centre from the world file (sim) or the khepd config,
//     config.drive from the robot constants in use (mm_per_pulse, base);
//   - send out.wheels as SET_SPEED every step, even when unchanged (the
//     firmware watchdog stops the wheels after 500 ms without a frame).
//
// Step() is deterministic and does no I/O: it reads only its Inputs (robot
// time from the firmware timestamps, never the wall clock) and its own
// state, so a replayed .klog gives the same wheel commands bit for bit. It
// does not throw and does not allocate per step beyond what planning and
// the path need when a leg is (re)planned.
//
// The task (issue 8):
//   1. kExploreFirst: explore (frontiers of the food-sensing coverage on the
//      map, control/frontier.hpp) until a lamp is seen or a key is pressed.
//   2. kHoming: steer toward the light (straight at it, or along a route
//      to where it seems to be when the map puts a wall in between) until a
//      sensor reads below pickup_below (or the brightness peak has been
//      passed), then
//   3. kPickUp: a short drive onto where the light says the lamp is (the
//      "at food" reading comes about 11 cm from the lamp's centre, beyond
//      the 10 cm a pick-up needs: pick_up_state.hpp), then a 2 s pause
//      (robot time); the site is remembered where the
//      light says the lamp is (AmbientTracker::lamp_estimate, a running
//      mean over pick-ups) and marked carried. The first pick-up starts
//      round 1. Routes to a site lead to the lamp itself, and the pick-up
//      happens when the light crosses pickup_below within merge_radius_m.
//   Each round:
//   4. kExplore: explore once for new food (up to round_explore_legs
//      frontier legs, at most round_explore_ms); a lamp found here (or on
//      any leg) is homed onto and picked up at once.
//   5. kGoToFood: visit every known uncollected site in the order that
//      minimises the round's path length: an exact Held-Karp tour
//      (planning/tour.hpp) over A* route costs, open from the robot's
//      position and ending at the nest (round_order.hpp). The order is
//      rebuilt from wherever the robot is after every pick-up.
//      On arrival the lamp must be seen, else the site counts a miss and is
//      forgotten after max_misses.
//   6. kReturnToNest: route to the nest centre, final approach within the
//      follower's goal tolerance (1 cm by default, well inside the 10 cm the
//      mission demands); drop off only when the estimate is sure to be in
//      the nest (EstimateTrust::dropoff_sure: distance from the centre plus
//      3 sd within the nest's radius), otherwise relocalise first and come
//      back (a retry; "Returns" below).
//   7. kDropOff: a 2 s pause; the carried food is delivered, every site is
//      available again, the round counter increments, next round (4).
//
// Returns (Counters::returns_*): a return starts when the mission sets off
// for the nest with food on board (kReturnToNest entered, or food picked up
// on the way there). It stays the same return through every interruption
// (homing on a lamp seen on the way, a pick-up, unstuck, relocalisation
// when lost on the way) and ends
//   - completed, when its drop-off pause is over;
//   - abandoned, when the drop-off has been refused return_max_retries + 1
//     times; the food stays on board and the next round starts (the next
//     trip home is a new return).
// A retry is one refused drop-off (the estimate not sure to be in the
// nest, EstimateTrust::dropoff_sure) after which the return goes on: with a
// confident estimate back to the best-seen wall near the nest
// (DropOffState::LaunchPoint) and across again by the shortest crossing,
// else relocalise and come back. An estimate that only has to settle after
// a jump is waited for on the spot (up to 2 x dropoff_settled_ms), which is
// no retry. returns_retried counts the returns with
// at least one retry, return_retries every retry. So returns_started =
// returns_completed + returns_abandoned + (1 if one is still on), and
// every drop-off ends exactly one return.
//
// Replanning: a new route is computed when food is collected (the tour is
// rebuilt from the robot's position), after a drop-off, when the robot is
// more than off_path_m (50 mm) from its path (not while avoidance has just
// pushed it), after an unstuck manoeuvre, and after relocalisation.
//
// Relocalisation (kRelocalise), when the pose estimate has not been
// confident for low_confidence_ms in a driving state (low_confidence_tight_ms
// while its covariance stays tight, low_confidence_wall_ms while the IR sees
// a wall: the filter is getting evidence there and usually settles by
// itself): the lost robot does not use its pose estimate at all (a place
// chosen on the map from a wrong pose leads anywhere). It finds a wall with
// the IR and follows it (control/wall_follow.hpp): straight on until a
// front or side sensor sees something, then along it at about 2 cm, turning
// at corners, for up to wall_follow.follow_max_m; then it turns away
// (relocalise_turn_rad) and seeks another wall, up to relocalise_attempts
// bouts. When the particle cloud holds several modes (Inputs::hypotheses)
// it first drives the motion that splits them: a turn, then straight on to
// the first wall, chosen on the localiser's ray table (SetSplitModel;
// relocalise_state.hpp). It ends as soon as the estimate has been confident
// for confident_ms, and the interrupted state resumes with a replan.
// Coverage is only marked while the estimate is confident.
//
// Safety layers in every driving state: reactive IR avoidance overrides the
// follower near obstacles (control/avoidance.hpp); a stall (wheels driven,
// encoders still), saturated front IR, or no progress along the leg for
// progress_ms starts kUnstuck (back off, turn, replan; control/unstuck.hpp;
// a leg that needs it max_leg_unstucks times is given up); every command
// passes the speed and acceleration limiter (control/drive.hpp).
//
// The code: Mission is the state machine. Each step it updates the shared
// context (MissionContext: configuration, map, planner, follower, food
// sites, the current leg, this step's inputs and outputs) and the estimate's
// trust (EstimateTrust), applies the checks common to every driving state
// (stuck, lost, light near), then calls the unit of the current state, which
// keeps that state's own fields and says what should happen next; the
// transitions between states are here. The units: ExploreState
// (explore_first, explore), HomingState, PickUpState, GoToFoodState,
// DropOffState (arrival at the nest and the drop-off pause), RelocaliseState
// and UnstuckState, each in its own header.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/control/avoidance.hpp"
#include "khep/control/unstuck.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/task/drop_off_state.hpp"
#include "khep/task/estimate_trust.hpp"
#include "khep/task/explore_state.hpp"
#include "khep/task/food.hpp"
#include "khep/task/go_to_food_state.hpp"
#include "khep/task/homing_state.hpp"
#include "khep/task/mission_context.hpp"
#include "khep/task/mission_types.hpp"
#include "khep/task/pick_up_state.hpp"
#include "khep/task/relocalise_state.hpp"
#include "khep/task/unstuck_state.hpp"

namespace khep::task {

class Mission {
 public:
  // map: the arena (ROS map_server values: 0 free, 100 occupied, 255
  // unknown). The mission keeps its own copy. An empty map gives kIdle.
  Mission(const MissionConfig& config, const mapping::MapImage& map);

  // One TELEMETRY sample -> the wheel command and what happened.
  Outputs Step(const Inputs& in);

  // A new occupancy map (e.g. from SLAM): rebuilds the costmap, keeps the
  // coverage (by cell centre) and replans the current leg at the next Step.
  void SetMap(const mapping::MapImage& map);
  // Where the robot sees (localisation's layer, map frame): routes then
  // keep the pose spread within the leg's budget when
  // config.route.coastal is on (control::RoutePlanner).
  void SetSightLayer(const planning::SightLayer& layer) { ctx_.planner.SetSightLayer(layer); }
  const control::RoutePlanner& planner() const { return ctx_.planner; }
  // The localiser's ray table and IR mounting poses, for relocalisation's
  // choice of a motion that splits the cloud's modes (relocalise_state.hpp);
  // map is not owned and must outlive the mission. Without it relocalising
  // follows walls only.
  void SetSplitModel(const localisation::BeamMap* map,
                     const std::vector<localisation::IrSensorPose>& sensors) {
    relocalise_.SetSplitModel(map, sensors);
  }

  State state() const { return state_; }
  const Counters& counters() const { return ctx_.counters; }
  const std::vector<Point2>& path() const { return ctx_.follower.path(); }
  const control::PathFollower& follower() const { return ctx_.follower; }
  const FoodSites& food() const { return ctx_.sites; }
  const std::vector<DropOff>& drop_offs() const { return drop_off_.drop_offs(); }
  const control::CoverageGrid& coverage() const { return ctx_.coverage; }
  const std::vector<control::Frontier>& frontiers() const { return explore_.frontiers(); }
  const MissionConfig& config() const { return ctx_.config; }
  // The visiting order still ahead in this round (site ids).
  const std::vector<int>& tour() const { return go_to_food_.tour(); }

 private:
  bool Driving() const;  // explore_first, homing, explore, go_to_food, return_to_nest
  void Enter(State s);
  // This step's motion: the states that do not drive, the checks of every
  // driving state, then the driving state's own decision (DecideDriving).
  control::Twist Decide(control::StuckReason stuck, bool* use_avoidance);
  control::Twist DecideDriving();
  // The current leg's path, with the off-path replan and the progress watchdog.
  control::Twist Follow();
  // The transitions: each ends a leg or enters a state and starts its unit.
  bool Replan(ReplanReason why);
  void AbandonLeg();
  bool NextExploreLeg(ReplanReason why);
  void StartRound(ReplanReason why);
  void StartTour(ReplanReason why);
  void NextSite(ReplanReason why);
  void StartReturn(ReplanReason why);
  // The drop-off was refused on arrival: counts a retry and returns true
  // (relocalise and come back), or abandons the return after
  // return_max_retries and starts the next round (false).
  bool RetryReturn();
  // The retry itself: to the wall the nest is crossed to from, or relocalise.
  void Retry();
  void StartHoming(int site);
  control::Twist Homing();
  void StartPickUp(int site, bool key_press);
  void FinishPickUp();
  void StartDropOff();
  void StartUnstuck();
  void StartRelocalise();
  void Resume(State s, ReplanReason why);
  bool Ignored(Point2 p) const;
  bool NewLamp() const;  // the light seen now comes from no known site

  MissionContext ctx_;
  control::Avoidance avoidance_;
  control::StallDetector stall_;
  EstimateTrust trust_;

  // The state units.
  ExploreState explore_;
  HomingState homing_;
  PickUpState pick_up_;
  GoToFoodState go_to_food_;
  DropOffState drop_off_;
  RelocaliseState relocalise_;
  UnstuckState unstuck_;

  State state_ = State::kIdle;
  // Where homing and pick-up return to: the task state they interrupted
  // (explore_first, explore, go_to_food, return_to_nest). Unstuck and
  // relocalisation keep their own (they can nest).
  State task_state_ = State::kExploreFirst;
  uint32_t state_ms_ = 0;           // robot time the state was entered
  bool started_ = false;            // the first step has been taken
  bool map_changed_ = false;        // SetMap() since the last driving step
  bool round_started_ = false;      // the first food has been found
  bool in_round_start_ = false;     // StartRound() is on the call stack
  uint32_t last_off_path_ms_ = 0;   // robot time of the last off-path replan
  bool recently_avoiding_ = false;  // avoidance acted within its hold time
  bool return_on_ = false;          // a return is under way ("Returns")...
  int return_retries_ = 0;          // ...and has retried this often
  bool to_launch_ = false;          // the return's leg leads to its launch point
  bool waiting_ = false;            // standing on the nest for the estimate to settle...
  uint32_t wait_ms_ = 0;            // ...since this robot time
};

}  // namespace khep::task
