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
  std::string link_faults;              // --link-faults SPEC (sim only), passed as is
};
// Resolves the configuration, starts khep-sim when asked (SimArguments),
// runs the event loop (RunEventLoop) and writes the outputs of
// host/app/OUTPUTS.md (the report: run_report.hpp).
int RunCommand(const RunOptions& o);

struct ReplayOptions {
  std::string log;
  std::string out;     // write trajectories, estimate, map and pipeline.txt here
  std::string truth;   // map-only: true poses (default: sim/trajectory.tum beside LOG)
  std::string config;  // applied over the configuration stored in the log
  bool quiet = false;  // no summary on stdout
};
int ReplayCommand(const ReplayOptions& o);

int LogInfoCommand(const std::string& log);

struct ExportOptions {
  std::string log;
  bool csv = false;
  bool tum = false;
  std::string output;               // file; empty: stdout
  std::string source = "firmware";  // --tum source: firmware | host
};
int LogExportCommand(const ExportOptions& o);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_COMMANDS_HPP_
