#include "khep/sim/runner.hpp"

#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>

#include "khep/proto.h"
#include "khep/sim/ground_truth.hpp"
#include "khep/sim/kidnap.hpp"
#include "khep/sim/pty.hpp"
#include "khep/sim/robot.hpp"
#include "khep/sim/world_io.hpp"
#include "robot_code.hpp"

namespace khep::sim {
namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

// The stream of --kidnap T:random's places ("kidnap"): a random kidnap
// changes no other random quantity of the run.
constexpr uint64_t kStreamKidnap = 0x6b69646e6170;
constexpr uint64_t kBitsPerByte = 11;       // 8N2: start + 8 data + 2 stop
constexpr int kFastBacklogBytes = 1024;     // fast mode, rule 1
constexpr int kRealtimeBufferBytes = 4096;  // real time: unread bytes kept
constexpr uint64_t kFastIdleMs = 100;       // fast mode, rule 3
constexpr size_t kFloodBytesPerMs = 65536;  // garbage=flood: at most this a step

using Clock = std::chrono::steady_clock;

// One direction of the UART: how many bytes the line carries this ms.
class LineRate {
 public:
  explicit LineRate(int baud) : baud_(static_cast<uint64_t>(baud)) {}
  size_t BytesThisMs() {
    acc_ += baud_;
    const uint64_t n = acc_ / (kBitsPerByte * 1000);
    acc_ -= n * kBitsPerByte * 1000;
    return static_cast<size_t>(n);
  }

 private:
  uint64_t baud_;
  uint64_t acc_ = 0;
};

}  // namespace

void RequestStop() { g_stop = 1; }

