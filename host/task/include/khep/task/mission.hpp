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
#include "khep/task/food.hpp"
#include "khep/control/frontier.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/control/route.hpp"
#include "khep/control/unstuck.hpp"
#include "khep/control/wall_follow.hpp"

namespace khep::task {

using control::WheelCommand;

// The pose estimate of localisation (AMCL or SLAM) at the sample's time.
struct PoseEstimate {
  Pose2 pose;                         // map frame
  std::array<double, 9> covariance{};  // row-major 3x3 over (x_m, y_m, theta_rad); informative only
  bool confident = false;             // localisation's own confidence flag
};

// One step's input: a TELEMETRY sample (decoded) plus what arrived with it.
struct Inputs {
  uint32_t t_ms = 0;          // firmware time of the sample (wraps after 49 days)
  int32_t left_pulses = 0;    // cumulative encoder counts (may wrap)
  int32_t right_pulses = 0;
  control::IrReadings ir{};   // raw proximity 0..1023, index order of the hardware sheet
  bool has_ambient = false;   // an AMBIENT frame arrived since the previous step
  AmbientReadings ambient{};  // its values (smaller = more light)
  PoseEstimate estimate;
  bool key_press = false;     // the operator pressed space: "food here"
};

enum class State : uint8_t {
  kIdle,          // no usable map: wheels stopped
  kExploreFirst,  // explore until the first lamp
  kHoming,        // steer onto a lamp that has been seen
  kPickUp,        // pick-up pause
  kExplore,       // this round's exploration for new food
  kGoToFood,      // visiting the known food, tour order
  kReturnToNest,  // going home
  kDropOff,       // drop-off pause at the nest
  kRelocalise,    // pose estimate not confident: find a wall (IR) and follow it
  kUnstuck,       // back off and turn, then replan
};
// snake_case names: "explore_first", "homing", "pick_up", ...
const char* ToString(State s);

enum class ReplanReason : uint8_t {
  kNewLeg,         // a new goal (frontier, next site, nest, wall point)
  kFoodCollected,  // the tour is rebuilt after a pick-up
  kDropOff,        // a new round after a drop-off
  kOffPath,        // more than off_path_m from the path
  kLowConfidence,  // after relocalisation
  kUnstuck,        // after an unstuck manoeuvre
  kMapChanged,     // SetMap()
};
const char* ToString(ReplanReason r);

struct Counters {
  int rounds = 0;           // completed drop-offs
  int food_delivered = 0;   // food items delivered to the nest
  int food_known = 0;       // sites known now
  int food_carried = 0;     // picked up and not yet delivered
  int pickups = 0;
  int food_missed = 0;      // arrivals at a known site that found it dark
  int key_presses = 0;
  int replans = 0;          // every route computed for a leg
  int replans_food_collected = 0;
  int replans_drop_off = 0;
  int replans_off_path = 0;
  int replans_low_confidence = 0;
  int replans_unstuck = 0;
  int route_failures = 0;   // legs for which no route was found
  int explore_legs = 0;
  int coverage_resets = 0;  // everything covered and no food: coverage cleared
  int unstuck = 0;          // manoeuvres started
  int relocalisations = 0;  // relocalisations started
  int relocalise_failures = 0;  // ended without regaining confidence
  int avoidance_steps = 0;  // steps in which avoidance changed the command
};

// A completed drop-off, as estimated (khepd adds the simulator's true pose).
struct DropOff {
  uint32_t t_ms = 0;           // robot time at the end of the pause
  Pose2 pose;                  // pose estimate at the start of the pause
  double nest_distance_m = 0;  // estimated distance from the nest centre
  int food = 0;                // items delivered
  int round = 0;               // 1, 2, ...
};

// A completed pick-up.
struct PickUp {
  uint32_t t_ms = 0;
  int site = 0;          // FoodSite::id
  Point2 position;       // where the site is now believed to be
  bool new_site = false;
  bool key_press = false;  // triggered by the operator, not the light
};

struct Outputs {
  WheelCommand wheels;                   // SET_SPEED, pulses per 10 ms
  State state = State::kIdle;
  const char* state_name = "idle";       // ToString(state), static storage
  control::FollowMode follow = control::FollowMode::kIdle;
  std::optional<Point2> goal;            // current leg's goal, map frame
  uint32_t path_version = 0;             // bumps on every new path: fetch Mission::path()
  bool avoiding = false;                 // avoidance changed this command
  std::optional<ReplanReason> replanned;  // a route was computed this step
  std::optional<PickUp> pick_up;         // set on the step a pick-up completes
  std::optional<DropOff> drop_off;       // set on the step a drop-off completes
  Counters counters;
};

struct NestConfig {
  Point2 centre;          // map frame (the world file's nest)
  double radius_m = 0.10;  // informative: the mission aims at the centre
};

struct MissionConfig {
  control::DriveParams drive;
  control::SpeedLimits limits;
  control::FollowerParams follower;
  control::IrBaselineParams ir_baseline;
  control::AvoidanceParams avoidance;
  control::StallParams stall;
  control::UnstuckParams unstuck;
  control::RouteParams route;
  control::ExploreParams explore;
  control::WallFollowParams wall_follow;
  FoodSensing food_sensing;
  NestConfig nest;

