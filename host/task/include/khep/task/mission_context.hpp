// The mission's shared context: what every state reads and the state machine
// hands to each state unit (the *_state.hpp classes) on every call.
//
// It holds the configuration, the map and the planner on it, the path
// follower and the speed limiter every command passes, the food-sensing
// coverage, the ambient tracker and the known food sites, the
// current leg, and the step being computed (its inputs, the pose, the
// outputs being filled). A state's own scratch (homing's brightest light,
// relocalisation's phase, the tour still ahead, ...) lives in that state's
// unit, never here.
//
// Robot time only (MissionContext::now_ms, the firmware timestamp of the
// current TELEMETRY sample, which wraps): compare times with Elapsed() and
// NotBefore(), never with < on the raw values.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "khep/control/drive.hpp"
#include "khep/control/follower.hpp"
#include "khep/control/frontier.hpp"
#include "khep/control/route.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/task/food.hpp"
#include "khep/task/mission_types.hpp"

namespace khep::task {

// A failed planning attempt is not retried for this long.
inline constexpr uint32_t kRetryMs = 1000;

// Straight-line distance between two map points, metres.
inline double Distance_m(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
inline Point2 PositionOf(const Pose2& p) { return {p.x_m, p.y_m}; }
// a is at or after b on the wrapping robot clock.
inline bool NotBefore(uint32_t a_ms, uint32_t b_ms) {
  return static_cast<int32_t>(a_ms - b_ms) >= 0;
}

enum class LegKind : uint8_t { kNone, kExplore, kSite, kNest };

// One leg: the route the follower is on, toward one goal.
struct Leg {
  LegKind kind = LegKind::kNone;
  Point2 goal;
  int site = 0;                   // kSite: FoodSite::id
  double gain_m2 = 0;             // kExplore: open area at the goal when chosen
  uint32_t start_ms = 0;          // robot time the leg was started
  int unstucks = 0;               // unstuck manoeuvres on this leg
  double best_remaining_m = 1e9;  // progress watchdog: least path length left so far...
  uint32_t progress_ms = 0;       // ...reached at this robot time
};

// Light near `at` is not taken for a new lamp until until_ms.
struct IgnoreZone {
  Point2 at;
  uint32_t until_ms;
};

struct MissionContext {
  // The controllers take their parameters from config; the map is empty
  // until SetMap().
  explicit MissionContext(const MissionConfig& config);

  // A new arena map (ROS map_server values), copied: the planner's costmap
  // is rebuilt on it and the coverage keeps what was seen (by cell centre).
  // The planner refers to `map`, so a context is never copied once set.
  void SetMap(const mapping::MapImage& arena);

  // Robot time since since_ms (the wrapping clock), at the current step.
  uint32_t Elapsed(uint32_t since_ms) const { return control::ElapsedMs(now_ms, since_ms); }
  Point2 here() const { return PositionOf(pose); }
  planning::OccupancyView View() const { return planning::ViewOf(map); }
  // The robot's motion as last commanded (the limiter's last output).
  control::Twist CommandedTwist() const;

  // Counts a computed route under its reason and reports it in out.
  void CountReplan(ReplanReason why);
  // Makes `leg` current on `route` (a fresh progress watchdog), hands the
  // route to the follower and counts the replan.
  void UseRoute(const Leg& leg, const control::Route& route, ReplanReason why);
  // The pose spread a leg of `kind` may reach on its route (coastal
  // navigation): the nest leg's is tighter.
  double BudgetFor(LegKind kind) const {
    return kind == LegKind::kNest ? config.route.coastal.nest_budget_m
                                  : config.route.coastal.budget_m;
  }
  // Plans from here to goal and starts a leg of `kind` on it; false (and a
  // route failure counted) when there is no route.
  bool StartLeg(LegKind kind, Point2 goal, ReplanReason why, int site = 0);
  // No leg: the follower stops tracking.
  void ClearLeg();
  // Marks the food-sensing disc around the pose as seen (only on a
  // confident estimate, when configured so, and at most once per 1 cm).
  void MarkCoverage();

  const MissionConfig config;
  mapping::MapImage map;
  control::RoutePlanner planner;
  control::PathFollower follower;
  control::SpeedLimiter limiter;
  control::CoverageGrid coverage;  // where food sensing has looked
  Point2 last_cover_at;            // where coverage was last marked...
  bool covered_once = false;       // ...if it was
  AmbientTracker ambient;
  FoodSites sites;
  std::vector<IgnoreZone> ignore;  // light given up on

  // The current step.
  uint32_t now_ms = 0;  // robot time of the sample
  Inputs in;
  Pose2 pose;   // in.estimate.pose
  Outputs out;  // being filled

  Leg leg;
  uint32_t retry_ms = 0;      // no new attempt at planning a leg before this
  uint32_t path_version = 0;  // bumps with every new path
  Counters counters;
};

}  // namespace khep::task