int RunSim(const Options& o, std::ostream& log) {
  World world;
  try {
    world = LoadWorld(o.world_path);
    if (!o.robot_path.empty()) LoadRobotFile(o.robot_path, &world);
  } catch (const WorldError& e) {
    log << "khep-sim: " << e.what() << "\n";
    return 2;
  }
  std::vector<Kidnap> kidnaps = o.kidnaps;
  for (const Kidnap& k : kidnaps) {
    if (k.random) continue;  // drawn where the robot is then
    const std::string bad = CheckRobotPlace(world, k.to.x_m, k.to.y_m);
    if (!bad.empty()) {
      log << "khep-sim: --kidnap at " << k.t_s << " s: " << bad << "\n";
      return 2;
    }
  }
  std::stable_sort(kidnaps.begin(), kidnaps.end(),
                   [](const Kidnap& a, const Kidnap& b) { return a.t_s < b.t_s; });
  if (o.physics_hz < 1000 || o.physics_hz % 1000 != 0) {
    log << "khep-sim: physics rate must be a multiple of 1000 Hz\n";
    return 2;
  }
  const uint64_t seed = o.seed.value_or(world.seed);
  SimRobot robot(world, seed);
  Rng kidnap_rng(StreamSeed(seed, kStreamKidnap));
  for (int k : o.dead_sensors) robot.ForceIr(k, 0);
  for (int k : o.stuck_sensors) robot.ForceIr(k, 1023);
  robot.RefreshSensors();

  std::string err;
  // The robot image is checked before anything starts (a bad file: exit 2).
  std::unique_ptr<internal::RobotCode> image;
  if (!o.image_path.empty()) {
    if (o.protocol == Protocol::kStock) {
      log << "khep-sim: --image runs the binary protocol; in stock mode download with khep-flash\n";
      return 2;
    }
    image = internal::MakeImage(o.image_path, &err);
    if (!image) {
      log << "khep-sim: --image: " << err << "\n";
      return 2;
    }
  }
  GroundTruth gt;
  if (!o.out_dir.empty()) {
    std::ostringstream extra;
    extra << "protocol: " << (o.protocol == Protocol::kStock ? "stock" : "binary") << "\n"
          << "fast: " << (o.fast ? "true" : "false") << "\nbaud: " << o.baud << "\n";
    if (!world.robot_path.empty()) {
      // The variant's model, so a run folder says which robot it simulated.
      const IrParams& ir = world.ir;
      // Absolute, so that khepd --resume finds it from another folder.
      char* abs = ::realpath(world.robot_path.c_str(), nullptr);
      extra << "robot: " << world.robot_name << "\nrobot_file: " << (abs ? abs : world.robot_path)
            << "\n"
            << "ir_cone_deg: " << ir.cone_rad / kDegToRad << "\nir_rays: " << ir.rays
            << "\nir_curve_floor: " << ir.curve_floor << "\nir_curve: [";
      const auto& pts = ir.curve.points();
      for (size_t i = 0; i < pts.size(); ++i)
        extra << (i ? ", " : "") << "[" << pts[i].distance_um / 1000.0 << ", " << pts[i].raw << "]";
      extra << "]\nir_gain_sigma: " << ir.gain_sigma << "\nir_floor_mean: " << ir.floor_mean
            << "\nslip_m_per_sqrt_m: " << world.slip.noise_m_per_sqrt_m << "\n";
      std::free(abs);
    }
    if (!gt.Open(o.out_dir, &err) || !gt.WriteParams(robot, seed, extra.str(), &err)) {
      log << "khep-sim: --out: " << err << "\n";
      return 1;
    }
  }
  Pty pty;
  if (!pty.Open(o.baud, &err)) {
    log << "khep-sim: pty: " << err << "\n";
    return 1;
  }
  if (!o.link_path.empty() && !pty.MakeLink(o.link_path, &err)) {
    log << "khep-sim: --link: " << err << "\n";
    return 1;
  }
  g_stop = 0;
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const bool stock_mode = o.protocol == Protocol::kStock;
  log << "khep-sim: world " << world.name << " (" << world.path << "), seed " << seed << ", "
      << (stock_mode ? "stock" : "binary") << " protocol, " << (o.fast ? "fast" : "real time")
      << ", " << o.baud << " 8N2, pty " << pty.slave_path();
  if (!world.robot_path.empty())
    log << ", robot " << world.robot_name << " (" << world.robot_path << ")";
  if (!o.image_path.empty()) log << ", image " << o.image_path << " on the emulated CPU";
  if (!o.link_path.empty()) log << " (link " << o.link_path << ")";
  log << std::endl;
  // Link faults: none unless asked, and then the code paths below that
  // carry them are the only ones that differ.
  std::unique_ptr<LinkFaults> faults;
  if (o.link_faults.any()) {
    faults = std::make_unique<LinkFaults>(o.link_faults, seed, o.baud);
    log << "khep-sim: link faults " << FormatLinkFaults(o.link_faults) << " (robot UART "
        << faults->robot_baud() << " bit/s, pty " << o.baud << ")"
        << (faults->flood() && o.fast ? "; garbage=flood runs in real time" : "") << std::endl;
    gt.Write(Event{0, "link", "faults=" + FormatLinkFaults(o.link_faults)});
  }
  const bool fast = o.fast && !(faults && faults->flood());

  std::unique_ptr<internal::RobotCode> code;
  if (stock_mode)
    code = internal::MakeStock(&robot);
  else if (!o.image_path.empty())
    code = std::move(image);
  else
    code = internal::MakeFirmwareCore(robot);
  gt.Write(Event{0, "start",
                 "world=" + world.name + " seed=" + std::to_string(seed) +
                     (world.robot_path.empty() ? "" : " robot=" + world.robot_name)});

  // The robot's transmitter runs at its own UART's rate (baud= may differ
  // from the pty's); the host's line slots pace garbage bursts.
  LineRate rx_rate(o.baud), tx_rate(faults ? faults->robot_baud() : o.baud), line_slots(o.baud);
  std::vector<uint8_t> fault_in, fault_out;
  bool unplugged = false;
  bool silent = false;
  std::deque<uint8_t> host_in;   // read from the pty, not yet on the line
  std::deque<uint8_t> out_wait;  // sent on the line, not yet taken by the pty
  uint64_t in_total = 0, out_total = 0, out_dropped = 0;
  uint64_t lockstep_timeouts = 0;  // fast mode: TELEMETRY waits that ran out
  khep_parser out_parser;
  khep_parser_init(&out_parser);
  khep_parser delivered_parser;  // with faults: the frames the client can read
  khep_parser_init(&delivered_parser);

  uint64_t t = 0;
  uint64_t last_activity_ms = 0;  // sim time of the client's last byte or drain
  uint64_t last_output_ms = 0;    // sim time of the robot's last output byte
  auto read_input = [&]() {
    uint8_t buf[512];
    size_t n;
    while ((n = pty.Read(buf, sizeof(buf))) > 0) {
      host_in.insert(host_in.end(), buf, buf + n);
      in_total += n;
      last_activity_ms = t;
    }
  };
  auto flush_output = [&]() {
    if (out_wait.empty()) return;
    if (!fast && pty.Unread() >= kRealtimeBufferBytes) {
      out_dropped += out_wait.size();
      out_wait.clear();
      return;
    }
    uint8_t buf[512];
    while (!out_wait.empty()) {
      const size_t n = std::min(out_wait.size(), sizeof(buf));
      std::copy(out_wait.begin(), out_wait.begin() + static_cast<long>(n), buf);
      const size_t w = pty.Write(buf, n);
      out_wait.erase(out_wait.begin(), out_wait.begin() + static_cast<long>(w));
      if (w < n) break;
    }
    if (!fast && !out_wait.empty()) {  // the pty is full: the bytes are lost
      out_dropped += out_wait.size();
      out_wait.clear();
    }
  };
  // Polling for the client to read: 0.1 ms at first, 2 ms once it has been
  // waited for 5 ms (no client at all should not burn a core).
  int waits = 0;
  auto wait_a_little = [&]() {
    struct timespec ts = {0, ++waits < 50 ? 100000L : 2000000L};
    nanosleep(&ts, nullptr);
  };

  const uint64_t end_ms = o.duration_s > 0 ? static_cast<uint64_t>(o.duration_s * 1000 + 0.5)
                                           : std::numeric_limits<uint64_t>::max();
  const int substeps = o.physics_hz / 1000;
  const double dt_s = 1e-3 / substeps;
  const int refresh_ms = std::max(1, world.ir.refresh_ms);
  size_t next_kidnap = 0;
  bool code_failed = false;
  bool link_failed = false;  // a replug could not make the new pty
  bool gate = false;
  uint64_t gate_mark = 0;
  // Rule 0 (fast): sim time starts at the client's first byte, or after
  // fast_start_wait_ms of wall time without one (a client that only reads).
  // Otherwise the robot's boot output races the client opening the line:
  // read by one run, flushed unread by the next, and the first commands
  // reach the robot on different ticks.
  if (fast) {
    const Clock::time_point deadline =
        Clock::now() + std::chrono::milliseconds(o.fast_start_wait_ms);
    while (!g_stop && in_total == 0 && Clock::now() < deadline) {
      pty.WaitReadable(10);
      read_input();
    }
  }
  const Clock::time_point start = Clock::now();

  for (; t < end_ms && !g_stop; ++t) {
    if (faults && faults->Unplugged(t) != unplugged) {
      const double t_s = static_cast<double>(t) / 1000.0;
      if (!unplugged) {
        // The cable comes out: the client's reads fail and its path goes.
        faults->CountUnplugged(host_in.size() + out_wait.size());
        host_in.clear();
        out_wait.clear();
        gate = false;
        pty.Close();
        unplugged = true;
        log << "khep-sim: " << t << " ms: link unplugged (pty closed)" << std::endl;
        gt.Write(Event{t_s, "link", "unplug"});
      } else {
        if (!pty.Open(o.baud, &err) || (!o.link_path.empty() && !pty.MakeLink(o.link_path, &err))) {
          log << "khep-sim: " << t << " ms: replug: " << err << std::endl;
          link_failed = true;
          break;
        }
        unplugged = false;
        faults->CountReplug();
        last_activity_ms = t;  // rule 3 counts the client's absence from here
        log << "khep-sim: " << t << " ms: link replugged, pty " << pty.slave_path() << std::endl;
        gt.Write(Event{t_s, "link", "replug pty=" + pty.slave_path()});
      }
    }
    if (faults && faults->Silent(t) != silent) {
      silent = !silent;
      log << "khep-sim: " << t << " ms: link " << (silent ? "silent" : "speaking again")
          << std::endl;
      gt.Write(Event{static_cast<double>(t) / 1000.0, "link", silent ? "silent" : "speaking"});
    }
    if (unplugged) {
      // No client can keep pace with a line that is not there.
    } else if (!fast) {
      const Clock::time_point due = start + std::chrono::milliseconds(t);
      const auto now = Clock::now();
      if (due > now) {
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(due - now).count();
        struct timespec ts = {static_cast<time_t>(ns / 1000000000),
                              static_cast<long>(ns % 1000000000)};
        nanosleep(&ts, nullptr);
      }
    } else {
      waits = 0;
      // Rule 1: bounded backlog.
      while (!g_stop && pty.Unread() + static_cast<int>(out_wait.size()) > kFastBacklogBytes) {
        flush_output();
        read_input();
        wait_a_little();
      }
      // Rule 2: lockstep after a TELEMETRY frame / reply line.
      if (gate) {
        waits = 0;
        while (!g_stop && (pty.Unread() > 0 || !out_wait.empty())) {
          flush_output();
          read_input();
          wait_a_little();
        }
        const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(o.fast_wait_ms);
        read_input();
        while (!g_stop && in_total == gate_mark && Clock::now() < deadline) {
          pty.WaitReadable(1);
          read_input();
        }
        // The client did not answer in time: this step's timing now depends
        // on the machine's speed, and the run may not reproduce.
        if (!g_stop && in_total == gate_mark) ++lockstep_timeouts;
        gate = false;
        last_activity_ms = t;
      }
      // Rule 3: an idle client (nothing sent, nothing read) stops sim time.
      // Bytes it sent that are still on the line keep it active (a download
      // written in one go must reach the loader at the line rate), and so
      // does reading what the robot sent without a lockstep frame (a
      // SELF_TEST report, which takes longer than the idle window).
      while (!g_stop && host_in.empty() && t - last_activity_ms >= kFastIdleMs) {
        if (last_output_ms > last_activity_ms) {
          flush_output();
          if (out_wait.empty() && pty.Unread() == 0) {
            last_activity_ms = last_output_ms;
            continue;
          }
        }
        pty.WaitReadable(10);
        read_input();
      }
    }
    read_input();

    while (next_kidnap < kidnaps.size() &&
           static_cast<uint64_t>(kidnaps[next_kidnap].t_s * 1000 + 0.5) <= t) {
      Kidnap& k = kidnaps[next_kidnap];
      if (k.random) {
        const std::optional<Pose2> to =
            RandomKidnapPlace(robot.grid(), world.robot.body_radius_m, robot.pose(), &kidnap_rng);
        if (to) {
          k.to = *to;
        } else {
          log << "khep-sim: --kidnap " << k.t_s << ":random: no other place fits the robot; "
              << "it stays where it is\n";
          k.to = robot.pose();
        }
      }
      robot.Teleport(k.to);
      ++next_kidnap;
    }
    if (t % static_cast<uint64_t>(refresh_ms) == 0) robot.RefreshSensors();

    // The UART receiver, then the robot's code.
    size_t nrx = rx_rate.BytesThisMs();
    const uint32_t t32 = static_cast<uint32_t>(t);
    const bool line_busy = !host_in.empty();
    if (!faults) {
      while (nrx-- > 0 && !host_in.empty()) {
        code->Receive(host_in.front());
        host_in.pop_front();
      }
    } else {
      fault_in.clear();
      while (nrx-- > 0 && !host_in.empty()) {
        fault_in.push_back(host_in.front());
        host_in.pop_front();
      }
      fault_out.clear();
      faults->ToRobot(t, fault_in, &fault_out);
      for (uint8_t b : fault_out) code->Receive(b);
    }
    if (line_busy) last_activity_ms = t;  // rule 3: its last byte arrived now
    std::string note;
    const bool running = code->Run(t32, &robot, &note);
    if (!note.empty()) {
      log << "khep-sim: " << t << " ms: " << note << std::endl;
      gt.Write(Event{static_cast<double>(t) / 1000.0, "robot", note});
    }
    if (!running) {
      code_failed = true;
      break;
    }

    // The UART transmitter.
    uint8_t txb[64];
    const size_t ntx = std::min(tx_rate.BytesThisMs(), sizeof(txb));
    const size_t n = code->PopTx(txb, ntx);
    const bool lines = code->gate_on() == internal::GateOn::kLines;
    bool arm = false;
    if (!faults) {
      for (size_t i = 0; i < n; ++i) {
        out_wait.push_back(txb[i]);
        if (lines) arm = arm || txb[i] == '\n';
      }
    } else {
      fault_in.assign(txb, txb + n);
      fault_out.clear();
      const size_t slots = line_slots.BytesThisMs();
      if (faults->flood()) {
        faults->CountOverwritten(n);
      } else {
        faults->ToHost(t, fault_in, slots, &fault_out);
      }
      if (unplugged) {
        faults->CountUnplugged(fault_out.size());
        fault_out.clear();
      } else {
        out_wait.insert(out_wait.end(), fault_out.begin(), fault_out.end());
      }
      // The lockstep gate waits for an answer only to what the client
      // can read: a TELEMETRY frame that came through whole (or a reply
      // line's end). A lost frame then costs no wait: a wait of
      // --fast-wait-ms (200 for khepd's mission) would let khepd's 200 ms
      // silence stop fire at a moment of host time, not of sim time.
      for (uint8_t b : fault_out) arm = arm || (lines && b == '\n');
      if (!lines) {
        khep_parse_buffer(
            &delivered_parser, fault_out.data(), fault_out.size(),
            [](const khep_frame* f, void* armed) {
              if (f->id == KHEP_MSG_TELEMETRY) *static_cast<bool*>(armed) = true;
            },
            &arm);
      }
    }
    if (!lines && !faults) {
      khep_parse_buffer(
          &out_parser, txb, n,
          [](const khep_frame* f, void* armed) {
            if (f->id == KHEP_MSG_TELEMETRY) *static_cast<bool*>(armed) = true;
          },
          &arm);
    }
    out_total += n;
    // Rule 3 counts output the client could read (none while silent).
    if (faults ? !fault_out.empty() : n > 0) last_output_ms = t;
    flush_output();
    if (faults && faults->flood() && !unplugged) {
      uint8_t noise[4096];
      for (size_t sent = 0; sent < kFloodBytesPerMs;) {
        faults->FloodBytes(noise, sizeof(noise));
        const size_t w = pty.Write(noise, sizeof(noise));
        faults->CountFlood(w);
        sent += w;
        if (w < sizeof(noise)) break;
      }
    }
    if (arm && fast) {
      gate = true;
      gate_mark = in_total;
    }

    if (gt.is_open() && t % static_cast<uint64_t>(o.gt_period_ms) == 0)
      gt.Pose(static_cast<double>(t) / 1000.0, robot.pose());
    for (int s = 0; s < substeps; ++s) robot.Step(dt_s);
    for (const Event& e : robot.TakeEvents()) {
      gt.Write(e);
      if (o.verbose) log << "khep-sim: " << e.t_s << " s " << e.kind << " " << e.detail << "\n";
    }
  }

  flush_output();
  std::ostringstream end;
  end << "sim_s=" << static_cast<double>(t) / 1000.0
      << " wall_s=" << std::chrono::duration<double>(Clock::now() - start).count()
      << " bytes_in=" << in_total << " bytes_out=" << out_total << " dropped=" << out_dropped
      << " lockstep_timeouts=" << lockstep_timeouts
      << (code_failed   ? " reason=robot_code"
          : link_failed ? " reason=replug"
          : g_stop      ? " reason=signal"
                        : " reason=duration");
  if (faults) end << " " << faults->counts().ToString();
  gt.Write(Event{static_cast<double>(t) / 1000.0, "end", end.str()});
  gt.Flush();
  log << "khep-sim: stopped: " << end.str() << std::endl;
  const std::string report = code->Report();
  if (!report.empty()) {
    std::istringstream lines(report);
    for (std::string l; std::getline(lines, l);) log << "khep-sim: " << l << "\n";
    log << std::flush;
  }
  return code_failed || link_failed ? 1 : 0;
}

}  // namespace khep::sim
