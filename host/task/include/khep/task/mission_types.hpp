// The mission's vocabulary: what one step takes in and gives out, its
// states, the reasons a route is computed, its counters and its
// configuration. mission.hpp describes the task; the state machine and its
// state units (mission_context.hpp, *_state.hpp) share these types.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "khep/control/avoidance.hpp"
#include "khep/control/drive.hpp"
#include "khep/control/follower.hpp"
#include "khep/control/frontier.hpp"
#include "khep/control/route.hpp"
#include "khep/control/unstuck.hpp"
#include "khep/control/wall_follow.hpp"
#include "khep/localisation/hypotheses.hpp"
#include "khep/task/food.hpp"

namespace khep::task {

using control::WheelCommand;

// The pose estimate of localisation (AMCL or SLAM) at the sample's time.
struct PoseEstimate {
  Pose2 pose;                          // map frame
  std::array<double, 9> covariance{};  // row-major 3x3 over (x_m, y_m, theta_rad); informative only
  bool confident = false;              // localisation's own confidence flag
};

// One step's input: a TELEMETRY sample (decoded) plus what arrived with it.
struct Inputs {
  uint32_t t_ms = 0;        // firmware time of the sample (wraps after 49 days)
  int32_t left_pulses = 0;  // cumulative encoder counts (may wrap)
  int32_t right_pulses = 0;
  control::IrReadings ir{};  // raw proximity 0..1023, index order of the hardware sheet
  // The trusted readings minus the robot's IR floors (khep::state keeps the
  // one floor estimate), >= 0: what avoidance and wall following react to.
  control::IrSignals ir_signal{};
  bool has_ambient = false;   // an AMBIENT frame arrived since the previous step
  AmbientReadings ambient{};  // its values (smaller = more light)
  PoseEstimate estimate;
  // The modes of the localiser's particle cloud (localisation/hypotheses.hpp)
  // at its last correction, and a number that changes whenever they are
  // found afresh; count 0 without a filter. Relocalisation reads them.
  localisation::Hypotheses hypotheses;
  uint32_t hypotheses_version = 0;
  bool key_press = false;  // the operator pressed space: "food here"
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
  int rounds = 0;          // completed drop-offs
  int food_delivered = 0;  // food items delivered to the nest
  int food_known = 0;      // sites known now
  int food_carried = 0;    // picked up and not yet delivered
  int pickups = 0;
  int food_missed = 0;  // arrivals at a known site that found it dark
  int key_presses = 0;
  int replans = 0;  // every route computed for a leg
  int replans_food_collected = 0;
  int replans_drop_off = 0;
  int replans_off_path = 0;
  int replans_low_confidence = 0;
  int replans_unstuck = 0;
  int route_failures = 0;  // legs for which no route was found
  int explore_legs = 0;
  int coverage_resets = 0;      // everything covered and no food: coverage cleared
  int unstuck = 0;              // manoeuvres started
  int relocalisations = 0;      // relocalisations started
  int relocalise_failures = 0;  // ended without regaining confidence
  // Relocalisation's choices among several modes (relocalise_state.hpp):
  // evaluations of the candidate motions, split motions driven, and
  // evaluations in which no safe motion split the modes by IR alone (a
  // symmetric room: the filter's preferred mode is kept).
  int relocalise_plans = 0;
  int relocalise_split_motions = 0;
  int relocalise_unsplittable = 0;
  int avoidance_steps = 0;  // steps in which avoidance changed the command
  // Returns to the nest (mission.hpp, "Returns"): started = completed +
  // abandoned + the one still on, if any.
  int returns_started = 0;
  int returns_completed = 0;  // ended in a drop-off
  int returns_abandoned = 0;  // ended without one, after return_max_retries retries
  int returns_retried = 0;    // returns that retried at least once
  int return_retries = 0;     // retries over all returns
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
  int site = 0;     // FoodSite::id
  Point2 position;  // where the site is now believed to be
  bool new_site = false;
  bool key_press = false;  // triggered by the operator, not the light
};

// What relocalisation is doing, for the outputs (set while relocalising).
struct RelocaliseStatus {
  const char* phase = "walls";  // walls, turn_away, split_turn, split_drive
  int modes = 0;                // modes of at least split.min_share_q16 now
  // The last evaluation: how many modes it weighed, and what it chose.
  int plan_modes = 0;
  bool split = false;         // a split motion was chosen...
  int32_t turn_mdeg = 0;      // ...turn by this (counter-clockwise), then drive to a wall
  int32_t split_q8 = 0;       // its predicted split (sensor-steps * 256)
  int32_t length_um = 0;      // its expected drive
  bool unsplittable = false;  // several modes, no safe motion splits them
  bool planned = false;       // the evaluation was made in this step
};

struct Outputs {
  WheelCommand wheels;  // SET_SPEED, pulses per 10 ms
  State state = State::kIdle;
  const char* state_name = "idle";  // ToString(state), static storage
  control::FollowMode follow = control::FollowMode::kIdle;
  std::optional<Point2> goal;                  // current leg's goal, map frame
  uint32_t path_version = 0;                   // bumps on every new path: fetch Mission::path()
  bool avoiding = false;                       // avoidance changed this command
  std::optional<ReplanReason> replanned;       // a route was computed this step
  std::optional<PickUp> pick_up;               // set on the step a pick-up completes
  std::optional<DropOff> drop_off;             // set on the step a drop-off completes
  std::optional<RelocaliseStatus> relocalise;  // set in every relocalise step
  Counters counters;
};

struct NestConfig {
  Point2 centre;           // map frame (the world file's nest)
  double radius_m = 0.10;  // informative: the mission aims at the centre
};

struct MissionConfig {
  control::DriveParams drive;
  control::SpeedLimits limits;
  control::FollowerParams follower;
  control::AvoidanceParams avoidance;
  control::StallParams stall;
  control::UnstuckParams unstuck;
  control::RouteParams route;
  control::ExploreParams explore;
  control::WallFollowParams wall_follow;
  FoodSensing food_sensing;
  NestConfig nest;

