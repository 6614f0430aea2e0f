// The pipeline: decoded link events in, commands out. `khepd run` feeds it
// from a SerialLink and sends what it returns; `khepd replay` feeds it the
// same events from a ReplayLink and drops what it returns. It never looks
// at a clock: robot time (TELEMETRY t_ms, made continuous across robot
// resets as "mission time") drives every decision, so a replay reproduces
// a run's outputs bit for bit (DESIGN.md 3).
//
// Per TELEMETRY, in order:
//   1. state        the robot-state stage (khep/state/robot_state.hpp):
//                   mission time, dead reckoning (from the world's start
//                   pose), IR sensor health, trusted and referred IR;
//   2. localiser    by navigation mode (Config::nav_mode):
//                   dead-reckoning: the pose is the host odometry;
//                   localise, map-only: the Localiser on the world's
//                   known map, started at the world's start pose (start
//                   known) or over all free space (start unknown);
//                   baseline-2016: the Localiser on the map this
//                   pipeline is building from the localiser's own
//                   poses, rebuilt every baseline_map_period_s and
//                   restarted around its estimate (ROS amcl does the
//                   same on a new map); dead reckoning until that map
//                   has free space;
//                   slam: the Rao-Blackwellised particle filter of
//                   host/slam (no known map), started at the world's
//                   start pose; the pose in use is its particles' mean.
//                   With the mission (--task mission) it maps first
//                   (EndMapping: "Mapping, then the mission" below), then
//                   the localiser runs on the map it built;
//                   The pose used for decisions is the last estimate
//                   moved on by the odometry since that update;
//   3. mapper       the IR inverse model folds the referred readings into
//                   an occupancy grid (khep/mapping/mapper.hpp) from the
//                   pose in use (dead-reckoning and baseline-2016 always,
//                   localise when confident; map-only only from true
//                   poses: see set_truth); in slam mode the grid is the
//                   best particle's map, and the mapper is not run;
//   4. behaviour    the food-collection Mission (host/task) on the pose
//                   in use, or exploration for mapping (control/explorer:
//                   on grid() and the pose in use; in map-only mode on a
//                   grid of its own mapped from the confident estimate, so
//                   the post-pass from true poses decides as the run did),
//                   or the reactive IR wander (control/wander), or idle;
//                   an operator key press (OnKeyPress) is the mission's
//                   Inputs::key_press on the next TELEMETRY;
//   5. command      mission and explore: SET_SPEED every TELEMETRY (the
//                   simulator's fast mode then runs in exact lockstep);
//                   wander and idle: on change or every command_period_ms.
// Mapping, then the mission (--mode slam --task mission): the explorer
// drives and the SLAM filter maps until the explorer is done or the robot
// time reaches Config::slam_map_time_s. On the next TELEMETRY the wheels
// are commanded to 0, the best particle's map is frozen (slam_map(): the
// map image a user can give to --map; it also covers the nest and the
// robot), and the pipeline goes on as `--map` would on that image: the
// localiser with unknown cells left unknown and wall gaps closed, its
// localisability layer, the mission with the built map's costmap; the
// localiser starts at the SLAM pose in use with the filter's spread. The
// SLAM filter is then freed; grid() is the frozen map. The switch depends
// on robot time and robot data only, so a replay switches at the same
// TELEMETRY.
// The localiser gets the raw readings and tracks each sensor's floor itself
// (against the map); the behaviours get the trusted readings, the mapper
// the referred ones. The IR health monitor sees, besides the raw readings
// and the odometry, which sensors the known map puts within 40 mm of a wall
// at the last confident estimate. A sensor it has flagged stuck or dead
// reads "nothing seen" for the behaviours, is left out of the map, and is
// masked in the localiser (Localiser::SetIgnoredSensors). With nothing
// flagged nothing changes: the commands are those of a pipeline without
// the monitor.
// Nothing here throws after construction; untrusted values are clamped.
#ifndef KHEP_HOST_APP_PIPELINE_HPP_
#define KHEP_HOST_APP_PIPELINE_HPP_

#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "khep/app/khepd_config.hpp"
#include "khep/app/sim_truth.hpp"
#include "khep/app/world_info.hpp"
#include "khep/control/explorer.hpp"
#include "khep/control/wander.hpp"
#include "khep/link/link.hpp"
#include "khep/localisation/hypotheses.hpp"
#include "khep/localisation/localisability.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/mapper.hpp"
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"
#include "khep/slam/rbpf_slam.hpp"
#include "khep/state/robot_state.hpp"
#include "khep/state/sensor_health.hpp"
#include "khep/task/mission.hpp"

