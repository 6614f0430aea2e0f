// khepd's configuration: the YAML file given with --config, robot constants
// from a world file (--world), and command-line overrides, merged into one
// Config. Loading throws ConfigError (startup only, STYLE.md 8), whose
// message names the file and the field; main() turns it into exit code 2.
//
// Config file (every key optional; unknown keys are errors, so typos show):
//
//   robot:                   # host dead reckoning (default: khep/robot.h)
//     wheel_base_mm: 53.0    # UNCERTAIN (hardware sheet 1): 50..56
//     mm_per_pulse: 0.08     # UNCERTAIN (hardware sheet 2): 0.08..0.0833
//     ir_geometry: webots    # IR sensor poses for the localiser and the
//                            # mapper: webots (the localiser's default) |
//                            # player (hardware sheet 1; UNCERTAIN). webots:
//                            # sensors 0/5 aim at about +-65 deg, as
//                            # nihakue's notes and KiKS's rim bearings say
//                            # too; Player's 90 deg are the ones the sheet doubts
//   link:
//     baud: 115200           # 9600, 19200, 38400, 57600 or 115200
//     protocol: auto         # auto | binary | stock
//     heartbeat_ms: 200      # PING after this long without a frame sent
//     ack_timeout_ms: 100
//     max_retries: 3
//     silence_ms: 1000       # no frame for this long ends the session
//     reopen_max_ms: 250     # reconnect backoff cap (an open() a try)
//     telemetry_period_ms: 0 # 0: the firmware's (if the baud allows)
//   drive:
//     mode: mission          # idle | wander (IR avoidance) | mission (the
//                            # food-collection task, needs a map) |
//                            # explore (mapping an arena nobody drew:
//                            # explore_config.hpp); default mission when
//                            # the world has a map, else wander
//     cruise: 20             # wheel speed, pulses per 10 ms (~8 mm/s each)
//     turn: 12               # added/subtracted when avoiding
//     ir_threshold: 300      # proximity reading that counts as near
//     command_period_ms: 100 # robot time between SET_SPEED frames
//   status:
//     every_s: 10            # plain status line period (robot time)
//   navigation:
//     mode: localise         # dead-reckoning | map-only | localise |
//                            # baseline-2016 (default: localise when the
//                            # world has a map, else dead-reckoning)
//     start: known           # known (the world's start pose) | unknown
//                            # (global localisation over free space)
//     world: PATH            # the world whose map, start and nest are used
//                            # (set by khepd run from --sim/--world)
//     map: PATH              # a map_server YAML (a map khepd built, OUT/map.yaml)
//                            # used in place of the world's map; the world
//                            # still gives the start, nest and lamps
//                            # (map_file.hpp; khepd run --map). Relative to
//                            # the working directory, as world is
//     map_stored: "..."      # written by khepd into the log's copy: the map's
//                            # cells, or its digest (map_file.hpp); not for
//                            # hand editing
//     filter_seed: 1         # the localiser's PRNG seed
//     map_resolution_mm: 5   # the occupancy grid khepd builds
//     baseline_map_period_s: 10  # baseline-2016: AMCL takes the built map
//                            # this often (and restarts around its estimate,
//                            # as ROS amcl does on a new map)
//   planning:
//     coastal: false         # coastal navigation (host/planning/coastal.hpp):
//                            # routes keep the pose spread the odometry
//                            # accumulates on open floor within a budget,
//                            # along the walls where a crossing would not
//     coastal_budget_mm: 40  # position standard deviation a leg may reach
//     coastal_nest_budget_mm: 25  # the same on the leg to the nest
//   ir_model:                # the localiser's IR sensor model and a
//                            # calibration (ir_model_config.hpp)
//   lamp_model:              # found lamps as landmarks for the localiser
//                            # (lamp_model_config.hpp)
//   explore:                 # exploration for mapping, --task explore
//                            # (explore_config.hpp)
//
// A world file (tools/sim/worlds/*.yaml) contributes robot.wheel_base (m)
// and robot.mm_per_pulse; the config file's robot section wins over it.
#ifndef KHEP_HOST_APP_KHEPD_CONFIG_HPP_
#define KHEP_HOST_APP_KHEPD_CONFIG_HPP_

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "khep/app/explore_config.hpp"
#include "khep/app/ir_model_config.hpp"
#include "khep/app/lamp_model_config.hpp"
#include "khep/link/link.hpp"

