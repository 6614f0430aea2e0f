// Exploration for mapping: drive an arena nobody drew so that the occupancy
// grid built along the way covers its walls and its floor (`khepd run
// --task explore`).
//
// The IR sees about 6 cm, so walls are mapped only from beside them, and the
// floor only within a strip about 14 cm wide along the track. The explorer
// works in phases, from the IR, the grid being built (read, never written)
// and the pose in use:
//
//   kWallFollow  WallFollower (wall_follow.hpp) from the start: seek the
//                first wall, then along it at about 25 mm, round its
//                corners. Every followed stretch is marked in a coarse grid
//                of its own ("followed walls", follow_cell_m cells); the
//                follow ends when the robot has driven revisit_end_m on
//                cells marked at least revisit_min_age_m of wall travel
//                before (the loop round that wall is closed), when the
//                WallFollower loses the wall for good, or after
//                wall_follow_max_m of it.
//   kFrontier    Yamauchi frontiers on the grid (frontier.hpp: FindFrontiers,
//                ChooseFrontier's information gain against route cost),
//                reached by A* on the grid as it is, the route followed by
//                PathFollower with Avoidance on top. Unknown cells are
//                traversable at a cost (unknown_cost): the known free strip
//                along a track is narrower than the inflated body needs, so
//                planning in known space alone would reach almost no
//                frontier, and the front IR with the reactive avoidance
//                sees what an unknown cell hides; the cost keeps routes in
//                known space where it is not much longer. A leg ends when
//                its goal's neighbourhood is seen (open area below
//                leg_done_fraction of what it was), on arrival, when its
//                route is blocked and cannot be planned again, or after
//                leg_timeout_ms (then the goal is blacklisted). When the IR
//                meets a wall where no follow has been (follow_new_walls),
//                the explorer follows it (kWallFollow) before going on.
//   kLoopClose   The hook for loop closing: when the joint uncertainty the
//                caller gives (ExploreInputs::uncertainty_mm: the SLAM's, 0
//                without one) exceeds loop_close_above_mm, the robot
//                returns to a well-mapped stretch: an anchor, a place of a
//                wall follow recorded at low uncertainty, farther than
//                loop_min_distance_m, the one with the cheapest route plus
//                loop_uncertainty_weight_m_per_mm times its uncertainty.
//                There it follows the wall (kLoopFollow) for loop_follow_m,
//                and goes back to exploring. It also goes back as soon as
//                the uncertainty falls below loop_close_below_mm.
//   A doubted pose (ExploreInputs::pose_trusted false) stops routes and
//   marks: the explorer follows a wall (kWallFollow) until the pose is
//   trusted again and at least doubt_follow_m has been followed.
//   kUnstuck     StallDetector + Unstuck (unstuck.hpp): back off, turn, and
//                resume the phase it interrupted (a route is planned again).
//                Also when the encoders' own dead reckoning has moved less
//                than progress_min_m over progress_window_ms of driving (a
//                body wedged in a corner turns its wheels to and fro, which
//                the stall detector does not see); a follow that needed
//                this twice in a row ends (kFrontier).
//   kDone        Nothing left: no frontier twice in a row on a fresh grid
//                (explored); or frontiers left but none reachable or worth
//                a leg, still so after escape_follows follows of
//                escape_follow_m (each moves the robot elsewhere); or
//                max_time_ms reached. The wheels stop and stay
//                stopped; end_reason() says which, in words.
//
// Every decision is on robot time (ExploreInputs::t_ms) and encoder counts,
// deterministic: a replay gives the same commands. Memory is bounded: the
// followed-walls grid is fixed at construction (extent_m square round the
// start), at most max_anchors anchors, kMaxBlacklist blacklisted goals and
// kMaxEvents event lines are kept, the exploration grid is at most
// max_grid_cells cells (round the robot).
#pragma once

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
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"

namespace khep::control {

// The route options exploration plans with: RouteCostmapOptions() with
// unknown cells traversable at unknown_cost (file comment).
planning::CostmapOptions ExploreCostmapOptions(uint8_t unknown_cost);

struct ExplorerParams {
  // Walls first.
  bool follow_walls_first = true;
  double wall_follow_max_m = 8.0;  // one follow's budget, encoder travel
  double revisit_end_m = 0.12;     // driven on walls followed before: the loop is closed
  double revisit_min_age_m = 0.5;  // "before": at least this much wall travel ago
  double follow_cell_m = 0.02;     // the followed-walls grid's cells
  double extent_m = 8.0;           // its side, centred on the first pose
  // In the frontier phase: a wall seen where no follow has been is followed.
  bool follow_new_walls = true;
  double new_wall_gap_m = 0.2;  // not within this much travel after a follow ended
  double doubt_follow_m = 0.2;  // least wall followed on a doubted pose