namespace khep::app {

class IrCalibrationRoutine;

// The IR health vocabulary under the names the app's reports use.
using state::IrFault;
using state::IrFaultName;
using state::IrHealthEvent;
using state::IrHealthEventText;
using state::IrHealthMonitor;

// The pose khepd decides with, map frame.
struct NavEstimate {
  double x_m = 0, y_m = 0, theta_rad = 0;
  double sd_xy_m = 0;  // sqrt(var x + var y); 0 for dead reckoning
  double sd_theta_rad = 0;
  uint32_t particles = 0;  // 0 without a filter
  bool confident = false;
  bool from_filter = false;  // false: dead reckoning
  // The filter's stage (localisation::SearchStageName): "tracking", "local"
  // (lost: searching near the estimate) or "global"; "none" without one.
  const char* stage = "none";
};

// One evaluation of relocalisation's candidate motions (task/relocalise_state.hpp).
struct RelocalisePlanRecord {
  uint64_t t_ms = 0;   // mission time
  int modes = 0;       // modes weighed
  bool split = false;  // a motion splits them: turn_mdeg, then to the first wall
  int32_t turn_mdeg = 0;
  int32_t split_q8 = 0;   // predicted sensor-steps that differ, * 256
  int32_t length_um = 0;  // expected drive
};

// A drop-off as the pipeline saw it (the true pose is added after a run).
struct DropOffRecord {
  uint64_t t_ms = 0;  // mission time at the end of the pause
  double est_x_m = 0, est_y_m = 0;
  double est_nest_distance_m = 0;
  int food = 0;
  int round = 0;
};

// One event of a return to the nest (task/mission.hpp, "Returns"), as the
// mission's counters showed it.
struct ReturnEventRecord {
  uint64_t t_ms = 0;      // mission time
  const char* kind = "";  // "started", "retried", "completed", "abandoned" (static)
  int number = 0;         // which return: 1, 2, ...
};
// The events kept (the counts stay exact beyond it).
inline constexpr size_t kMaxReturnEvents = 4096;
inline constexpr size_t kMaxRelocalisePlans = 4096;

// How the mapping phase of --mode slam --task mission ended.
struct MappingEnd {
  uint64_t t_ms = 0;   // mission time of the switch
  std::string reason;  // "exploration done: ..." or "mapping time of N s reached"
  uint64_t slam_updates = 0;
  double sd_xy_m = 0, sd_theta_rad = 0;  // the SLAM spread the localiser started with
  // Empty, or why the mission could not start on the map (the run then
  // ends, wheels stopped: finished()).
  std::string failure;
};

class Pipeline {
 public:
  // world: the arena (map, start, nest); it may have no map (then only
  // dead reckoning with wander or idle runs). Throws ConfigError when the
  // configuration asks for something the world cannot give (a mission or a
  // localiser without a map).
  explicit Pipeline(const Config& config, const WorldInfo& world = WorldInfo());
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Pose tracks in TUM format, one line per TELEMETRY (mission time):
  // host dead reckoning (map frame) and, for the binary protocol, the
  // firmware pose (odometry frame). Either may be null. The streams must
  // outlive the pipeline.
  void set_trajectory_outputs(std::ostream* host, std::ostream* firmware) {
    host_tum_ = host;
    firmware_tum_ = firmware;
  }
  // The pose in use (trajectory_estimate.tum) and estimate.csv rows
  // (t_s,x_m,y_m,theta_rad,sd_xy_m,sd_theta_rad,particles,confident,stage).
  // Header lines are the caller's. Either may be null.
  void set_estimate_outputs(std::ostream* tum, std::ostream* csv) {
    estimate_tum_ = tum;
    estimate_csv_ = csv;
  }
  // True poses for map-only mapping (a post-pass after the run, when the
  // simulator has written them). Must outlive the pipeline.
  void set_truth(const TruthTrack* truth) { truth_ = truth; }

  // Feeds one event, in link order; appends the commands to send to *out.
  void OnEvent(const link::LinkEvent& e, std::vector<link::Message>* out);
  // The operator pressed the food key ("food here"), between two events:
  // the mission sees Inputs::key_press on the next TELEMETRY, one step per
  // press, in order. The caller logs the press at this place among the
  // events (log::MakeKeyRecord) so a replay calls this at the same place.
  // Ignored (only counted) without a mission.
  void OnKeyPress();
  uint64_t key_presses() const { return key_presses_; }
  // The operator's pause (the view's Pause and Resume): while paused the
  // behaviour is not stepped and the wheels are commanded to 0 (every
  // TELEMETRY for a mission, as its commands are); Resume steps it again
  // from where it was. Given between two events like OnKeyPress, and
  // logged the same way (log::kPauseKey, kResumeKey).
  void SetPaused(bool paused);
  bool paused() const { return paused_; }
  // An operator key from the log or the view: the food key, pause or
  // resume; false (ignored) for any other key.
  bool OnOperatorKey(uint8_t key);

