#include "khep/app/commands.hpp"

#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "khep/io/atomic_file.hpp"
#include "khep/log/export.hpp"
#include "khep/app/khepd_config.hpp"
#include "khep/log/input_record.hpp"
#include "khep/app/key_input.hpp"
#include "khep/log/klog.hpp"
#include "khep/log/log_summary.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/mapping/png_render.hpp"
#include "khep/app/replay.hpp"
#include "khep/log/replay_link.hpp"
#include "khep/app/rtt_window.hpp"
#include "khep/link/serial_link.hpp"
#include "khep/app/sim_process.hpp"
#include "khep/app/sim_truth.hpp"
#include "khep/app/world_info.hpp"

namespace khep::app {
namespace {

volatile sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int sig) { g_stop_signal = sig; }

void InstallSignals() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: poll() must return so the loop sees it
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

bool MakeDirs(const std::string& path, std::string* error) {
  std::string cur;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
      *error = "cannot create " + cur + ": " + std::strerror(errno);
      return false;
    }
  }
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    *error = path + " is not a directory";
    return false;
  }
  return true;
}

bool FileExists(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}

std::string DefaultOutDir() {
  char buf[64];
  std::time_t now = std::time(nullptr);
  std::strftime(buf, sizeof(buf), "khepd-run-%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

std::string StatusText(const Pipeline& p, const link::LinkStats& s, bool up) {
  std::ostringstream o;
  char b[96];
  std::snprintf(b, sizeof(b), "%.2f", p.mission_t_ms() / 1000.0);
  o << "t " << b << " s";
  const NavEstimate& e = p.estimate();
  std::snprintf(b, sizeof(b), "  pose %.1f,%.1f mm %.1f deg", e.x_m * 1e3, e.y_m * 1e3,
                e.theta_rad * 180.0 / 3.14159265358979323846);
  o << b;
  if (e.from_filter) {
    std::snprintf(b, sizeof(b), "  sd %.1f mm %.1f deg  n %u %s", e.sd_xy_m * 1e3,
                  e.sd_theta_rad * 180.0 / 3.14159265358979323846, e.particles,
                  e.confident ? "ok" : "LOW");
    o << b;
  } else {
    o << "  (odometry)";
  }
  if (const task::Mission* m = p.mission()) {
    o << "  " << task::ToString(m->state()) << " round " << m->counters().rounds << " food "
      << m->counters().food_delivered;
  }
  std::snprintf(b, sizeof(b), "%.1f", p.telemetry_rate_hz());
  o << "  " << b << " Hz  errors " << s.errors() << "  "
    << (up ? std::string("link ") + link::ProtocolName(p.protocol()) : std::string("link DOWN"));
  if (s.disconnects) o << " (reconnects " << s.disconnects << ")";
  return o.str();
}

// The per-TELEMETRY files: same headers in run and replay, so their bytes
// compare.
struct TrajectoryFiles {
  std::ofstream host;
  std::ofstream firmware;
  std::ofstream estimate;
  std::ofstream csv;
  bool Open(const std::string& dir, std::string* error) {
    host.open(dir + "/trajectory_host.tum", std::ios::trunc);
    firmware.open(dir + "/trajectory_firmware.tum", std::ios::trunc);
    estimate.open(dir + "/trajectory_estimate.tum", std::ios::trunc);
    csv.open(dir + "/estimate.csv", std::ios::trunc);
    if (!host || !firmware || !estimate || !csv) {
      *error = "cannot write trajectories in " + dir;
      return false;
    }
    host << "# khepd host dead reckoning, map frame (from the start pose), mission time: t x y z qx qy qz qw\n";
    firmware << "# khepd firmware pose (TELEMETRY), odometry frame, mission time: t x y z qx qy qz qw\n";
    estimate << "# khepd pose in use (localiser estimate or dead reckoning), map frame, mission time: t x y z qx qy qz qw\n";
    csv << "t_s,x_m,y_m,theta_rad,sd_xy_m,sd_theta_rad,particles,confident\n";
    return true;
  }
  void Attach(Pipeline* p) {
    p->set_trajectory_outputs(&host, &firmware);
    p->set_estimate_outputs(&estimate, &csv);
  }
  void Flush() {
    host.flush();
    firmware.flush();
    estimate.flush();
    csv.flush();
  }
};

bool WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::trunc);
  f << text;
  return static_cast<bool>(f);
}

