// khepd: the host daemon for the Khepera II (DESIGN.md 6). Command line
// only; the subcommands are in commands.cpp (`khepd run`: the simulator
// launcher in sim_process.cpp, the event loop in run_loop.cpp, the report
// in run_report.cpp). Exit codes: 0 ok, 2 usage or configuration error,
// 1 runtime failure; no exception leaves main (KhepdMain's callers below).
#include <CLI/CLI.hpp>
#include <iostream>
#include <new>

#include "khep/app/commands.hpp"
#include "khep/app/khepd_config.hpp"
#include "khep/mapping/map_io.hpp"

namespace {

// What --help says about damaged logs, for replay, log info and log export.
constexpr const char* kDamageFooter =
    "A damaged log (a torn tail, corrupt records, two logs concatenated): every whole record is "
    "read and the outputs are written from them; each stretch skipped is reported on stderr "
    "(what, at which byte, how many records and bytes) and the exit status is 1 unless "
    "--allow-damage.";

int KhepdMain(int argc, char** argv) {
  using namespace khep::app;
  CLI::App app{
      "khepd: the Khepera II host daemon (serial link, log, replay, localisation, mapping, the "
      "food mission)"};
  app.require_subcommand(1);

  RunOptions run;
  CLI::App* run_cmd = app.add_subcommand(
      "run", "Talk to a robot (or to khep-sim) and record everything in a .klog");
  run_cmd->footer(
      "Keys: when stdin is a terminal, the space bar means \"food here\": while driving, the "
      "mission picks up food at the robot's position. Each press is logged and replayed.\n"
      "View: --view 8080 serves http://127.0.0.1:8080/?token=... (the map, particles, estimate "
      "and its 95 % ellipse, path, frontiers, food, nest, IR beams, state, link health, CPU; "
      "the true pose with --sim) with the buttons Food here, Pause, Resume (logged and "
      "replayed as keys) and Stop wheels (ends the run as ^C does).");
  CLI::Option* port = run_cmd->add_option("--port", run.port, "Serial port, e.g. /dev/ttyUSB0");
  CLI::Option* sim = run_cmd->add_option(
      "--sim", run.sim_world,
      "Start khep-sim on a pseudo-terminal and connect to it (WORLD: a name such "
      "as iar2016, or a world file; default iar2016)");
  sim->expected(0, 1);
  port->excludes(sim);
  int baud = 0;
  CLI::Option* baud_opt =
      run_cmd->add_option("--baud", baud, "9600, 19200, 38400, 57600 or 115200");
  std::string protocol;
  CLI::Option* proto_opt = run_cmd->add_option(
      "--protocol", protocol, "auto (binary HELLO, then stock B), binary or stock");
  run_cmd->add_option("--world", run.world, "World file or name, for the robot constants");
  run_cmd->add_option("--config", run.config, "khepd configuration YAML");
  run_cmd->add_option("--out", run.out, "Output folder (default khepd-run-<date>-<time>)");
  run_cmd->add_option("--duration", run.duration,
                      "Stop after this much robot time (600, 600s, 10m, 500ms, 1h; sim time "
                      "with --sim)");
  run_cmd->add_option("--wall-limit", run.wall_limit, "Give up (exit 1) after this much host time");
  CLI::Option* fast = run_cmd->add_flag("--fast", run.fast, "Simulator: run faster than real time");
  uint64_t seed = 0;
  CLI::Option* seed_opt = run_cmd->add_option("--seed", seed, "Simulator: random seed");
  std::string mode, start, task;
  CLI::Option* mode_opt = run_cmd->add_option(
      "--mode", mode,
      "Navigation: dead-reckoning, map-only (mapping from the simulator's true poses, --sim "
      "only), localise (the localiser on the known map; default with a map) or "
      "baseline-2016 (the localiser on the map it builds itself) or slam (pose and map "
      "estimated jointly, no known map; experimental: see host/slam/README.md)");
  CLI::Option* start_opt = run_cmd->add_option(
      "--start", start, "known (the world's start pose, default) or unknown (global localisation)");
  CLI::Option* task_opt = run_cmd->add_option(
      "--task", task,
      "mission (food collection; default with a map), explore (map an arena nobody drew: "
      "walls first, then frontiers; ends when nothing is left to explore, wheels stopped; "
      "config section explore:), wander (IR avoidance; default without a map) or idle");
  CLI::Option* kidnap_opt =
      run_cmd->add_option("--kidnap", run.kidnaps,
                          "Simulator: teleport the robot at sim time T, T:X,Y,THETA or T:random "
                          "(khep-sim draws a place; repeatable)");
  CLI::Option* dead_opt = run_cmd->add_option("--dead-sensor", run.dead_sensors,
                                              "Simulator: IR sensor K reads 0 (repeatable)");
  CLI::Option* stuck_opt = run_cmd->add_option("--stuck-sensor", run.stuck_sensors,
                                               "Simulator: IR sensor K reads 1023 (repeatable)");
  CLI::Option* faults_opt = run_cmd->add_option(
      "--link-faults", run.link_faults,
      "Simulator: faults on its serial link, e.g. drop=0.001,flip=1e-5,silent=3s@60s,"
      "replug=2s@120s (khep-sim --help; tools/sim/README.md)");
  CLI::Option* sim_robot_opt = run_cmd->add_option(
      "--sim-robot", run.sim_robot,
      "Simulator: the robot it simulates, from a robot file (e.g. tools/sim/robots/curve2.yaml; "
      "khep-sim --robot): a robot unlike khepd's model. khepd passes it on and never reads it: "
      "its own model is its configuration");
  CLI::Option* ir_cal_opt = run_cmd->add_option(
      "--ir-calibration", run.ir_calibration,
      "Each IR sensor's floor, gain and curve shape from FILE (written by khepd calibrate), in "
      "place of the on-line estimates' starting values; a bad file is exit 2, nothing run");
  CLI::Option* map_opt = run_cmd->add_option(
      "--map", run.map,
      "Localise and run the mission on this map_server YAML (e.g. the map.yaml an earlier run "
      "built, --mode map-only) in place of the world's map; the world still gives the start "
      "pose, the nest and the lamps, and --sim still simulates the world's arena. The map is "
      "stored in the log (a big one by its digest), so a replay needs no --map");
  CLI::Option* map_time_opt = run_cmd->add_option(
      "--map-time", run.map_time,
      "--mode slam --task mission: map for at most this much robot time, with its unit (300s, "
      "5m, 1h; 1s to 24h; default 5m, config navigation.slam_map_time_s), or until the "
      "explorer finds nothing left; then the wheels stop, the map is frozen as "
      "OUT/slam_map.yaml and the mission runs on it");
  sim_robot_opt->needs(sim);
  faults_opt->needs(sim);
  fast->needs(sim);
  seed_opt->needs(sim);
  kidnap_opt->needs(sim);
  dead_opt->needs(sim);
  stuck_opt->needs(sim);
  CLI::Option* resume_opt = run_cmd->add_option(
      "--resume", run.resume,
      "Continue the killed run in DIR: its log is replayed (map, pose estimate, food, mission "
      "time), then the run goes on live, appended to DIR/khepd.klog; with --sim the simulator "
      "starts at the robot's last true pose. --duration is the mission's total");
  for (CLI::Option* x : {run_cmd->get_option("--out"), run_cmd->get_option("--config"),
                         run_cmd->get_option("--world"), mode_opt, start_opt, task_opt, kidnap_opt,
                         proto_opt, baud_opt, ir_cal_opt, map_opt, map_time_opt}) {
    resume_opt->excludes(x);
  }
  CLI::Option* view_opt = run_cmd->add_option(
      "--view", run.view,
      "Serve the live web view on [ADDR:]PORT (default address 127.0.0.1; port 0: any free "
      "port); khepd prints the page's address, with its token");
  run_cmd
      ->add_option("--view-token", run.view_token,
                   "The view's secret (8+ characters of A-Z a-z 0-9 - _ . ~): controls always "
                   "need it, and a non-loopback ADDR needs it given (default: a random one)")
      ->needs(view_opt);
  run_cmd
      ->add_option("--status", run.status,
                   "Status output: auto (a live line on a terminal, else plain "
                   "lines), line, plain or off")
      ->check(CLI::IsMember({"auto", "line", "plain", "off"}));

  RunOptions cal;
  cal.calibrate = true;
  CLI::App* cal_cmd = app.add_subcommand(
      "calibrate",
      "Measure each IR sensor's floor, gain and curve shape against the known map, for khepd "
      "run --ir-calibration");
  cal_cmd->footer(
      "Put the robot at the world's start pose (as for khepd run; every expected range comes "
      "from it and the odometry), within 0.5 m of a wall, with 10 mm or more to turn in. The "
      "robot turns to the nearest wall, drives up to 10 mm from it and sweeps (half a turn "
      "left, a whole turn right, back, in 5 degree steps held 200 ms), then backs off and "
      "sweeps again at 25 and 45 mm: about 3 minutes of robot time at 8-24 mm/s. Every "
      "expected reading comes from the dead-reckoned pose: wheel slip biases the gains and the "
      "curve shape more than the floors. The fit (floor in counts, gain, curve exponent per "
      "sensor) is written atomically to --save (default OUT/ir_calibration.yaml), with the "
      "run's log and outputs in OUT as for khepd run; it is written only if the routine ended.\n"
      "Tested on khep-sim only: no real Khepera II was at hand. On a robot, --port runs the "
      "same code; check the first sweep from a safe distance (^C stops the wheels).");
  CLI::Option* cal_port = cal_cmd->add_option("--port", cal.port, "Serial port, e.g. /dev/ttyUSB0");
  CLI::Option* cal_sim =
      cal_cmd->add_option("--sim", cal.sim_world,
                          "Calibrate khep-sim's robot (WORLD as for khepd run; default iar2016)");
  cal_sim->expected(0, 1);
  cal_port->excludes(cal_sim);
  cal_cmd->add_option("--world", cal.world, "World file or name: the arena, its map and start");
  cal_cmd->add_option("--config", cal.config,
                      "khepd configuration YAML (ir_model: the cone and curve the fit is against)");
  cal_cmd->add_option("--out", cal.out, "Output folder (default khepd-run-<date>-<time>)");
  cal_cmd->add_option("--save", cal.calibration_out,
                      "The calibration file to write (default OUT/ir_calibration.yaml)");
  cal_cmd->add_option("--wall-limit", cal.wall_limit, "Give up (exit 1) after this much host time");
  cal_cmd->add_option(
      "--duration", cal.duration,
      "Give up after this much robot time (default 10m; the routine takes about 3m)");
  cal_cmd->add_flag("--fast", cal.fast, "Simulator: run faster than real time")->needs(cal_sim);
  uint64_t cal_seed = 0;
  CLI::Option* cal_seed_opt =
      cal_cmd->add_option("--seed", cal_seed, "Simulator: random seed")->needs(cal_sim);
  cal_cmd
      ->add_option("--sim-robot", cal.sim_robot,
                   "Simulator: the robot it simulates (a robot file, as for khepd run)")
      ->needs(cal_sim);
  int cal_baud = 0;
  CLI::Option* cal_baud_opt =
      cal_cmd->add_option("--baud", cal_baud, "9600, 19200, 38400, 57600 or 115200");
  cal_cmd->add_option("--status", cal.status, "auto, line, plain or off")
      ->check(CLI::IsMember({"auto", "line", "plain", "off"}));

  ReplayOptions replay;
  CLI::App* replay_cmd =
      app.add_subcommand("replay", "Feed a .klog through the pipeline as fast as possible");
  replay_cmd->add_option("LOG", replay.log, "The .klog")->required();
  replay_cmd->add_option("--out", replay.out,
                         "Write trajectory_*.tum, estimate.csv, the map and pipeline.txt here");
  replay_cmd->add_option("--truth", replay.truth,
                         "map-only logs: the true poses (default sim/trajectory.tum beside LOG)");
  replay_cmd->add_option("--config", replay.config, "Override the configuration stored in the log");
  replay_cmd->add_flag("--quiet", replay.quiet,
                       "Print nothing on stdout (errors and log damage still go to stderr)");
  replay_cmd->add_flag("--allow-damage", replay.allow_damage,
                       "Exit 0 for a damaged log (the damage is reported all the same)");
  replay_cmd->footer(kDamageFooter);

  ViewCommandOptions viewc;
  CLI::App* view_cmd = app.add_subcommand(
      "view", "Replay a .klog on the web view, with a time slider and play speed");
  view_cmd->add_option("LOG", viewc.log, "The .klog")->required();
  view_cmd->add_option("--view", viewc.view,
                       "Serve on [ADDR:]PORT (default 0: 127.0.0.1, any free port)");
  view_cmd->add_option("--view-token", viewc.view_token,
                       "The view's secret (needed with a non-loopback ADDR; default: random)");
  view_cmd->add_option("--speed", viewc.speed,
                       "Play speed to start with (x robot time, 0.05 to 200)");
  view_cmd->add_option("--truth", viewc.truth,
                       "The simulator's true track (default sim/trajectory.tum beside LOG)");
  view_cmd->add_option("--config", viewc.config, "Override the configuration stored in the log");
  view_cmd->footer(
      "khepd prints the page's address; ^C ends. Seeking back replays from the start of the log "
      "(as fast as the host allows), so the page shows what the run saw at that time.");

  CLI::App* log_cmd = app.add_subcommand("log", "Inspect or export a .klog");
  log_cmd->require_subcommand(1);
  std::string info_log;
  bool info_allow_damage = false;
  CLI::App* info_cmd =
      log_cmd->add_subcommand("info", "Frame counts by message, telemetry rate, errors, duration");
  info_cmd->add_option("LOG", info_log, "The .klog")->required();
  info_cmd->add_flag("--allow-damage", info_allow_damage,
                     "Exit 0 for a damaged log (the damage is reported all the same)");
  info_cmd->footer(kDamageFooter);
  ExportOptions exp;
  CLI::App* export_cmd = log_cmd->add_subcommand(
      "export",
      "Telemetry as CSV (--csv), the pose track as TUM (--tum), or the replayed run as MCAP "
      "for Foxglove / Lichtblick (--mcap)");
  export_cmd->add_option("LOG", exp.log, "The .klog")->required();
  export_cmd->add_flag("--csv", exp.csv, "Every TELEMETRY as a CSV row");
  export_cmd->add_flag("--tum", exp.tum, "The pose track, TUM format");
  export_cmd->add_option("--source", exp.source,
                         "--tum: firmware (the firmware's pose) or host (dead reckoning)");
  export_cmd->add_option("-o,--output", exp.output, "Output file (default stdout)");
  export_cmd->add_flag("--allow-damage", exp.allow_damage,
                       "Exit 0 for a damaged log (the damage is reported all the same)");
  export_cmd->add_option("--mcap", exp.mcap,
                         "Replay LOG through the pipeline (as khepd replay does) into this MCAP "
                         "file, written atomically: maps, poses, particles, path, IR beams, "
                         "food, nest and events in the Foxglove schemas (JSON)");
  export_cmd->add_option("--config", exp.config,
                         "--mcap: a configuration file applied over the one stored in LOG");
  export_cmd->add_option("--truth", exp.truth,
                         "--mcap: the simulator's true track, TUM (default: sim/trajectory.tum "
                         "beside LOG, when there) for /truth");
  export_cmd->add_option("--scene-hz", exp.scene_hz,
                         "--mcap: /scene messages per second of mission time (default 10; "
                         "poses come with every TELEMETRY)");
  export_cmd->add_option("--particles-hz", exp.particles_hz,
                         "--mcap: /particles messages per second of mission time, at most "
                         "--scene-hz (default 5)");
  export_cmd->add_option("--map-period", exp.map_period_s,
                         "--mcap: the built map at most every S seconds of mission time, when it "
                         "changed (default 1)");
  export_cmd->add_option("--particles", exp.particles,
                         "--mcap: particles per /particles message, a fixed-stride subsample "
                         "(default 300; 0: none)");
  export_cmd->add_flag("--quiet", exp.quiet, "--mcap: no progress lines and no closing line");
  export_cmd->footer(std::string(kDamageFooter) +
                     "\n\n--mcap topics, times (mission time, ns) and frames: "
                     "host/app/OUTPUTS.md (\"MCAP export\").");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  if (run_cmd->parsed()) {
    run.sim = sim->count() > 0;
    if (!run.sim && run.port.empty()) {
      std::cerr << "khepd run: give --port DEV or --sim [WORLD] (see khepd run --help)\n";
      return kExitUsage;
    }
    if (baud_opt->count()) run.baud = baud;
    if (proto_opt->count()) run.protocol = protocol;
    if (seed_opt->count()) run.seed = seed;
    if (mode_opt->count()) run.mode = mode;
    if (start_opt->count()) run.start = start;
    if (task_opt->count()) run.task = task;
    return RunCommand(run);
  }
  if (cal_cmd->parsed()) {
    cal.sim = cal_sim->count() > 0;
    if (!cal.sim && cal.port.empty()) {
      std::cerr << "khepd calibrate: give --port DEV or --sim [WORLD] (see khepd calibrate "
                   "--help)\n";
      return kExitUsage;
    }
    if (!cal.sim && cal.world.empty()) {
      std::cerr << "khepd calibrate: --port needs --world W (the arena's map and start pose)\n";
      return kExitUsage;
    }
    if (cal_baud_opt->count()) cal.baud = cal_baud;
    if (cal_seed_opt->count()) cal.seed = cal_seed;
    if (cal.duration.empty()) cal.duration = "10m";
    return RunCommand(cal);
  }
  if (replay_cmd->parsed()) return ReplayCommand(replay);
  if (view_cmd->parsed()) return ViewCommand(viewc);
  if (info_cmd->parsed()) return LogInfoCommand(info_log, info_allow_damage);
  if (export_cmd->parsed()) return LogExportCommand(exp);
  std::cerr << app.help();
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace khep::app;
  // The subcommands report what they expect; whatever else is thrown ends
  // here, named, with the documented exit code (a run's wheels are stopped
  // before RunCommand lets anything through).
  try {
    return KhepdMain(argc, argv);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  } catch (const khep::mapping::MapError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::bad_alloc&) {
    std::cerr << "khepd: out of memory\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "khepd: failed: " << e.what() << "\n";
    return kExitFailure;
  } catch (...) {
    std::cerr << "khepd: failed: an unknown exception\n";
    return kExitFailure;
  }
}