namespace khep::app {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// kCalibrate: the IR calibration routine of `khepd calibrate` (ir_calibrate.hpp);
// kExplore: exploration for mapping (control/explorer.hpp).
enum class DriveMode { kIdle, kWander, kMission, kCalibrate, kExplore };

// Where the pose khepd decides with comes from (and who builds a map).
enum class NavMode {
  kDeadReckoning,  // host odometry from the start pose; the grid is mapped from it
  kMapOnly,        // as localise while running; the map is built from the
                   // simulator's true poses after the run (tests the mapper)
  kLocalise,       // the localiser on the world's known map
  kBaseline2016,   // the localiser on the map being built from its own poses
  kSlam,           // pose and map estimated jointly (host/slam), no known map
};
enum class StartKind { kKnown, kUnknown };
enum class IrGeometry { kWebots, kPlayer };

// "dead-reckoning" ... and back; std::nullopt for anything else.
std::optional<NavMode> ParseNavMode(const std::string& s);
const char* NavModeName(NavMode m);
// The names ParseNavMode takes, for messages: "dead-reckoning, ... or slam".
const char* NavModeChoices();
std::optional<StartKind> ParseStartKind(const std::string& s);
const char* StartKindName(StartKind s);
std::optional<DriveMode> ParseDriveMode(const std::string& s);
const char* DriveModeName(DriveMode m);

struct Config {
  // robot
  uint32_t wheel_base_um = 0;  // 0 until resolved: then khep/robot.h
  uint32_t pulse_nm = 0;
  std::string robot_source = "khep/robot.h";  // where the constants came from
  IrGeometry ir_geometry = IrGeometry::kWebots;
  // link
  int baud = 115200;
  link::Protocol protocol = link::Protocol::kAuto;
  int heartbeat_ms = 200;
  int ack_timeout_ms = 100;
  int max_retries = 3;
  int silence_ms = 1000;
  int reopen_max_ms = 250;
  int telemetry_period_ms = 0;
  // drive
  DriveMode drive_mode = DriveMode::kWander;
  int cruise = 20;
  int turn = 12;
  int ir_threshold = 300;
  int command_period_ms = 100;
  // status
  int status_every_s = 10;
  // navigation
  NavMode nav_mode = NavMode::kDeadReckoning;
  StartKind start = StartKind::kKnown;
  std::string world_path;  // empty: no world (no map, start at the origin)
  // The map in place of the world's (map_file.hpp); empty: the world's.
  // map_stored: what the log keeps of it (StoredMapText), set by khepd run.
  std::string map_path;
  std::string map_stored;
  uint64_t filter_seed = 1;
  int map_resolution_mm = 5;
  int baseline_map_period_s = 10;
  int slam_particles = 100;  // --mode slam: particles, each with its own map
  // --mode slam --task mission: the most robot time mapping may take before
  // the mission starts on the map built so far (--map-time); mapping ends
  // sooner when the explorer finds nothing left to explore.
  int slam_map_time_s = 300;
  bool coastal = false;
  int coastal_budget_mm = 40;
  int coastal_nest_budget_mm = 25;
  // The IR sensors as the localiser models them (ir_model_config.hpp).
  IrModelConfig ir_model;
  // The found lamps as the localiser's landmarks (lamp_model_config.hpp).
  LampModelConfig lamp_model;
  // Exploration for mapping, --task explore (explore_config.hpp).
  ExploreConfig explore;
  // Set when a config file gave drive.mode / navigation.mode (so khepd run
  // knows whether to pick the defaults that depend on the world). Not in
  // ToYaml: a stored config always holds the resolved values.
  bool drive_mode_set = false;
  bool nav_mode_set = false;

  // The effective configuration as a config file (stored in the .klog, so
  // a replay can rebuild the same pipeline).
  std::string ToYaml() const;
};

// Applies the config file at path onto *c. Throws ConfigError.
void LoadConfigFile(const std::string& path, Config* c);
// Same from YAML text (the copy kept in a .klog); name is used in errors.
void LoadConfigText(const std::string& text, const std::string& name, Config* c);
// Fills unset robot constants from khep/robot.h.
void ResolveDefaults(Config* c);

// A world given by name ("iar2016") or path. Returns the file, or throws
// ConfigError listing where it looked and which worlds exist.
std::string ResolveWorld(const std::string& name_or_path);

// "60s", "60", "1.5m", "500ms", "2h" -> milliseconds. Throws ConfigError
// naming what (the option) when s is not a positive duration.
uint64_t ParseDurationMs(const std::string& s, const std::string& what = "--duration");

// --map-time: "300s", "5m", "1h" -> whole seconds, 1 s to kMaxSlamMapTimeS.
// The unit is required (a bare number is refused, as is 0, a negative, a
// fraction of a second or more than the maximum). Throws ConfigError naming
// what and the units.
inline constexpr int kMaxSlamMapTimeS = 24 * 3600;
int ParseMapTimeS(const std::string& s, const std::string& what = "--map-time");

}  // namespace khep::app

#endif  // KHEP_HOST_APP_KHEPD_CONFIG_HPP_