// Config from the first kConfig record of a log, if any.
bool ConfigFromLog(log::KlogReader& reader, Config* c) {
  reader.Rewind();
  bool found = false;
  while (std::optional<link::Record> r = reader.Next()) {
    if (link::EventTypeOf(*r) == link::EventType::kConfig) {
      LoadConfigText(link::EventText(*r), reader.path() + " (stored config)", c);
      found = true;
      break;
    }
  }
  reader.Rewind();
  return found;
}

bool OpenLog(const std::string& path, log::KlogReader* reader) {
  std::string error;
  if (!reader->Open(path, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return false;
  }
  return true;
}

std::string AbsolutePath(const std::string& p) {
  char buf[PATH_MAX];
  if (realpath(p.c_str(), buf)) return buf;
  return p;
}

std::string DirName(const std::string& p) {
  size_t s = p.find_last_of('/');
  return s == std::string::npos ? std::string(".") : p.substr(0, s);
}

// The world a stored or resolved configuration names (no world: empty).
WorldInfo WorldFor(const Config& c) {
  return c.world_path.empty() ? WorldInfo() : LoadWorldInfo(c.world_path);
}

// map.yaml + map.pgm and map.png of the grid the pipeline built. False
// (nothing written) when it holds no observed cell.
bool WriteMapFiles(const std::string& dir, const Pipeline& p, std::string* error) {
  const mapping::OccupancyGrid* g = p.grid();
  if (!g || g->KnownBounds().empty()) return false;
  try {
    mapping::OccupancyGrid::ImageOptions opt;
    const mapping::MapImage img = g->ToMapImage(opt);
    mapping::SaveMapYaml(dir + "/map.yaml", img);
    std::vector<mapping::PngMark> marks;
    const WorldInfo& w = p.world();
    if (!w.path.empty()) {
      mapping::PngMark nest;
      nest.x_m = w.nest_x_m;
      nest.y_m = w.nest_y_m;
      nest.radius_px = 2;
      nest.r = 0;
      nest.g = 160;
      nest.b = 0;
      marks.push_back(nest);
    }
    for (const DropOffRecord& d : p.drop_offs()) {
      mapping::PngMark m;
      m.x_m = d.est_x_m;
      m.y_m = d.est_y_m;
      m.radius_px = 1;
      marks.push_back(m);
    }
    mapping::WriteMapPng(dir + "/map.png", img, marks, 2);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\u%04x", ch);
      o += b;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

std::string JsonNumber(double v, const char* fmt = "%.6f") {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

// summary.json "ir_health" (host/app/OUTPUTS.md).
std::string IrHealthJson(const IrHealthMonitor& h) {
  std::ostringstream js;
  uint32_t stuck = 0, dead = 0, rec = 0;
  for (int k = 0; k < kIrSensors; k++) {
    stuck += h.stuck_flags(k);
    dead += h.dead_flags(k);
    rec += h.recoveries(k);
  }
  js << "{\"stuck\": " << stuck << ", \"dead\": " << dead << ", \"recovered\": " << rec
     << ", \"ignored_at_end\": [";
  bool first = true;
  for (int k = 0; k < kIrSensors; k++) {
    if (!((h.ignored_mask() >> k) & 1u)) continue;
    js << (first ? "" : ", ") << k;
    first = false;
  }
  js << "], \"sensors\": [";
  for (int k = 0; k < kIrSensors; k++) {
    js << (k ? ", " : "") << "{\"stuck\": " << h.stuck_flags(k) << ", \"dead\": " << h.dead_flags(k)
       << ", \"recovered\": " << h.recoveries(k)
       << ", \"flagged_s\": " << JsonNumber(h.flagged_ms(k) / 1000.0, "%.3f") << "}";
  }
  js << "], \"events\": [";
  for (size_t i = 0; i < h.events().size(); i++) {
    const IrHealthEvent& e = h.events()[i];
    js << (i ? ", " : "") << "{\"t_s\": " << JsonNumber(e.t_ms / 1000.0, "%.3f")
       << ", \"sensor\": " << e.sensor << ", \"state\": " << JsonString(IrFaultName(e.fault))
       << ", \"value\": " << e.value_raw << "}";
  }
  js << "]}";
  return js.str();
}

// "K: V" from the first line of a simple YAML file that has key K.
std::optional<std::string> YamlScalar(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size() + 2, key + ": ") == 0) return line.substr(key.size() + 2);
  }
  return std::nullopt;
}

// "T:X,Y,TH" with numbers; the simulator checks the pose against its map.
bool ValidKidnap(const std::string& s) {
  double t, x, y, th;
  char tail;
  return std::sscanf(s.c_str(), "%lf:%lf,%lf,%lf%c", &t, &x, &y, &th, &tail) == 4 && t >= 0 &&
         std::isfinite(t) && std::isfinite(x) && std::isfinite(y) && std::isfinite(th);
}

// The run's navigation settings from the command line, the config file and
// the world. Throws ConfigError.
void ResolveNavigation(const RunOptions& o, const WorldInfo& world, Config* c) {
  if (o.mode) {
    std::optional<NavMode> m = ParseNavMode(*o.mode);
    if (!m) {
      throw ConfigError("--mode: expected dead-reckoning, map-only, localise or baseline-2016, got '" +
                        *o.mode + "'");
    }
    c->nav_mode = *m;
  } else if (!c->nav_mode_set) {
    c->nav_mode = world.has_map ? NavMode::kLocalise : NavMode::kDeadReckoning;
  }
  if (o.start) {
    std::optional<StartKind> k = ParseStartKind(*o.start);
    if (!k) throw ConfigError("--start: expected known or unknown, got '" + *o.start + "'");
    c->start = *k;
  }
  if (o.task) {
    std::optional<DriveMode> d = ParseDriveMode(*o.task);
    if (!d) throw ConfigError("--task: expected mission, wander or idle, got '" + *o.task + "'");
    c->drive_mode = *d;
  } else if (!c->drive_mode_set) {
    c->drive_mode = world.has_map ? DriveMode::kMission : DriveMode::kWander;
  }
  if (c->nav_mode == NavMode::kMapOnly && !o.sim) {
    throw ConfigError("--mode map-only maps from the simulator's true poses: it needs --sim");
  }
  for (int k : o.dead_sensors) {
    if (k < 0 || k > 7) throw ConfigError("--dead-sensor: " + std::to_string(k) + " is not an IR sensor (0..7)");
  }
  for (int k : o.stuck_sensors) {
    if (k < 0 || k > 7) throw ConfigError("--stuck-sensor: " + std::to_string(k) + " is not an IR sensor (0..7)");
  }
  for (const std::string& k : o.kidnaps) {
    if (!ValidKidnap(k)) throw ConfigError("--kidnap: '" + k + "' is not T:X,Y,THETA (seconds, metres, radians)");
  }
  c->world_path = world.path.empty() ? std::string() : AbsolutePath(world.path);
}

}  // namespace