  // Frontiers.
  double cell_m = 0.01;              // exploration grid (the occupancy grid downsampled)
  size_t max_grid_cells = 1 << 20;   // the exploration grid is cut round the robot beyond this
  uint32_t replan_period_ms = 1000;  // the exploration grid is rebuilt this often
  uint32_t leg_timeout_ms = 30000;
  double leg_done_fraction = 0.3;
  uint8_t unknown_cost = 8;    // planning cost of an unknown cell (costmap.hpp units: 1/16ths)
  int empty_plans_to_end = 2;  // fresh grids in a row without a frontier: done...
  // ...unless frontiers are left (none reachable from here): then a wall is
  // followed for escape_follow_m, at most escape_follows times in a row.
  int escape_follows = 3;
  double escape_follow_m = 1.0;
  uint32_t max_time_ms = 0;  // 0: no limit
  ExploreParams frontier = DefaultFrontierParams();
  FollowerParams follower = DefaultFollowerParams();

  // Loop closing (file comment).
  double loop_close_above_mm = 50;
  double loop_close_below_mm = 25;
  double anchor_spacing_m = 0.15;
  size_t max_anchors = 128;
  double loop_min_distance_m = 0.3;
  double loop_follow_m = 0.3;
  double loop_uncertainty_weight_m_per_mm = 0.01;
  uint32_t loop_retry_ms = 5000;  // after a failed plan to an anchor

  uint32_t progress_window_ms = 5000;
  double progress_min_m = 0.03;

  WallFollowParams wall = DefaultWallParams();
  AvoidanceParams avoidance;
  StallParams stall;
  UnstuckParams unstuck;
  SpeedLimits limits;

  // Frontier choice for mapping: the IR's strip, not the food sensing's disc.
  static ExploreParams DefaultFrontierParams();
  // Slower than the mission's follower: the mapper integrates every 5 mm.
  static FollowerParams DefaultFollowerParams();
  // The relocalisation's wall following, faster along straight walls.
  static WallFollowParams DefaultWallParams();
};

enum class ExplorePhase : uint8_t {
  kWallFollow,
  kFrontier,
  kLoopClose,
  kLoopFollow,
  kUnstuck,
  kDone
};
const char* ToString(ExplorePhase p);

// One sample's inputs.
struct ExploreInputs {
  uint32_t t_ms = 0;  // robot time (wraps)
  int32_t left_pulses = 0, right_pulses = 0;
  IrReadings ir{};        // raw, for the stall detector
  IrSignals ir_signal{};  // referred to each sensor's floor (IrBaseline::Signals)
  Pose2 pose;             // the pose in use, the grid's frame
  // False while the localiser doubts the pose: routes and marks from it
  // would be wrong, so the explorer follows a wall (IR only, and the
  // evidence a localiser needs) until it is trusted again.
  bool pose_trusted = true;
  // Joint pose-and-map uncertainty, millimetres (the SLAM's; 0 without one).
  double uncertainty_mm = 0;
};

struct ExploreCounters {
  int wall_follows = 0;
  int loops_closed = 0;  // follows ended on walls followed before
  int legs = 0;
  int legs_seen = 0;  // ended because the goal's neighbourhood was seen
  int legs_arrived = 0;
  int legs_timed_out = 0;
  int legs_blocked = 0;
  int unstucks = 0;
  int loop_closings = 0;  // returns to an anchor started
  int loop_closing_failures = 0;
  int grid_builds = 0;
  double wall_m = 0;   // encoder travel along walls
  double total_m = 0;  // encoder travel, all phases
};

// An anchor for loop closing: where a wall follow passed, and the
// uncertainty then.
struct ExploreAnchor {
  Point2 at;
  double uncertainty_mm = 0;
};

class Explorer {
 public:
  explicit Explorer(const ExplorerParams& params = {}, const DriveParams& drive = {});

  // One sample: the command to send. grid is read during the call only.
  WheelCommand Step(const ExploreInputs& in, const mapping::OccupancyGrid& grid);