  uint64_t mission_t_ms() const { return tracker_.state().t_ms; }
  uint64_t telemetry() const { return tracker_.telemetry(); }
  bool session_up() const { return session_up_; }
  link::Protocol protocol() const { return protocol_; }
  // Dead reckoning and the firmware's pose, odometry frame (heading angle16
  // widened to angle32).
  PoseFx host_pose() const { return tracker_.dead_reckoning().pose(); }
  PoseFx firmware_pose() const { return tracker_.state().firmware_pose; }
  bool firmware_pose_valid() const { return tracker_.state().firmware_pose_valid; }
  // TELEMETRY per second over the last second of mission time.
  double telemetry_rate_hz() const { return tracker_.telemetry_rate_hz(); }
  uint64_t commands() const { return commands_; }

  const Config& config() const { return config_; }
  const WorldInfo& world() const { return world_; }
  const NavEstimate& estimate() const { return est_; }
  // The mission, when the task is one (else null).
  const task::Mission* mission() const { return mission_.get(); }
  const std::vector<DropOffRecord>& drop_offs() const { return drop_offs_; }
  // The returns' events in order (at most kMaxReturnEvents; the rest counted).
  const std::vector<ReturnEventRecord>& return_events() const { return return_events_; }
  uint64_t return_events_not_kept() const { return return_events_not_kept_; }
  // Relocalisation's evaluations in order (at most kMaxRelocalisePlans; the
  // rest counted), and what it does now ("" when not relocalising): the
  // mode count and the motion chosen, for the live view.
  const std::vector<RelocalisePlanRecord>& relocalise_plans() const { return plans_; }
  const std::string& relocalise_text() const { return relocalise_text_; }
  // The localiser cloud's modes at its last correction (count 0 without one).
  const localisation::Hypotheses& hypotheses() const { return hyp_; }
  // Mission-time intervals [from, to) in which the mission tracked a path
  // (follower in track or final approach).
  const std::vector<std::pair<uint64_t, uint64_t>>& following() const { return following_; }
  // The occupancy grid the mapper builds (null when none is kept).
  const mapping::OccupancyGrid* grid() const {
    if (slam_) return &slam_->best_map();
    return frozen_grid_ ? frozen_grid_.get() : &mapper_.grid();
  }
  uint64_t map_updates() const {
    if (slam_) return slam_->updates();
    return mapping_end_ ? mapping_end_->slam_updates : mapper_.updates();
  }
  // --mode slam --task mission: true while mapping (before EndMapping).
  bool mapping_first() const { return map_then_mission_ && !mapping_end_; }
  // How mapping ended (null before the switch, or in any other mode), and
  // the map the mission runs on (the image OUT/slam_map.yaml holds).
  const MappingEnd* mapping_end() const { return mapping_end_ ? &*mapping_end_ : nullptr; }
  const mapping::MapImage& slam_map() const { return slam_map_; }
  // The SLAM filter (slam mode; else null).
  const slam::RbpfSlam* slam() const { return slam_.get(); }
  uint64_t localiser_updates() const { return loc_ ? loc_->updates() + loc_updates_before_ : 0; }
  uint64_t localiser_rebuilds() const { return loc_rebuilds_; }
  // The IR sensor health monitor (its events are the log lines khepd
  // prints, and they are in Summary()).
  const IrHealthMonitor& ir_health() const { return tracker_.ir_health(); }
  // Read-only views for snapshots (scene.hpp): the robot state of the last
  // TELEMETRY, the localiser (null without one), the mapper, the IR sensors'
  // mounting poses in use (robot frame) and the mission's state name ("-"
  // without a mission).
  const state::RobotState& robot_state() const { return tracker_.state(); }
  const localisation::Localiser* localiser() const { return loc_.get(); }
  // Where the robot can see on the known map (localise and map-only modes;
  // null otherwise): built once with the localiser, from its ray table and
  // beam model; the mission's coastal planning reads it.
  const localisation::Localisability* localisability() const { return sight_.get(); }
  const mapping::Mapper& mapper() const { return mapper_; }
  const std::vector<localisation::IrSensorPose>& ir_mounts() const {
    return loc_config_.ir.sensors;
  }
  const std::string& mission_state() const { return state_name_; }
  // The IR calibration routine (task calibrate; else null), and whether it
  // has ended (the run then stops).
  const IrCalibrationRoutine* calibration() const { return calibration_.get(); }
  // Exploration for mapping (task explore; else null) and the grid it reads.
  const control::Explorer* explorer() const { return explorer_.get(); }
  const mapping::OccupancyGrid& explore_grid() const {
    return explore_map_ ? explore_map_->grid() : *grid();
  }
  // The routine has ended (calibration done, or nothing left to explore):
  // the run then stops; finished_note() says why.
  bool finished() const;
  std::string finished_note() const;

