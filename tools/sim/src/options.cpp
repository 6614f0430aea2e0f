#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <ostream>

#include "khep/sim/runner.hpp"

namespace khep::sim {

bool ParseKidnap(const std::string& s, Kidnap* k) {
  double t, x, y, th;
  char tail;
  char word[8];
  if (std::sscanf(s.c_str(), "%lf:%7[a-z]%c", &t, word, &tail) == 2 &&
      std::string(word) == "random") {
    if (!(t >= 0) || !std::isfinite(t)) return false;
    k->t_s = t;
    k->random = true;
    return true;
  }
  if (std::sscanf(s.c_str(), "%lf:%lf,%lf,%lf%c", &t, &x, &y, &th, &tail) != 4) return false;
  if (t < 0) return false;
  k->t_s = t;
  k->to = Pose2{x, y, th};
  return true;
}

std::optional<int> ParseOptions(int argc, char** argv, Options* o, std::ostream& out,
                                std::ostream& err) {
  CLI::App app{
      "khep-sim: a simulated Khepera II on a pseudo-terminal, running the real firmware core.\n"
      "Exit codes: 0 done (--duration or SIGINT/SIGTERM), 1 run-time failure, 2 bad\n"
      "option or world (nothing started).",
      "khep-sim"};
  std::string protocol = "binary";
  std::vector<std::string> kidnaps;
  uint64_t seed = 0;
  app.add_option("--world", o->world_path,
                 "World YAML (e.g. tools/sim/worlds/iar2016.yaml); required to run");
  app.add_option(
      "--robot", o->robot_path,
      "Robot YAML (e.g. tools/sim/robots/curve2.yaml): a simulated robot unlike the "
      "host's model (IR curve, cone, rays, gain spread, slip, wheel base) in place of "
      "the world's; its keys are the world's robot, noise (no seed), ir and ambient "
      "(tools/sim/README.md, \"Robot variants\"). Works with --print-world and --ir-table");
  app.add_option("--link", o->link_path, "Make PATH a symlink to the pty slave");
  app.add_option("--protocol", protocol, "binary (firmware core, default) or stock (K-Team ASCII)")
      ->check(CLI::IsMember({"binary", "stock"}));
  app.add_flag("--fast", o->fast,
               "Run as fast as the client keeps up (lockstep at each TELEMETRY / reply)");
  app.add_option("--fast-wait-ms", o->fast_wait_ms,
                 "Fast mode: wall ms to wait for a client reply after each TELEMETRY (default 5)")
      ->check(CLI::Range(0, 10000));
  app.add_option("--fast-start-wait-ms", o->fast_start_wait_ms,
                 "Fast mode: wall ms sim time waits at its start for the client's first byte "
                 "(default 2000)")
      ->check(CLI::Range(0, 600000));
  app.add_option("--baud", o->baud, "Line rate, 8N2 (default 115200)")
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200, 230400}));
  auto* seed_opt = app.add_option("--seed", seed, "Noise seed (default: the world's noise.seed)");
  app.add_option("--out", o->out_dir, "Write trajectory.tum, events.log, params.yaml into DIR");
  app.add_option(
      "--kidnap", kidnaps,
      "T:x,y,theta  teleport the robot at sim time T (repeatable); T:random: to a place\n"
      "drawn from --seed, reachable, 0.3 m or more away, any heading");
  app.add_option("--duration", o->duration_s, "Stop after this many sim seconds (default: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--dead-sensor", o->dead_sensors, "IR sensor K reads 0 (repeatable)")
      ->check(CLI::Range(0, kIrCount - 1));
  app.add_option("--stuck-sensor", o->stuck_sensors, "IR sensor K reads 1023 (repeatable)")
      ->check(CLI::Range(0, kIrCount - 1));
  app.add_option("--gt-period-ms", o->gt_period_ms, "Ground-truth pose period (default 10)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--physics-hz", o->physics_hz, "Physics rate, a multiple of 1000 (default 1000)")
      ->check(CLI::Range(1000, 100000));
  app.add_option("--image", o->image_path,
                 "Run this robot image (.s37) on the emulated CPU instead of the firmware core");
  std::string link_faults;
  auto* faults_opt = app.add_option(
      "--link-faults", link_faults,
      "Faults on the serial link, comma-separated, seeded from the run's seed "
      "(tools/sim/README.md, "
      "\"Link faults\"):\n"
      "  drop=P         each byte lost with probability P (both ways)\n"
      "  flip=P         each bit inverted with probability P (both ways)\n"
      "  garbage=NB/Ts  N random bytes every T towards the host (64B/10s), in place of the\n"
      "                 robot's; garbage=flood: only random bytes, as fast as the pty takes\n"
      "                 them (real time even with --fast)\n"
      "  silent=Ds@Ts   nothing reaches the host for D from sim time T (repeatable)\n"
      "  replug=Ds@Ts   the pty closed at T, a new one at the --link path after D (repeatable)\n"
      "  baud=R         the robot's UART at R bit/s while the pty is at --baud\n"
      "Times need a unit (s, ms). Example: drop=0.001,flip=1e-5,silent=3s@60s,replug=2s@120s");
  app.add_flag("-v,--verbose", o->verbose, "Print events (collisions, lamps, kidnaps) on stderr");
  app.add_flag("--ir-table", o->ir_table,
               "Print the IR model's raw values against the hardware sheet's white-wall table "
               "(with --seed; with --robot, that robot's model and curve) and exit; no world "
               "needed");
  app.add_option("--ir-robots", o->ir_table_robots,
                 "--ir-table: simulated robots for the spread columns (default 1000)")
      ->check(CLI::Range(1, 100000));
  app.add_flag("--print-world", o->print_world,
               "Print the --world file as loaded and checked (JSON: khep/world/world_json.hpp) "
               "and exit");
  app.add_option("--print-map", o->print_map,
                 "Print this map_server YAML (and its image) as loaded, as JSON, and exit; no "
                 "world needed");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    err << "khep-sim: " << e.what() << "\n"
        << "Run with --help for usage.\n";
    return 2;
  }
  if (o->world_path.empty() && !o->ir_table && o->print_map.empty()) {
    err << "khep-sim: --world is required\n"
        << "Run with --help for usage.\n";
    return 2;
  }
  o->protocol = protocol == "stock" ? Protocol::kStock : Protocol::kBinary;
  if (seed_opt->count() > 0) o->seed = seed;
  if (o->physics_hz % 1000 != 0) {
    err << "khep-sim: --physics-hz: must be a multiple of 1000\n";
    return 2;
  }
  if (faults_opt->count() > 0) {
    const std::string e = ParseLinkFaults(link_faults, &o->link_faults);
    if (!e.empty()) {
      err << "khep-sim: --link-faults '" << link_faults << "': " << e << "\n";
      return 2;
    }
  }
  for (const std::string& s : kidnaps) {
    Kidnap k;
    if (!ParseKidnap(s, &k)) {
      err << "khep-sim: --kidnap '" << s << "': expected T:x,y,theta or T:random\n";
      return 2;
    }
    o->kidnaps.push_back(k);
  }
  return std::nullopt;
}

}  // namespace khep::sim