  uint32_t pickup_ms = 2000;       // pick-up pause
  uint32_t dropoff_ms = 2000;      // drop-off pause
  double merge_radius_m = 0.15;    // a lamp this close to a known site is that site
  // Light seen within this of a known site is that site's: no new lamp is
  // looked for there (the lamp table is broad: 250 at 0.2 m, 400 at 0.55 m).
  double known_light_radius_m = 0.25;
  int max_misses = 2;              // a site found dark this often in a row is forgotten
  double homing_m_s = 0.06;        // forward speed while homing on the light
  uint32_t homing_timeout_ms = 10000;
  uint32_t ignore_ms = 30000;      // light given up on is ignored this long (known_light_radius_m around)
  int round_explore_legs = 3;      // "explore once per round": this many frontier legs...
  uint32_t round_explore_ms = 30000;  // ...for at most this long
  double leg_done_fraction = 0.3;  // an explore leg ends when its goal's open area falls below this share
  uint32_t leg_timeout_ms = 60000;  // any leg taking longer is abandoned
  double off_path_m = 0.05;        // replan beyond this distance from the path
  uint32_t off_path_interval_ms = 1000;  // at most one off-path replan per this
  uint32_t low_confidence_ms = 1000;  // not confident this long: relocalise...
  // ...unless the estimate's cloud is tight (position standard deviation
  // sqrt(var x + var y) at most tight_sd_xy_m): then driving on, which the
  // filter needs to settle, beats stopping to spin, and relocalisation
  // waits low_confidence_tight_ms. An all-zero covariance counts as unknown
  // (wide). The drop-off has its own gate (dropoff_sd_xy_m).
  double tight_sd_xy_m = 0.03;
  uint32_t low_confidence_tight_ms = 15000;
  // Not confident while a front or side sensor sees a wall (signal at least
  // wall_follow.seen_signal within the last wall_seen_hold_ms): the task
  // drives on this long before relocalising (the IR is informative there).
  uint32_t low_confidence_wall_ms = 5000;
  uint32_t wall_seen_hold_ms = 1000;
  // The drop-off needs the confident flag, or a position standard deviation
  // sqrt(var x + var y) of at most this. The nest is a position: heading
  // uncertainty does not move the robot off its centre, and a nest in open
  // floor beyond the IR sensors' reach (about 6 cm) lets the heading spread
  // grow on the way there, so the flag (which also bounds the heading)
  // might never come while the robot stands on the nest.
  // The spread alone is not enough: the estimate's covariance is that of
  // the heaviest cluster when the cloud is split, so a cloud that has lost
  // track can show 25 mm on a cluster 250 mm from the truth (box world: 11
  // of 32 drop-offs beyond 10 cm, every one on this clause). So the
  // clause also needs the flag seen within the last dropoff_recent_ms: a
  // robot that was confident beside a wall a few seconds ago and drove
  // straight to the nest carries only that stretch's odometry error.
  // Otherwise it relocalises (along the walls) and comes back. (In the box
  // runs this changed nothing: there the flag itself had been seen, on a
  // wrong cluster, shortly before each bad drop-off. The symmetric box
  // needs a confidence flag that knows about symmetric clusters.)
  double dropoff_sd_xy_m = 0.025;
  uint32_t dropoff_recent_ms = 20000;
  // Either way, no drop-off within dropoff_settled_ms of a jump of the
  // estimate: a step in which it moved more than jump_m beyond what the
  // encoders moved (the filter switched clusters; it may say "confident"
  // on the new one at once, and in a symmetric arena the new one can be
  // wrong: iar2016, one drop-off 381 mm off, 1 s after an 8 cm jump).
  double jump_m = 0.02;
  uint32_t dropoff_settled_ms = 5000;
  uint32_t confident_ms = 1000;    // confident this long: relocalised
  int relocalise_attempts = 4;     // wall-following bouts before giving up
  uint32_t relocalise_bout_ms = 60000;  // one bout (seek + follow) at most this long
  double relocalise_turn_rad = 1.9;  // between bouts: turn this far away from the wall
  double relocalise_turn_rad_s = 1.2;
  int max_leg_unstucks = 4;        // unstuck this often on one leg: abandon the leg
  // No progress: when the path length left on a leg has not shrunk by
  // progress_m for progress_ms (wedged against a wall the pose estimate
  // does not know about, avoidance and follower undoing each other), the
  // unstuck manoeuvre runs as for a stall.
  double progress_m = 0.02;
  uint32_t progress_ms = 6000;
  bool coverage_needs_confidence = true;
};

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
