#include "commands.hpp"

#include <signal.h>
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

#include "export.hpp"
#include "khepd_config.hpp"
#include "klog.hpp"
#include "log_summary.hpp"
#include "pipeline.hpp"
#include "replay_link.hpp"
#include "serial_link.hpp"
#include "sim_process.hpp"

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

std::string Mm(int32_t um) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.1f", um / 1000.0);
  return b;
}

std::string Deg(uint16_t h) {
  char b[32];
  double d = h * (360.0 / 65536.0);
  if (d > 180.0) d -= 360.0;
  std::snprintf(b, sizeof(b), "%.1f", d);
  return b;
}

std::string StatusText(const Pipeline& p, const link::LinkStats& s, bool up) {
  std::ostringstream o;
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", p.mission_t_ms() / 1000.0);
  PoseUm h = p.host_pose();
  o << "t " << b << " s  host " << Mm(h.x_um) << "," << Mm(h.y_um) << " mm "
    << Deg(h.heading) << " deg";
  if (p.firmware_pose_valid()) {
    PoseUm f = p.firmware_pose();
    o << "  fw " << Mm(f.x_um) << "," << Mm(f.y_um) << " mm " << Deg(f.heading) << " deg";
  }
  std::snprintf(b, sizeof(b), "%.1f", p.telemetry_rate_hz());
  o << "  " << b << " Hz  errors " << s.errors() << "  "
    << (up ? std::string("link ") + link::ProtocolName(p.protocol()) : std::string("link DOWN"));
  if (s.disconnects) o << " (reconnects " << s.disconnects << ")";
  return o.str();
}

// The TUM files: same header in run and replay, so their bytes compare.
struct TrajectoryFiles {
  std::ofstream host;
  std::ofstream firmware;
  bool Open(const std::string& dir, std::string* error) {
    host.open(dir + "/trajectory_host.tum", std::ios::trunc);
    firmware.open(dir + "/trajectory_firmware.tum", std::ios::trunc);
    if (!host || !firmware) {
      *error = "cannot write trajectories in " + dir;
      return false;
    }
    host << "# khepd host dead reckoning, odometry frame, mission time: t x y z qx qy qz qw\n";
    firmware << "# khepd firmware pose (TELEMETRY), odometry frame, mission time: t x y z qx qy qz qw\n";
    return true;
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

}  // namespace

int RunCommand(const RunOptions& o) {
  Config config;
  uint64_t duration_ms = 0;
  uint64_t wall_limit_ms = 0;
  std::string world_file;
  try {
    if (!o.duration.empty()) duration_ms = ParseDurationMs(o.duration);
    if (!o.wall_limit.empty()) wall_limit_ms = ParseDurationMs(o.wall_limit, "--wall-limit");
    std::string world = o.sim && !o.sim_world.empty() ? o.sim_world : o.world;
    if (o.sim && world.empty()) world = "iar2016";
    if (!world.empty()) {
      world_file = ResolveWorld(world);
      LoadWorldRobot(world_file, &config);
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
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }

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
    if (o.fast) args.push_back("--fast");
    if (o.seed) {
      args.push_back("--seed");
      args.push_back(std::to_string(*o.seed));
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
  Pipeline pipeline(config);
  pipeline.set_trajectory_outputs(&traj.host, &traj.firmware);

  const bool tty = o.status == "line" || (o.status == "auto" && isatty(STDOUT_FILENO));
  const bool plain = o.status == "plain" || (o.status == "auto" && !tty);
  std::cout << "khepd: " << (o.sim ? "simulator" : "port") << " " << port << ", "
            << config.baud << " baud, protocol " << link::ProtocolName(config.protocol)
            << ", output in " << out << "\n"
            << std::flush;

  std::vector<link::Message> commands;
  uint64_t next_plain_ms = 0;
  uint64_t last_line_us = 0;
  bool warned_silent = false;
  int exit_code = kExitOk;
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
    if (ev) {
      commands.clear();
      pipeline.OnEvent(*ev, &commands);
      for (const link::Message& m : commands) link.Send(m);
      if (!std::holds_alternative<link::Received>(*ev)) {
        if (tty) std::cout << "\n";
        std::cout << "khepd: " << link::ToString(*ev) << "\n" << std::flush;
      }
      const auto* up = std::get_if<link::SessionUp>(&*ev);
      if (up && up->protocol == link::Protocol::kBinary &&
          (up->info.wheel_base_um != config.wheel_base_um ||
           up->info.pulse_nm != config.pulse_nm)) {
        std::cout << "khepd: note: the firmware integrates with wheel_base " << up->info.wheel_base_um
                  << " um, pulse " << up->info.pulse_nm << " nm; host dead reckoning uses "
                  << config.wheel_base_um << " um, " << config.pulse_nm << " nm (from "
                  << config.robot_source << ")\n";
      }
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
  if (o.sim) sim.Stop(2000);
  traj.host.flush();
  traj.firmware.flush();
  writer.Close();

  const std::string pipe_text = pipeline.Summary();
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
  std::cout << pipe_text << "khepd: outputs in " << out << ": khepd.klog, trajectory_host.tum, "
            << "trajectory_firmware.tum, pipeline.txt, summary.txt\n";
  return exit_code;
}

int ReplayCommand(const ReplayOptions& o) {
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  Config config;
  try {
    if (!ConfigFromLog(reader, &config)) {
      std::cerr << "khepd: " << o.log << " holds no configuration; using the defaults\n";
    }
    if (!o.config.empty()) LoadConfigFile(o.config, &config);
    ResolveDefaults(&config);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  TrajectoryFiles traj;
  std::string error;
  Pipeline pipeline(config);
  if (!o.out.empty()) {
    if (!MakeDirs(o.out, &error)) {
      std::cerr << "khepd: --out: " << error << "\n";
      return kExitUsage;
    }
    if (!traj.Open(o.out, &error)) {
      std::cerr << "khepd: " << error << "\n";
      return kExitFailure;
    }
    pipeline.set_trajectory_outputs(&traj.host, &traj.firmware);
  }
  log::ReplayLink replay(std::move(reader));
  std::vector<link::Message> commands;
  while (std::optional<link::LinkEvent> ev = replay.Poll(0)) {
    commands.clear();
    pipeline.OnEvent(*ev, &commands);
    for (const link::Message& m : commands) replay.Send(m);
  }
  const std::string text = pipeline.Summary();
  if (!o.out.empty()) {
    traj.host.flush();
    traj.firmware.flush();
    WriteText(o.out + "/pipeline.txt", text);
  }
  if (!o.quiet) {
    std::cout << text;
    const log::KlogDamage& d = replay.reader().damage();
    if (d.torn_tail_bytes || d.corrupt_records) {
      std::cerr << "khepd: " << o.log << ": skipped a torn tail of " << d.torn_tail_bytes
                << " bytes and " << d.corrupt_records << " corrupt records\n";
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
    try {
      ConfigFromLog(reader, &config);
      ResolveDefaults(&config);
    } catch (const ConfigError& e) {
      std::cerr << "khepd: " << e.what() << "\n";
      return kExitUsage;
    }
    Pipeline pipeline(config);
    pipeline.set_trajectory_outputs(out, nullptr);
    log::ReplayLink replay(std::move(reader));
    std::vector<link::Message> commands;
    while (std::optional<link::LinkEvent> ev = replay.Poll(0)) {
      commands.clear();
      pipeline.OnEvent(*ev, &commands);
    }
  }
  out->flush();
  return *out ? kExitOk : kExitFailure;
}

}  // namespace khep::app
