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
//   3. kPickUp: a 2 s pause (robot time); the site is remembered where the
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
//      mission demands); drop off only when localisation is confident,
//      otherwise relocalise first and come back.
//   7. kDropOff: a 2 s pause; the carried food is delivered, every site is
//      available again, the round counter increments, next round (4).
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
// bouts. It ends as soon as the estimate has been confident for
// confident_ms, and the interrupted state resumes with a replan. Coverage
// is only marked while the estimate is confident.
//
// Safety layers in every driving state: reactive IR avoidance overrides the
// follower near obstacles (control/avoidance.hpp); a stall (wheels driven,
// encoders still), saturated front IR, or no progress along the leg for
// progress_ms starts kUnstuck (back off, turn, replan; control/unstuck.hpp;
// a leg that needs it max_leg_unstucks times is given up); every command
// passes the speed and acceleration limiter (control/drive.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/control/avoidance.hpp"
#include "khep/control/drive.hpp"
#include "khep/control/follower.hpp"
#include "khep/control/frontier.hpp"
#include "khep/control/route.hpp"
#include "khep/control/unstuck.hpp"
#include "khep/control/wall_follow.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/task/food.hpp"
#include "khep/task/mission_types.hpp"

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

  State state() const { return state_; }
  const Counters& counters() const { return counters_; }
  const std::vector<Point2>& path() const { return follower_.path(); }
  const FoodSites& food() const { return sites_; }
  const std::vector<DropOff>& drop_offs() const { return drop_offs_; }
  const control::CoverageGrid& coverage() const { return coverage_; }
  const std::vector<control::Frontier>& frontiers() const { return frontiers_; }
  const MissionConfig& config() const { return config_; }
  // The visiting order still ahead in this round (site ids).
  const std::vector<int>& tour() const { return tour_; }

 private:
  enum class LegKind : uint8_t { kNone, kExplore, kSite, kNest };
  struct Leg {
    LegKind kind = LegKind::kNone;
    Point2 goal;
    int site = 0;           // kSite
    double gain_m2 = 0;     // kExplore: open area at the goal when chosen
    uint32_t start_ms = 0;
    int unstucks = 0;
    double best_remaining_m = 1e9;  // progress watchdog
    uint32_t progress_ms = 0;       // robot time of the last progress
  };
  enum class RelocPhase : uint8_t { kWalls, kTurnAway };
  struct IgnoreZone {
    Point2 at;
    uint32_t until_ms;
  };

  bool Driving() const;
  void Enter(State s);
  control::Twist Decide(const Inputs& in, control::StuckReason stuck, bool* use_avoidance);
  control::Twist Follow();
  bool StartLeg(LegKind kind, Point2 goal, ReplanReason why, int site = 0);
  void UseRoute(const Leg& leg, const control::Route& route, ReplanReason why);
  bool Replan(ReplanReason why);
  void ClearLeg();
  bool NextExploreLeg(ReplanReason why);
  void StartRound(ReplanReason why);
  void StartTour(ReplanReason why);
  void NextSite(ReplanReason why);
  void StartReturn(ReplanReason why);
  void StartHoming(int site);
  control::Twist HomingTwist();
  void StartPause(State pause, int site, bool key_press);
  void FinishPickUp();
  void FinishDropOff();
  void StartUnstuck();
  control::Twist UnstuckStep();
  void StartRelocalise();
  control::Twist RelocaliseStep();
  void StartWallBout();
  void Resume(State s, ReplanReason why);
  void AbandonLeg();
  bool Ignored(Point2 p) const;
  bool NewLamp() const;  // the light seen now comes from no known site
  uint32_t Elapsed(uint32_t since_ms) const { return control::ElapsedMs(now_ms_, since_ms); }
  void MarkCoverage();
  void CountReplan(ReplanReason why);
  planning::OccupancyView View() const;

  MissionConfig config_;
  mapping::MapImage map_;
  control::RoutePlanner planner_;
  control::PathFollower follower_;
  control::SpeedLimiter limiter_;
  control::IrBaseline baseline_;
  control::Avoidance avoidance_;
  control::StallDetector stall_;
  control::Unstuck unstuck_;
  control::WallFollower wall_;
  control::CoverageGrid coverage_;
  AmbientTracker ambient_;
  FoodSites sites_;

  State state_ = State::kIdle;
  // Where interruptions return to: the task state after homing and pick-up
  // (explore_first, explore, go_to_food, return_to_nest), and the state an
  // unstuck manoeuvre or a relocalisation interrupted (they can nest).
  State task_state_ = State::kExploreFirst;
  State unstuck_resume_ = State::kExploreFirst;
  State reloc_resume_ = State::kExploreFirst;
  uint32_t state_ms_ = 0;        // robot time the state was entered
  bool started_ = false;
  uint32_t now_ms_ = 0;
  Inputs in_;                    // the current step's inputs
  Pose2 pose_;
  Counters counters_;
  Outputs out_;                  // being filled by the current step
  uint32_t path_version_ = 0;
  bool map_changed_ = false;

  Leg leg_;
  std::vector<int> tour_;
  std::vector<control::Frontier> frontiers_;
  std::vector<Point2> blacklist_;
  std::vector<IgnoreZone> ignore_;
  std::vector<DropOff> drop_offs_;
  bool round_started_ = false;   // the first food has been found
  bool in_round_start_ = false;  // StartRound() is on the call stack
  int round_legs_ = 0;
  uint32_t round_explore_start_ms_ = 0;
  uint32_t last_off_path_ms_ = 0;
  bool recently_avoiding_ = false;

  // Confidence tracking (robot time of the last change).
  bool confident_ = false;
  bool dropoff_sure_ = false;  // position tight enough to drop off (dropoff_sd_xy_m)
  bool was_confident_ = false;   // the flag was seen at least once...
  uint32_t last_confident_ms_ = 0;  // ...last at this robot time
  bool jumped_ = false;          // the estimate jumped (jump_m)...
  uint32_t last_jump_ms_ = 0;    // ...last at this robot time
  bool have_last_ = false;       // last_pose_ and the encoders below are set
  Pose2 last_pose_;
  int32_t last_left_ = 0, last_right_ = 0;
  bool tight_ = false;           // the estimate's covariance is tight now
  uint32_t confidence_since_ms_ = 0;

  // Homing.
  int homing_site_ = 0;          // 0: a new lamp
  uint16_t best_light_ = 1023;
  Point2 best_light_at_;
  uint32_t light_seen_ms_ = 0;
  int rising_ = 0;               // consecutive samples clearly darker than the best
  Point2 homing_goal_;           // the lamp estimate the homing route leads to
  uint32_t homing_plan_ms_ = 0;

  // Pauses.
  int pause_site_ = 0;
  bool pause_key_ = false;
  Point2 pause_at_;
  Pose2 pause_pose_;
  uint32_t retry_ms_ = 0;        // no new attempt at planning before this

  // Relocalisation.
  RelocPhase reloc_phase_ = RelocPhase::kWalls;
  int32_t turn_left0_ = 0, turn_right0_ = 0;  // encoders at the turn's start
  int turn_sign_ = 1;
  uint32_t phase_start_ms_ = 0;
  Leg saved_leg_;                // the leg relocalisation interrupted
  int reloc_attempts_ = 0;
  bool wall_seen_ = false;       // a front or side sensor saw a wall lately
  uint32_t wall_seen_ms_ = 0;

  Point2 last_cover_at_;
  bool covered_once_ = false;
};

}  // namespace khep::task
