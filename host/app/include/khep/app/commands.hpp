// The khepd subcommands, as functions returning the process exit code:
// 0 ok, 2 usage or configuration error (the message names the file and
// field), 1 runtime failure. khepd_main.cpp parses the command line into
// these option structs.
#ifndef KHEP_HOST_APP_COMMANDS_HPP_
#define KHEP_HOST_APP_COMMANDS_HPP_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace khep::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

struct RunOptions {
  std::string port;                     // --port DEV
  bool sim = false;                     // --sim [WORLD]
  std::string sim_world;                // the WORLD after --sim, if any
  std::optional<int> baud;              // --baud
  std::optional<std::string> protocol;  // --protocol auto|binary|stock
  std::string world;                    // --world
  std::string config;                   // --config
  std::string out;                      // --out (default khepd-run-<time>)
  std::string duration;                 // --duration, mission (robot) time
  std::string wall_limit;               // --wall-limit, host time bound
  bool fast = false;                    // --fast (sim only)
  std::optional<uint64_t> seed;         // --seed (sim only)
  std::string status = "auto";          // --status auto|line|plain|off
  std::optional<std::string> mode;      // --mode dead-reckoning|map-only|localise|baseline-2016
  std::optional<std::string> start;     // --start known|unknown
  std::optional<std::string> task;      // --task mission|wander|idle
  std::vector<std::string> kidnaps;     // --kidnap T:X,Y,TH (sim only, repeatable)
  std::vector<int> dead_sensors;        // --dead-sensor K (sim only, repeatable)
  std::vector<int> stuck_sensors;       // --stuck-sensor K (sim only, repeatable)
  // --resume DIR: continue the killed run in DIR (its log replayed, then
  // live, appended to DIR/khepd.klog); --duration is then the mission's
  // total.
  std::string resume;
  std::string link_faults;     // --link-faults SPEC (sim only), passed as is
  std::string sim_robot;       // --sim-robot FILE (sim only): khep-sim's --robot, never read here
  std::string ir_calibration;  // --ir-calibration FILE: per-sensor IR response (khepd calibrate)
  std::string map;             // --map FILE: a map_server YAML in place of the world's map
  std::string map_time;        // --map-time T: slam mission's mapping budget, robot time
  // khepd calibrate: the IR calibration routine (ir_calibrate.hpp) in place
  // of the task, dead reckoning from the start pose; the fit is written to
  // calibration_out (default OUT/ir_calibration.yaml) when the routine ends.
  bool calibrate = false;
  std::string calibration_out;
  std::string view;        // --view [ADDR:]PORT: the web view (live_view.hpp); empty: none
  std::string view_token;  // --view-token SECRET
};
// Resolves the configuration, starts khep-sim when asked (SimArguments),
// runs the event loop (RunEventLoop) and writes the outputs of
// host/app/OUTPUTS.md (the report: run_report.hpp).
int RunCommand(const RunOptions& o);

struct ReplayOptions {
  std::string log;
  std::string out;            // write trajectories, estimate, map and pipeline.txt here
  std::string truth;          // map-only: true poses (default: sim/trajectory.tum beside LOG)
  std::string config;         // applied over the configuration stored in the log
  bool quiet = false;         // no summary on stdout
  bool allow_damage = false;  // a damaged log (reported all the same) exits 0
};
int ReplayCommand(const ReplayOptions& o);

// `khepd view LOG`: the log replayed at a pace through the pipeline and
// shown on the web view with a time slider and play speed (replay_view.hpp).
struct ViewCommandOptions {
  std::string log;
  std::string view = "0";  // [ADDR:]PORT; port 0: any free port
  std::string view_token;
  std::string truth;  // the true track (default sim/trajectory.tum beside LOG, if there)
  std::string config;
  double speed = 1;
};
int ViewCommand(const ViewCommandOptions& o);

// A damaged log (klog.hpp: torn tail, corrupt records, logs concatenated):
// replay, log info and log export read every whole record, write their
// outputs from them, print the same damage report on stderr and exit 1
// unless allow_damage.
int LogInfoCommand(const std::string& log, bool allow_damage = false);

struct ExportOptions {
  std::string log;
  bool csv = false;
  bool tum = false;
  std::string output;               // file; empty: stdout
  std::string source = "firmware";  // --tum source: firmware | host
  bool allow_damage = false;
  // --mcap OUT: the log replayed through the pipeline into an MCAP file
  // (mcap_export.hpp), written atomically. The options after it apply to it.
  std::string mcap;
  std::string config;        // --config, applied over the log's, as replay takes it
  std::string truth;         // --truth TUM (default: sim/trajectory.tum beside LOG, if there)
  double scene_hz = 10;      // --scene-hz
  double particles_hz = 5;   // --particles-hz
  double map_period_s = 1;   // --map-period
  uint32_t particles = 300;  // --particles
  bool quiet = false;        // --quiet: no progress, no closing line
};
int LogExportCommand(const ExportOptions& o);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_COMMANDS_HPP_