int RunCommand(const RunOptions& o) {
  Config config;
  uint64_t duration_ms = 0;
  uint64_t wall_limit_ms = 0;
  std::string world_file;
  WorldInfo world;
  std::unique_ptr<Pipeline> pipeline_owner;
  try {
    if (!o.duration.empty()) duration_ms = ParseDurationMs(o.duration);
    if (!o.wall_limit.empty()) wall_limit_ms = ParseDurationMs(o.wall_limit, "--wall-limit");
    std::string world_name = o.sim && !o.sim_world.empty() ? o.sim_world : o.world;
    if (o.sim && world_name.empty()) world_name = "iar2016";
    if (!world_name.empty()) {
      world_file = ResolveWorld(world_name);
      LoadWorldRobot(world_file, &config);
      world = LoadWorldInfo(world_file);
    }
    if (!o.config.empty()) LoadConfigFile(o.config, &config);
    if (o.baud) {
      if (!io::IsSupportedBaud(*o.baud)) {
        throw ConfigError("--baud: " + std::to_string(*o.baud) +
                          " is not a Khepera II rate (9600, 19200, 38400, 57600, 115200)");
      }
      config.baud = *o.baud;
    }
    if (o.protocol) {
      std::optional<link::Protocol> p = link::ParseProtocol(*o.protocol);
      if (!p) throw ConfigError("--protocol: expected auto, binary or stock, got '" + *o.protocol + "'");
      config.protocol = *p;
    }
    ResolveDefaults(&config);
    ResolveNavigation(o, world, &config);
    // Built before anything starts, so a mode the world cannot serve is a
    // usage error with nothing left behind.
    pipeline_owner = std::make_unique<Pipeline>(config, world);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  Pipeline& pipeline = *pipeline_owner;

  std::string out = o.out.empty() ? DefaultOutDir() : o.out;
  std::string error;
  if (!MakeDirs(out, &error)) {
    std::cerr << "khepd: --out: " << error << "\n";
    return kExitUsage;
  }
  const std::string log_path = out + "/khepd.klog";
  if (FileExists(log_path)) {
    std::cerr << "khepd: --out: " << out
              << " already holds a khepd.klog (logs are never overwritten); choose another --out\n";
    return kExitUsage;
  }
  log::KlogWriter writer;
  if (!writer.Create(log_path, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return kExitFailure;
  }
  InstallSignals();

  // The simulator, when asked for, on its own pseudo-terminal.
  SimProcess sim;
  std::string port = o.port;
  if (o.sim) {
    std::string exe = SimProcess::Find();
    if (exe.empty()) {
      std::cerr << "khepd: khep-sim not found (build it, e.g. cmake --build build/host "
                   "--target khep-sim, or set KHEP_SIM to its path)\n";
      return kExitFailure;
    }
    port = out + "/sim.pty";
    std::vector<std::string> args = {"--world", world_file, "--link", port,
                                     "--out", out + "/sim"};
    if (o.fast) {
      args.push_back("--fast");
      if (config.drive_mode == DriveMode::kMission && config.protocol != link::Protocol::kStock) {
        // The mission answers every TELEMETRY, but planning and the
        // localiser take up to a few tens of ms now and then (khep-sim's
        // default wait is 5 ms): waiting for the answer keeps the run in
        // exact lockstep, so a seed reproduces its run. No cost otherwise.
        args.push_back("--fast-wait-ms");
        args.push_back("200");
      }
    }
    if (o.seed) {
      args.push_back("--seed");
      args.push_back(std::to_string(*o.seed));
    }
    for (const std::string& k : o.kidnaps) {
      args.push_back("--kidnap");
      args.push_back(k);
    }
    for (int k : o.dead_sensors) {
      args.push_back("--dead-sensor");
      args.push_back(std::to_string(k));
    }
    for (int k : o.stuck_sensors) {
      args.push_back("--stuck-sensor");
      args.push_back(std::to_string(k));
    }
    if (config.protocol == link::Protocol::kStock) {
      args.push_back("--protocol");
      args.push_back("stock");
    }
    args.push_back("--baud");  // the simulator paces its line at this rate
    args.push_back(std::to_string(config.baud));
    if (!sim.Start(exe, args, out + "/khep-sim.log", &error) ||
        !sim.WaitForPath(port, 10000, &error)) {
      std::cerr << "khepd: " << error << " (see " << out << "/khep-sim.log)\n";
      return kExitFailure;
    }
  }

  const uint64_t epoch_us = io::MonotonicUs();
  link::SerialLinkOptions lo;
  lo.port = port;
  lo.baud = config.baud;
  lo.protocol = config.protocol;
  lo.heartbeat_ms = config.heartbeat_ms;
  lo.ack_timeout_ms = config.ack_timeout_ms;
  lo.max_retries = config.max_retries;
  lo.silence_ms = config.silence_ms;
  lo.reopen_max_ms = config.reopen_max_ms;
  lo.telemetry_period_ms = static_cast<uint16_t>(config.telemetry_period_ms);
  link::SerialLink link(lo, &writer, epoch_us);
  writer.OnRecord(link::MakeTextEvent(link::EventType::kConfig, config.ToYaml()));
  io::IoError open_error = link.Open();
  if (!open_error.ok()) {
    std::cerr << "khepd: " << open_error.message << "\n";
    return kExitFailure;
  }

  TrajectoryFiles traj;
  if (!traj.Open(out, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return kExitFailure;
  }
  traj.Attach(&pipeline);

  const bool tty = o.status == "line" || (o.status == "auto" && isatty(STDOUT_FILENO));
  const bool plain = o.status == "plain" || (o.status == "auto" && !tty);
  std::cout << "khepd: " << (o.sim ? "simulator" : "port") << " " << port << ", "
            << config.baud << " baud, protocol " << link::ProtocolName(config.protocol)
            << ", mode " << NavModeName(config.nav_mode) << " (start "
            << StartKindName(config.start) << "), task " << DriveModeName(config.drive_mode)
            << ", output in " << out << "\n"
            << std::flush;

  std::vector<link::Message> commands;
  uint64_t next_plain_ms = 0;
  uint64_t last_line_us = 0;
  bool warned_silent = false;
  int exit_code = kExitOk;
  // One event from the link: through the pipeline, its commands out.
  size_t health_printed = 0;  // IR health events already printed
  auto on_event = [&](const link::LinkEvent& e) {
    commands.clear();
    pipeline.OnEvent(e, &commands);
    for (const link::Message& m : commands) link.Send(m);
    const std::vector<IrHealthEvent>& he = pipeline.ir_health().events();
    for (; health_printed < he.size(); health_printed++) {
      if (tty) std::cout << "\n";
      std::cout << "khepd: " << IrHealthEventText(he[health_printed]) << "\n" << std::flush;
    }
    if (!std::holds_alternative<link::Received>(e)) {
      if (tty) std::cout << "\n";
      std::cout << "khepd: " << link::ToString(e) << "\n" << std::flush;
    }
    const auto* up = std::get_if<link::SessionUp>(&e);
    if (up && up->protocol == link::Protocol::kBinary &&
        (up->info.wheel_base_um != config.wheel_base_um ||
         up->info.pulse_nm != config.pulse_nm)) {
      std::cout << "khepd: note: the firmware integrates with wheel_base " << up->info.wheel_base_um
                << " um, pulse " << up->info.pulse_nm << " nm; host dead reckoning uses "
                << config.wheel_base_um << " um, " << config.pulse_nm << " nm (from "
                << config.robot_source << ")\n";
    }
  };
  // The space bar on khepd's terminal: "food here" (stdin a tty only).
  TerminalKeys keys;
  if (keys.Start(STDIN_FILENO)) {
    std::cout << "khepd: press space for \"food here\"\n" << std::flush;
  }
  RttWindow rtt;
  for (;;) {
    if (g_stop_signal) {
      link.Note(std::string("stop requested by signal ") + std::to_string(g_stop_signal));
      break;
    }
    std::optional<link::LinkEvent> ev = link.Poll(50);
    if (link.AtEnd()) {
      std::cerr << "\nkhepd: " << link.error() << "\n";
      exit_code = kExitFailure;
      break;
    }
    if (ev) on_event(*ev);
    rtt.Observe(link.stats().rtt);
    for (char key : keys.Read()) {
      if (static_cast<uint8_t>(key) != log::kFoodKey) continue;
      // Events already queued were logged before the press: the pipeline
      // takes them first, so its order is the log's (Poll(0) reads
      // nothing new) and a replay gives the press at the same place.
      while (std::optional<link::LinkEvent> q = link.Poll(0)) on_event(*q);
      writer.OnRecord(log::MakeKeyRecord(log::kFoodKey, io::MonotonicUs() - epoch_us));
      pipeline.OnKeyPress();
      if (tty) std::cout << "\n";
      std::cout << "khepd: food key (space) at mission time "
                << JsonNumber(pipeline.mission_t_ms() / 1000.0, "%.2f") << " s\n"
                << std::flush;
    }
    uint64_t host_ms = (io::MonotonicUs() - epoch_us) / 1000u;
    if (!warned_silent && !pipeline.session_up() && link.stats().sessions == 0 &&
        host_ms > 3000) {
      std::cerr << "khepd: no answer on " << port
                << " yet (is the robot on, in a serial mode, at " << config.baud << " baud?)\n";
      warned_silent = true;
    }
    if (tty && io::MonotonicUs() - last_line_us > 250000) {
      last_line_us = io::MonotonicUs();
      std::cout << "\r\033[K" << StatusText(pipeline, link.stats(), link.session_up()) << std::flush;
    }
    if (plain && pipeline.mission_t_ms() >= next_plain_ms && pipeline.telemetry() > 0) {
      std::cout << StatusText(pipeline, link.stats(), link.session_up()) << "\n" << std::flush;
      next_plain_ms = pipeline.mission_t_ms() + static_cast<uint64_t>(config.status_every_s) * 1000u;
    }
    if (duration_ms && pipeline.mission_t_ms() >= duration_ms) {
      link.Note("duration reached");
      break;
    }
    if (wall_limit_ms && host_ms >= wall_limit_ms) {
      link.Note("wall-clock limit reached");
      std::cerr << "\nkhepd: --wall-limit reached before the run ended\n";
      exit_code = kExitFailure;
      break;
    }
    if (o.sim && !sim.Running()) {
      std::cerr << "\nkhepd: khep-sim ended (" << sim.how_it_ended() << "); see " << out
                << "/khep-sim.log\n";
      link.Note("khep-sim ended: " + sim.how_it_ended());
      exit_code = kExitFailure;
      break;
    }
  }
  keys.Stop();
  if (tty) std::cout << "\n";

  // Events already queued were logged: the pipeline takes them too, so a
  // replay (which stops at the kBegin mark) sees exactly what it saw.
  while (std::optional<link::LinkEvent> ev = link.Poll(0)) {
    commands.clear();
    pipeline.OnEvent(*ev, &commands);
  }
  link.MarkShutdown();
  const bool was_up = link.session_up();
  const bool stopped = link.StopWheels(1500);
  if (was_up && !stopped) {
    std::cerr << "khepd: WARNING: the wheel stop was not confirmed by the robot\n";
    if (exit_code == kExitOk) exit_code = kExitFailure;
  } else if (stopped) {
    std::cout << "khepd: wheels stopped ("
              << (link.protocol() == link::Protocol::kStock ? "D,0,0 answered" : "STOP acknowledged")
              << ")\n";
  }
  // The simulator flushes its ground truth when it ends: stop it before
  // reading sim/.
  if (o.sim) sim.Stop(5000);
  traj.Flush();
  writer.Close();

  // Map-only: the map from the true poses, now that they are on disk: the
  // log replayed through the same pipeline with the truth beside it (the
  // decisions, and so every other output, are the run's).
  TruthTrack truth;
  bool have_truth = false;
  if (config.nav_mode == NavMode::kMapOnly) {
    std::string terr;
    have_truth = truth.Load(out + "/sim/trajectory.tum", &terr) && !truth.empty();
    if (!have_truth) std::cerr << "khepd: no ground truth: " << terr << "\n";
  }
  std::unique_ptr<Pipeline> post;
  const Pipeline* mapper = &pipeline;
  if (config.nav_mode == NavMode::kMapOnly && have_truth) {
    log::KlogReader r;
    if (r.Open(log_path, &error)) {
      post = std::make_unique<Pipeline>(config, world);
      post->set_truth(&truth);
      ReplayLogInto(std::move(r), post.get());
      mapper = post.get();
    }
  }
  std::string map_error;
  const bool map_built = WriteMapFiles(out, *mapper, &map_error);
  if (!map_error.empty()) std::cerr << "khepd: map not saved: " << map_error << "\n";

  // Map-only: the post-pass is the run with its map (same decisions), so
  // its summary is the one a replay reproduces.
  const std::string pipe_text = mapper->Summary();
  WriteText(out + "/pipeline.txt", pipe_text);
  std::ostringstream summary;
  summary << "port: " << port << "\nbaud: " << config.baud
          << "\nprotocol: " << link::ProtocolName(link.protocol())
          << "\nrobot_constants_from: " << config.robot_source
          << "\nwheels_stopped: " << (stopped ? "yes" : "no") << "\n"
          << pipe_text << "link: " << link.stats().ToString() << "\n";
  log::KlogReader reader;
  if (reader.Open(log_path, &error)) {
    log::LogSummary ls = log::Summarise(reader);
    summary << "--- khepd log info\n" << log::FormatSummary(ls);
  }
  WriteText(out + "/summary.txt", summary.str());

  std::optional<std::string> seed_text;
  if (o.sim) seed_text = YamlScalar(out + "/sim/params.yaml", "seed");

  const task::Mission* mission = pipeline.mission();
  const int rounds = mission ? mission->counters().rounds : 0;
  const int delivered = mission ? mission->counters().food_delivered : 0;
  const double sim_s = static_cast<double>(pipeline.mission_t_ms()) / 1000.0;
  const double per_min = sim_s > 0 ? delivered / (sim_s / 60.0) : 0.0;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  const double cpu_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec +
                       ru.ru_stime.tv_usec * 1e-6;
  const link::LinkStats& ls = link.stats();
  std::ostringstream js;
  js << "{\"mode\": " << JsonString(NavModeName(config.nav_mode))
     << ", \"start\": " << JsonString(StartKindName(config.start))
     << ", \"task\": " << JsonString(DriveModeName(config.drive_mode))
     << ", \"world\": " << (world.path.empty() ? std::string("null") : JsonString(world.name))
     << ", \"seed\": " << (seed_text ? *seed_text : std::string("null"))
     << ", \"duration_s\": " << (duration_ms ? JsonNumber(duration_ms / 1000.0, "%.3f") : std::string("null"))
     << ", \"sim_time_s\": " << JsonNumber(sim_s, "%.3f")
     << ", \"cpu_s\": " << JsonNumber(cpu_s, "%.3f")
     << ", \"map_built\": " << (map_built ? "true" : "false")
     << ", \"rounds\": " << rounds << ", \"food_delivered\": " << delivered
     << ", \"food_per_minute\": " << JsonNumber(per_min, "%.4f") << ",\n \"dropoffs\": [";
  for (size_t i = 0; i < pipeline.drop_offs().size(); i++) {
    const DropOffRecord& d = pipeline.drop_offs()[i];
    js << (i ? ",\n   " : "\n   ") << "{\"t_s\": " << JsonNumber(d.t_ms / 1000.0, "%.3f")
       << ", \"round\": " << d.round << ", \"food\": " << d.food
       << ", \"est_x_m\": " << JsonNumber(d.est_x_m) << ", \"est_y_m\": " << JsonNumber(d.est_y_m)
       << ", \"est_nest_error_m\": " << JsonNumber(d.est_nest_distance_m) << "}";
  }
  js << "],\n \"nest\": {\"x_m\": " << JsonNumber(world.nest_x_m) << ", \"y_m\": "
     << JsonNumber(world.nest_y_m) << ", \"radius_m\": " << JsonNumber(world.nest_radius_m)
     << "},\n \"link\": {\"frames_rx\": " << ls.rx_frames << ", \"frames_tx\": " << ls.tx_frames
     << ", \"crc_errors\": " << ls.rx_bad_crc << ", \"drops\": " << ls.rx_seq_gaps
     << ", \"errors\": " << ls.errors()
     << ", \"rtt_ms_median\": "
     << (rtt.median_us() ? JsonNumber(*rtt.median_us() / 1000.0, "%.3f") : std::string("null"))
     << ", \"rtt_ms_mean\": " << JsonNumber(ls.rtt.mean_us() / 1000.0, "%.3f")
     << "},\n \"following_s\": [";
  for (size_t i = 0; i < pipeline.following().size(); i++) {
    const auto& iv = pipeline.following()[i];
    js << (i ? ", [" : "[") << JsonNumber(iv.first / 1000.0, "%.3f") << ", "
       << JsonNumber(iv.second / 1000.0, "%.3f") << "]";
  }
  js << "],\n \"ir_health\": " << IrHealthJson(pipeline.ir_health())
     << ",\n \"exit_code\": " << exit_code << "}\n";
  // A reader sees the old file or the whole new one.
  if (const io::IoError e = io::WriteFileAtomically(out + "/summary.json", js.str()); !e.ok()) {
    std::cerr << "khepd: summary not saved: " << e.message << "\n";
    if (exit_code == kExitOk) exit_code = kExitFailure;
  }

  std::cout << pipe_text;
  if (mission) {
    char b[256];
    std::snprintf(b, sizeof(b), "khepd: mission: %d rounds, %d food delivered, %.2f food per minute (%.1f s)\n",
                  rounds, delivered, per_min, sim_s);
    std::cout << b;
    for (size_t i = 0; i < pipeline.drop_offs().size(); i++) {
      const DropOffRecord& d = pipeline.drop_offs()[i];
      std::snprintf(b, sizeof(b),
                    "khepd: drop-off %zu: t %.2f s, round %d, %d food, estimated nest distance "
                    "%.1f mm\n",
                    i + 1, d.t_ms / 1000.0, d.round, d.food, d.est_nest_distance_m * 1e3);
      std::cout << b;
    }
  }
  std::cout << "khepd: outputs in " << out << ": khepd.klog, trajectory_host.tum, "
            << "trajectory_firmware.tum, trajectory_estimate.tum, estimate.csv, "
            << (map_built ? "map.yaml, map.pgm, map.png, " : "")
            << "pipeline.txt, summary.txt, summary.json" << (o.sim ? ", sim/" : "") << "\n";
  // khepd knows only its estimate; the truth is the scorer's (tools/eval).
  if (o.sim) std::cout << "khepd: true errors: tools/eval/khep-eval score " << out << "\n";
  return exit_code;
}

int ReplayCommand(const ReplayOptions& o) {
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  Config config;
  std::unique_ptr<Pipeline> pipeline;
  WorldInfo world;
  try {
    if (!ConfigFromLog(reader, &config)) {
      std::cerr << "khepd: " << o.log << " holds no configuration; using the defaults\n";
    }
    if (!o.config.empty()) LoadConfigFile(o.config, &config);
    ResolveDefaults(&config);
    world = WorldFor(config);
    pipeline = std::make_unique<Pipeline>(config, world);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  TruthTrack truth;
  if (config.nav_mode == NavMode::kMapOnly) {
    const std::string path = o.truth.empty() ? DirName(o.log) + "/sim/trajectory.tum" : o.truth;
    std::string terr;
    if (truth.Load(path, &terr)) {
      pipeline->set_truth(&truth);
    } else if (!o.quiet) {
      std::cerr << "khepd: map-only log without ground truth (" << terr << "): no map\n";
    }
  }
  TrajectoryFiles traj;
  std::string error;
  if (!o.out.empty()) {
    if (!MakeDirs(o.out, &error)) {
      std::cerr << "khepd: --out: " << error << "\n";
      return kExitUsage;
    }
    if (!traj.Open(o.out, &error)) {
      std::cerr << "khepd: " << error << "\n";
      return kExitFailure;
    }
    traj.Attach(pipeline.get());
  }
  log::KlogDamage damage;
  ReplayLogInto(std::move(reader), pipeline.get(), &damage);
  const std::string text = pipeline->Summary();
  if (!o.out.empty()) {
    traj.Flush();
    WriteText(o.out + "/pipeline.txt", text);
    std::string map_error;
    WriteMapFiles(o.out, *pipeline, &map_error);
    if (!map_error.empty()) std::cerr << "khepd: map not saved: " << map_error << "\n";
  }
  if (!o.quiet) {
    std::cout << text;
    if (damage.torn_tail_bytes || damage.corrupt_records) {
      std::cerr << "khepd: " << o.log << ": skipped a torn tail of " << damage.torn_tail_bytes
                << " bytes and " << damage.corrupt_records << " corrupt records\n";
    }
  }
  return kExitOk;
}

int LogInfoCommand(const std::string& path) {
  log::KlogReader reader;
  if (!OpenLog(path, &reader)) return kExitUsage;
  std::cout << log::FormatSummary(log::Summarise(reader));
  return kExitOk;
}

int LogExportCommand(const ExportOptions& o) {
  if (o.csv == o.tum) {
    std::cerr << "khepd: log export: give exactly one of --csv and --tum\n";
    return kExitUsage;
  }
  if (o.source != "firmware" && o.source != "host") {
    std::cerr << "khepd: log export: --source: expected firmware or host, got '" << o.source << "'\n";
    return kExitUsage;
  }
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!o.output.empty()) {
    file.open(o.output, std::ios::trunc);
    if (!file) {
      std::cerr << "khepd: cannot write " << o.output << "\n";
      return kExitFailure;
    }
    out = &file;
  }
  if (o.csv) {
    log::ExportTelemetryCsv(reader, *out);
  } else if (o.source == "firmware") {
    log::ExportFirmwareTum(reader, *out);
  } else {
    Config config;
    WorldInfo world;
    try {
      ConfigFromLog(reader, &config);
      ResolveDefaults(&config);
      // Only dead reckoning matters here: no localiser, no mission.
      config.nav_mode = NavMode::kDeadReckoning;
      config.start = StartKind::kKnown;
      config.drive_mode = DriveMode::kIdle;
      world = WorldFor(config);
    } catch (const ConfigError& e) {
      std::cerr << "khepd: " << e.what() << "\n";
      return kExitUsage;
    }
    Pipeline pipeline(config, world);
    pipeline.set_trajectory_outputs(out, nullptr);
    ReplayLogInto(std::move(reader), &pipeline);
  }
  out->flush();
  return *out ? kExitOk : kExitFailure;
}

}  // namespace khep::app