  ExplorePhase phase() const { return phase_; }
  bool done() const { return phase_ == ExplorePhase::kDone; }
  // Why exploration ended ("" while it runs).
  const std::string& end_reason() const { return end_reason_; }
  const ExploreCounters& counters() const { return counters_; }
  const ExplorerParams& params() const { return params_; }
  // The current leg's goal (frontier or anchor), if any.
  std::optional<Point2> goal() const;
  const std::vector<Point2>& path() const { return follower_.path(); }
  const std::vector<Frontier>& frontiers() const { return frontiers_; }
  // Goals given up on (timed out, blocked, reached without being seen), the
  // newest kMaxBlacklist.
  static constexpr size_t kMaxBlacklist = 256;
  const std::vector<Point2>& blacklist() const { return blacklist_; }
  const std::vector<ExploreAnchor>& anchors() const { return anchors_; }
  // Phase changes and their reasons, one line each ("t_s=12.340 frontier:
  // loop closed round the wall"), in order; at most kMaxEvents, the rest
  // counted.
  static constexpr size_t kMaxEvents = 512;
  const std::vector<std::string>& events() const { return events_; }
  uint64_t events_not_kept() const { return events_not_kept_; }
  // True when a cell of the followed-walls grid within one cell of p has
  // been followed.
  bool Followed(Point2 p) const;

 private:
  void Event(const std::string& what);
  void Enter(ExplorePhase p, const std::string& why);
  void Finish(const std::string& why);
  void BuildGrid(const mapping::OccupancyGrid& grid);
  void StartWallFollow(const std::string& why);
  void EndWallFollow(const std::string& why);
  Twist WallStep(const ExploreInputs& in, double moved_m);
  bool StartFrontierLeg();
  Twist FrontierStep(const ExploreInputs& in);
  bool StartLoopClose();
  Twist LoopCloseStep(const ExploreInputs& in);
  void MarkFollowed(Point2 p);
  void Blacklist(Point2 goal);
  int FollowCell(Point2 p) const;  // index, or -1 outside
  Twist Follow();                  // the follower's twist on the current route

  ExplorerParams params_;
  DriveParams drive_;
  WallFollower wall_;
  PathFollower follower_;
  RoutePlanner planner_;
  Avoidance avoidance_;
  StallDetector stall_;
  Unstuck unstuck_;
  SpeedLimiter limiter_;

  ExplorePhase phase_ = ExplorePhase::kWallFollow;
  ExplorePhase resume_ = ExplorePhase::kFrontier;  // after kUnstuck
  bool started_ = false;
  uint32_t now_ms_ = 0, start_ms_ = 0;
  Pose2 pose_;
  int32_t left_ = 0, right_ = 0;  // encoders at the previous sample
  IrSignals last_signal_{};
  std::string end_reason_;
  ExploreCounters counters_;

  // Exploration grid and its frontiers.
  mapping::MapImage image_;
  bool have_grid_ = false;
  bool grid_due_ = false;  // rebuild at the next sample
  uint32_t grid_ms_ = 0;
  std::vector<Frontier> frontiers_;
  std::vector<Point2> blacklist_;
  int empty_plans_ = 0;
  bool fresh_grid_ = false;  // built since the last empty choice

  // The current leg (frontier or anchor).
  bool leg_on_ = false;
  Point2 leg_goal_;
  double leg_gain_m2 = 0;
  uint32_t leg_start_ms_ = 0;
  uint32_t plan_retry_ms_ = 0;  // no new frontier choice before this

  // Followed walls: per cell the wall travel (cm, + 1) when first marked; 0 never.
  int follow_w_ = 0;
  double follow_x0_m_ = 0, follow_y0_m_ = 0;
  std::vector<uint32_t> followed_;
  double revisit_m_ = 0;
  double follow_m_ = 0;          // this follow's travel
  double follow_budget_m_ = 0;   // ...and its budget
  int escapes_ = 0;              // escape follows since the last leg
  bool doubt_follow_ = false;    // this follow is for a doubted pose
  double since_follow_m_ = 1e9;  // travel since the last follow ended
  double since_anchor_m_ = 1e9;  // wall travel since the last anchor
  std::vector<ExploreAnchor> anchors_;
  uint32_t loop_retry_ms_ = 0;
  bool loop_retry_set_ = false;
  double loop_follow_start_m_ = 0;

  // Progress watchdog: the encoders' dead reckoning, sampled.
  struct Track {
    uint32_t t_ms;
    double x_m, y_m;
  };
  double odo_x_m_ = 0, odo_y_m_ = 0, odo_th_rad_ = 0;
  std::vector<Track> track_;  // at most kTrackSamples, oldest first
  static constexpr size_t kTrackSamples = 64;
  bool NoProgress();
  int wedged_in_follow_ = 0;  // watchdog manoeuvres in a row during one follow

  std::vector<std::string> events_;
  uint64_t events_not_kept_ = 0;
};

}  // namespace khep::control