  uint32_t pickup_ms = 2000;  // pick-up pause
  // The approach onto the lamp before the pause (pick_up_state.hpp): it
  // ends within pickup_approach_stop_m of where the light says the lamp
  // is, after pickup_approach_max_m of driving, or after pickup_approach_ms.
  double pickup_approach_stop_m = 0.025;
  double pickup_approach_max_m = 0.16;
  uint32_t pickup_approach_ms = 6000;
  double pickup_approach_m_s = 0.10;
  uint32_t dropoff_ms = 2000;    // drop-off pause
  double merge_radius_m = 0.15;  // a lamp this close to a known site is that site
  // Light seen within this of a known site is that site's: no new lamp is
  // looked for there (the lamp table is broad: 250 at 0.2 m, 400 at 0.55 m).
  double known_light_radius_m = 0.25;
  int max_misses = 2;        // a site found dark this often in a row is forgotten
  double homing_m_s = 0.06;  // forward speed while homing on the light
  uint32_t homing_timeout_ms = 10000;
  uint32_t ignore_ms =
      30000;  // light given up on is ignored this long (known_light_radius_m around)
  int round_explore_legs = 3;         // "explore once per round": this many frontier legs...
  uint32_t round_explore_ms = 30000;  // ...for at most this long
  // An explore leg that arrived with its goal's area still open is
  // blacklisted. On a map khepd built (--map, slam's mission) unseen floor
  // stays unknown, and unknown cells stay open whatever the robot covers:
  // the frontier there is chosen again at once, from where the robot stands
  // (a new leg every step). Off on a drawn map, whose unknown cells lie
  // beyond closed walls.
  bool blacklist_arrived_unseen = false;
  double leg_done_fraction =
      0.3;  // an explore leg ends when its goal's open area falls below this share
  uint32_t leg_timeout_ms = 60000;       // any leg taking longer is abandoned
  double off_path_m = 0.05;              // replan beyond this distance from the path
  uint32_t off_path_interval_ms = 1000;  // at most one off-path replan per this
  uint32_t low_confidence_ms = 1000;     // not confident this long: relocalise...
  // ...unless the estimate's cloud is tight (position standard deviation
  // sqrt(var x + var y) at most tight_sd_xy_m): then driving on, which the
  // filter needs to settle, beats stopping to spin, and relocalisation
  // waits low_confidence_tight_ms. An all-zero covariance counts as unknown
  // (wide). The drop-off has its own gate (dropoff_k_sd).
  double tight_sd_xy_m = 0.03;
  uint32_t low_confidence_tight_ms = 15000;
  // Not confident while a front or side sensor sees a wall (signal at least
  // wall_follow.seen_signal within the last wall_seen_hold_ms): the task
  // drives on this long before relocalising (the IR is informative there).
  uint32_t low_confidence_wall_ms = 5000;
  uint32_t wall_seen_hold_ms = 1000;
  // The drop-off needs the estimate sure to be in the nest: its distance
  // from the nest centre plus dropoff_k_sd standard deviations (per axis,
  // sqrt((var x + var y) / 2)) at most nest.radius_m. 3.03 sd holds 99 % of
  // a 2-D normal, so a robot whose estimate is at the centre may drop off
  // with up to 33 mm per axis, one 6 cm off the centre with up to 13 mm.
  // (An all-zero covariance is unknown: then the flag decides, with the
  // distance alone.)
  double dropoff_k_sd = 3.03;
  // And either the confident flag, or the flag seen within the last
  // dropoff_recent_ms (see below). The nest is a position: heading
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
  uint32_t dropoff_recent_ms = 20000;
  // A return whose drop-off was refused this often (each refusal is a
  // retry: relocalise, come back) is abandoned; the food stays on board
  // and the next round starts.
  int return_max_retries = 3;
  // Either way, no drop-off within dropoff_settled_ms of a jump of the
  // estimate: a step in which it moved more than jump_m beyond what the
  // encoders moved (the filter switched clusters; it may say "confident"
  // on the new one at once, and in a symmetric arena the new one can be
  // wrong: iar2016, one drop-off 381 mm off, 1 s after an 8 cm jump).
  double jump_m = 0.02;
  uint32_t dropoff_settled_ms = 5000;
  uint32_t confident_ms = 1000;         // confident this long: relocalised
  int relocalise_attempts = 4;          // wall-following bouts before giving up
  uint32_t relocalise_bout_ms = 60000;  // one bout (seek + follow) at most this long
  double relocalise_turn_rad = 1.9;     // between bouts: turn this far away from the wall
  double relocalise_turn_rad_s = 1.2;
  // With several modes (at least split.min_share_q16 each), relocalisation
  // drives the motion that splits them (localisation::ChooseSplitMotion:
  // turn, then straight on to the first wall), at most
  // relocalise_split_max of them per relocalisation. It evaluates again
  // when such a motion ends, and when the mode count has differed from the
  // one evaluated for relocalise_replan_ms.
  localisation::SplitMotionParams split;
  int relocalise_split_max = 8;
  double relocalise_split_follow_m = 0.3;  // wall followed after a split drive before evaluating
  uint32_t relocalise_replan_ms = 2000;
  int max_leg_unstucks = 4;  // unstuck this often on one leg: abandon the leg
  // No progress: when the path length left on a leg has not shrunk by
  // progress_m for progress_ms (wedged against a wall the pose estimate
  // does not know about, avoidance and follower undoing each other), the
  // unstuck manoeuvre runs as for a stall.
  double progress_m = 0.02;
  uint32_t progress_ms = 6000;
  bool coverage_needs_confidence = true;
};

}  // namespace khep::task
