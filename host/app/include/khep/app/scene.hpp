// A scene: a plain, copyable snapshot of what the pipeline knows after one
// TELEMETRY, for the pictures of a run (the live view, `khepd view`, the
// MCAP export). It holds values only (no pointers into the pipeline, no
// JSON), so a consumer may keep it, hand it to another thread, or turn it
// into any format.
//
//   Scene s = MakeScene(pipeline);           // after pipeline.OnEvent(...)
//   s.true_pose = ...;                       // the simulator's, when known
//   s.link = ...;                            // the run loop's link health
//   if (BuiltMapVersion(pipeline) != sent) { // maps only when they change
//     mapping::MapImage m = BuiltMapImage(pipeline);
//     ...
//   }
//
// Frames and units, everywhere below: the map frame of the world file
// (metres, x right, y up, headings in radians counter-clockwise from +x,
// wrapped to (-pi, pi]); times are mission time (milliseconds, robot time
// made continuous across robot restarts). The odometry frame appears only
// where a field says so.
//
// Maps are not copied into a scene (a built grid is tens of kilobytes and
// scenes come at 50 Hz): KnownMap() is the world's arena map, fixed for
// the pipeline's life; BuiltMapVersion() changes whenever the built grid
// may have changed, and BuiltMapImage() renders it.
//
// MakeScene does no I/O, reads no clock and does not change the pipeline,
// so scenes of a replay equal those of the run.
#ifndef KHEP_HOST_APP_SCENE_HPP_
#define KHEP_HOST_APP_SCENE_HPP_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/planning/costmap.hpp"
#include "khep/pose.hpp"

namespace khep::app {

using planning::Point2;

// The pose in use (the estimate khepd decides with) and its uncertainty.
struct SceneEstimate {
  Pose2 pose;  // map frame; dead reckoning when from_filter is false
  // Position covariance of the particle cloud, m^2 (x, y, xy), for an
  // uncertainty ellipse at pose; all 0 without a filter.
  double cov_xx_m2 = 0, cov_yy_m2 = 0, cov_xy_m2 = 0;
  double sd_xy_m = 0;       // sqrt(cov_xx + cov_yy), m
  double sd_theta_rad = 0;  // heading standard deviation, rad
  bool confident = false;   // the localiser's confidence test (always true without one)
  bool from_filter = false;
};

// One particle, map frame. weight is its share of the whole cloud's weight
// (all particles' weights, not only those in the scene, sum to 1).
struct SceneParticle {
  Pose2 pose;
  double weight = 0;
};

// One IR beam: the sensor's reading and the segment it implies.
struct SceneBeam {
  uint16_t raw = 0;  // the reading as received, 0..1023
  // The reading referred to the response curve's floor (each sensor's own
  // floor removed, the curve's put back): what the range is read from.
  uint16_t referred = 0;
  bool seen = false;     // something within max range: the segment ends at it
  bool ignored = false;  // flagged stuck or dead by the IR health monitor
  Point2 from;           // the sensor, map frame (the pose in use + its mount)
  Point2 to;             // from + range_m along the sensor's axis
  double range_m = 0;    // the host curve's distance for `referred`, or max range
};

// A frontier of the food-sensing coverage (control/frontier.hpp).
struct SceneFrontier {
  Point2 centroid;
  double length_m = 0;
  std::vector<Point2> cells;  // member cell centres (capped: SceneOptions)
};

// A known food site (task/food.hpp).
struct SceneFood {
  int id = 0;
  Point2 position;       // the lamp as the light places it
  bool carried = false;  // picked up this round, not yet delivered
  int pickups = 0;
  int misses = 0;
  uint64_t found_ms = 0;  // mission time of its discovery
};

// How the link is doing; only a live run knows (the run loop fills it).
struct SceneLink {
  double telemetry_hz = 0;  // TELEMETRY frames per second of robot time
  uint64_t crc_errors = 0;  // frames dropped for a bad CRC
  uint64_t resyncs = 0;     // times the parser lost and found the frame start
  double rtt_ms = 0;        // round trip of the last acknowledged command, ms
  double cpu_percent = 0;   // khepd's CPU use over the last second, % of one core
};

struct Scene {
  uint64_t t_ms = 0;          // mission time of the TELEMETRY it follows
  uint64_t telemetry = 0;     // TELEMETRY frames seen so far
  std::string nav_mode;       // NavModeName: localise, dead-reckoning, ...
  std::string task;           // DriveModeName: mission, wander, idle
  std::string mission_state;  // the mission's state ("-" without a mission)
  // While relocalising: the cloud's mode count and the motion chosen
  // (Pipeline::relocalise_text); else empty.
  std::string mission_detail;

  SceneEstimate estimate;
  // The firmware's own pose, odometry frame (its origin is where the robot
  // started, heading 0 along its axis); only on the binary protocol.
  std::optional<Pose2> firmware_odometry;
  // Host dead reckoning, map frame (the start pose composed with the odometry).
  Pose2 dead_reckoning;

  // The localiser's particles: all of them when at most
  // SceneOptions::max_particles, else a deterministic subsample (every k-th
  // by a fixed stride). particles_total is the true count (0 without a filter).
  std::vector<SceneParticle> particles;
  uint32_t particles_total = 0;

  // The path the follower tracks (start to goal, the smoothed A* route),
  // and its corners: the vertices where the path bends by more than the
  // follower's corner_stop_rad, on which the robot stops and turns.
  std::vector<Point2> path;
  std::vector<Point2> corners;
  std::vector<SceneFrontier> frontiers;

  std::vector<SceneFood> food;  // known sites, by id
  int food_found = 0;           // sites known now
  int food_collected = 0;       // pick-ups so far
  int food_carried = 0;         // picked up, not yet delivered
  int food_delivered = 0;       // items delivered to the nest
  std::vector<DropOffRecord> drop_offs;

  Point2 nest;  // the world's nest centre
  double nest_radius_m = 0;
  Pose2 start;  // the world's start pose

  std::array<SceneBeam, kIrCount> beams{};
  double beam_max_range_m = 0;  // the mapper's max range (an unseen beam's length)

  uint64_t built_map_version = 0;  // BuiltMapVersion() when the scene was made

  // Filled by the caller, never by MakeScene: the simulator's true pose
  // (khepd has no truth while it runs) and the link's health (absent in
  // replays).
  std::optional<Pose2> true_pose;
  std::optional<SceneLink> link;
};

struct SceneOptions {
  uint32_t max_particles = 2000;
  uint32_t max_frontier_cells = 4000;  // over all frontiers, in their order
};

// The snapshot of p now (after its last event).
Scene MakeScene(const Pipeline& p, const SceneOptions& options = {});

// The world's arena map (ROS map_server values: 0 free, 100 occupied, 255
// unknown), or null when the world has none. Lives as long as p.
const mapping::MapImage* KnownMap(const Pipeline& p);
// Changes (grows) whenever the built grid may have changed: the mapper's
// update count. Equal versions: the same grid.
uint64_t BuiltMapVersion(const Pipeline& p);
// The built grid, over its observed cells, as a map image of cell
// probabilities: 0..100 (round(100 p), p the occupancy probability) for
// observed cells, 255 for unobserved ones. Empty (width 0) before the first
// update. Costs a scan of the grid: call it when the version changed.
mapping::MapImage BuiltMapImage(const Pipeline& p);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_SCENE_HPP_