  // Deterministic "key: value" lines: counts, final poses, a digest of
  // every command produced (equal for a run and its replays).
  std::string Summary() const;

 private:
  void OnTelemetry(const ::khep_telemetry& t, bool stock, std::vector<link::Message>* out);
  uint8_t WallExpectedMask() const;
  void WriteTracks(const ::khep_telemetry& t, bool stock, const state::RobotState& s);
  void Localise(const state::RobotState& s);
  void RebuildBaselineLocaliser();
  void UpdateSlam(const state::RobotState& s);
  bool MappingOver(const state::RobotState& s) const;
  void EndMapping(const state::RobotState& s);
  // The estimate, particle count and hypotheses of a localiser just
  // started (construction, or the switch from slam's mapping).
  void TakeLocaliserStart();
  void StartMission();
  void WriteEstimate();
  void Map(const state::RobotState& s);
  void Decide(const state::RobotState& s, std::vector<link::Message>* out);
  void StepMission(const state::RobotState& s, std::vector<link::Message>* out);
  void StepExplore(const state::RobotState& s, std::vector<link::Message>* out);
  void Send(int left, int right, bool every_step, std::vector<link::Message>* out);
  void Digest(const link::Message& m);

  Config config_;
  WorldInfo world_;
  std::ostream* host_tum_ = nullptr;
  std::ostream* firmware_tum_ = nullptr;
  std::ostream* estimate_tum_ = nullptr;
  std::ostream* estimate_csv_ = nullptr;
  const TruthTrack* truth_ = nullptr;

  bool session_up_ = false;
  link::Protocol protocol_ = link::Protocol::kBinary;

  // 1. State.
  state::Tracker tracker_;

  // 2. Localiser.
  std::unique_ptr<localisation::Localiser> loc_;
  localisation::LocaliserConfig loc_config_;
  std::unique_ptr<localisation::Localisability> sight_;
  uint64_t loc_updates_before_ = 0;  // updates of localisers replaced (baseline)
  uint64_t loc_rebuilds_ = 0;
  uint64_t next_rebuild_ms_ = 0;
  NavEstimate est_;
  localisation::ModeFinder mode_finder_;
  localisation::Hypotheses hyp_;
  uint32_t hyp_version_ = 0;  // bumps with every hyp_

  // 2b. SLAM (slam mode).
  std::unique_ptr<slam::RbpfSlam> slam_;
  bool map_then_mission_ = false;                        // --mode slam --task mission
  std::optional<MappingEnd> mapping_end_;                // set by EndMapping
  std::unique_ptr<mapping::OccupancyGrid> frozen_grid_;  // the best map at the switch
  mapping::MapImage slam_map_;                           // its image, the mission's map

  // 3. Mapper.
  mapping::Mapper mapper_;

  // 4. Behaviour.
  std::unique_ptr<IrCalibrationRoutine> calibration_;
  std::unique_ptr<task::Mission> mission_;
  std::vector<DropOffRecord> drop_offs_;
  std::vector<ReturnEventRecord> return_events_;
  uint64_t return_events_not_kept_ = 0;
  task::Counters last_counters_;  // the previous step's, for the return events
  void NoteReturnEvents(uint64_t t_ms, const task::Counters& c);
  std::vector<std::pair<uint64_t, uint64_t>> following_;
  bool following_now_ = false;
  std::vector<RelocalisePlanRecord> plans_;
  uint64_t plans_not_kept_ = 0;
  std::string relocalise_text_;
  void NoteRelocalise(uint64_t t_ms, const std::optional<task::RelocaliseStatus>& r);
  std::string state_name_ = "-";
  uint64_t key_presses_ = 0;
  uint64_t keys_pending_ = 0;  // presses the mission has not seen yet
  bool paused_ = false;
  uint64_t pauses_ = 0;  // SetPaused(true) calls that paused
  control::Wander wander_;
  std::unique_ptr<control::Explorer> explorer_;
  std::unique_ptr<mapping::Mapper> explore_map_;  // map-only: the grid explore decides on

  // 5. Command.
  bool have_cmd_ = false;
  int16_t cmd_left_ = 0;
  int16_t cmd_right_ = 0;
  uint64_t cmd_t_ms_ = 0;

  uint64_t sessions_ = 0;
  uint64_t downs_ = 0;
  uint64_t faults_ = 0;
  uint64_t watchdog_faults_ = 0;
  uint64_t commands_ = 0;
  uint64_t digest_ = 1469598103934665603ull;  // FNV-1a offset basis
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_PIPELINE_HPP_
