// khep-sim as a library: options, parsing and the run loop, so that
// khep-eval (or a test) can start a simulator in-process or build the same
// command line. One simulator per process (the firmware core's board,
// hal/sim, is process-wide, as on the robot).
//
// The robot's code: the firmware core on hal/sim (default); with --image a
// robot image on an emulated CPU (processor in the loop); with --protocol
// stock the K-Team letter protocol behind the ROM's word commands and
// S-loader (when tools/sim/pil is built), so khep-flash can download a
// program into the simulator, which then runs it on the emulated CPU.
//
// Time. The simulation advances in 1 ms steps of sim time t (physics in
// physics_hz / 1000 substeps). At each step: due kidnaps, the 20 ms sensor
// refresh, the UART moves received bytes into the robot at the line rate,
// the robot's code runs (the firmware core's fw_step with hal_millis() = t,
// or the stock-protocol emulator), the UART moves output bytes to the pty at
// the line rate (baud / 11 bytes a second: 8N2), ground truth is written,
// then the physics advances to t + 1 ms. The firmware's timestamps are
// therefore sim time, in every mode.
//
// Real time (default): step t runs at wall time start + t. Output the
// client does not read is dropped once 4096 bytes wait unread (a PC serial
// driver's buffer overrunning).
//
// Fast (--fast): steps run back to back, but sim time may never outrun the
// client unboundedly. Rule 0: step 0 waits for the client's first byte (at
// most fast_start_wait_ms of wall time, 2 s by default, for a client that
// only reads), so the robot's boot
// output never races the client opening the line. Then three rules:
//  1. Backlog: no step runs while more than 1024 output bytes are unread.
//  2. Lockstep at every TELEMETRY frame (binary) or reply line (stock):
//     once its last byte is on the pty, the simulator waits until the client
//     has read everything, then until the client sends a byte or fast_wait_ms
//     of wall time pass, and only then runs the next step.
//  3. Idle client: no step runs more than 100 ms of sim time after the
//     client's last activity until it sends again. Activity: a byte sent,
//     a byte of its reaching the robot at the line rate (so a download
//     written in one go, khep-flash, is carried to the loader), a lockstep
//     wait ended because it read everything, or the robot's output up to
//     its last byte read (so a SELF_TEST report, longer than 100 ms and
//     without TELEMETRY, runs to its end while the client reads it). This bounds the stock
//     protocol, which has no stream: after a reply the robot runs on for
//     at most 100 ms of sim time, then waits for the next command.
// So a host that answers each TELEMETRY within fast_wait_ms (e.g. with
// SET_SPEED) is served in exact lockstep: its command reaches the firmware
// at the same sim time on every run, whatever the host's speed, and the
// bytes on the pty are a pure function of the seed and of the host's
// replies. A host that answers less often costs fast_wait_ms of wall time
// per unanswered frame (counted: lockstep_timeouts in the end event); a client that stops reading
// freezes sim time. With no client, fast mode waits (sim time stays at the first frame).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "khep/sim/link_faults.hpp"
#include "khep/sim/world.hpp"

namespace khep::sim {

struct Kidnap {
  double t_s = 0;  // sim time
  Pose2 to;
  bool random = false;  // T:random: `to` is drawn at t_s (kidnap.hpp)
};

enum class Protocol { kBinary, kStock };

struct Options {
  std::string world_path;
  // A robot file (khep/world/world_io.hpp, LoadRobotFile) in place of the
  // world's simulated robot; "" = the world's own.
  std::string robot_path;
  std::string link_path;  // symlink to the pty slave, "" = none
  Protocol protocol = Protocol::kBinary;
  bool fast = false;
  int fast_wait_ms = 5;           // lockstep wait for a client reply
  int fast_start_wait_ms = 2000;  // rule 0's wait for the client's first byte
  int baud = 115200;              // 8N2
  std::optional<uint64_t> seed;   // overrides the world's noise.seed
  std::string out_dir;            // ground truth, "" = none
  std::vector<Kidnap> kidnaps;
  double duration_s = 0;           // sim seconds, 0 = until a signal
  std::vector<int> dead_sensors;   // IR sensors reading 0
  std::vector<int> stuck_sensors;  // IR sensors reading 1023
  int gt_period_ms = 10;           // trajectory.tum line period
  int physics_hz = 1000;           // multiple of 1000
  bool verbose = false;            // events to the log stream too
  // Robot image (.s37) to run on the emulated CPU instead of the firmware
  // core (binary protocol; processor in the loop, tools/sim/pil).
  std::string image_path;
  // Print the IR model against the white-wall table (ir_table.hpp), no run.
  bool ir_table = false;
  int ir_table_robots = 1000;
  // Print the world (--world) or a map YAML as loaded, as JSON
  // (khep/world/world_json.hpp), no run.
  bool print_world = false;
  std::string print_map;
  // Faults on the serial link (--link-faults; link_faults.hpp); none by
  // default, and then not one byte differs from a run without the option.
  LinkFaultSpec link_faults;
};

// Parse a command line. Returns std::nullopt to go on and run, or the exit
// code to exit with now: 0 after --help, 2 on a usage error (message on err).
std::optional<int> ParseOptions(int argc, char** argv, Options* o, std::ostream& out,
                                std::ostream& err);

// Parse "T:x,y,theta" (seconds, metres, radians). False if malformed.
bool ParseKidnap(const std::string& s, Kidnap* k);

// Run the simulator. Returns the process exit code: 0 after --duration or a
// SIGINT/SIGTERM, 1 on a run-time failure (pty, link, output files, the
// emulated program stopping), 2 on a bad world, kidnap pose, image or
// option (nothing was started). Messages go to log.
int RunSim(const Options& o, std::ostream& log);

// Ask a running RunSim to stop at the next step (async-signal-safe).
void RequestStop();

}  // namespace khep::sim
