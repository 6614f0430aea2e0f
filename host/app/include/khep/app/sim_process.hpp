// khep-sim as a child process of `khepd run --sim`: the simulator owns a
// pseudo-terminal, makes a symlink to its slave at --link PATH, and khepd
// opens PATH exactly like a real serial port.
#ifndef KHEP_HOST_APP_SIM_PROCESS_HPP_
#define KHEP_HOST_APP_SIM_PROCESS_HPP_

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace khep::app {

// What `khepd run --sim` asks of khep-sim (tools/sim/README.md options).
struct SimLaunch {
  std::string world_file;
  std::string link_path;             // --link: the symlink to its pseudo-terminal
  std::string out_dir;               // --out: its ground truth (sim/)
  bool fast = false;                 // --fast
  bool wait_for_answers = false;     // with fast: --fast-wait-ms 10000 (lockstep)
  std::optional<uint64_t> seed;      // --seed
  std::vector<std::string> kidnaps;  // --kidnap T:X,Y,TH, in order
  std::vector<int> dead_sensors;     // --dead-sensor K
  std::vector<int> stuck_sensors;    // --stuck-sensor K
  bool stock = false;                // --protocol stock (else its binary firmware)
  int baud = 0;                      // --baud: it paces its line at this rate
  std::string link_faults;           // --link-faults SPEC, "" = none
  std::string robot_file;            // --robot FILE, "" = the world's robot
};

// khep-sim's argument list (without the program) for l.
std::vector<std::string> SimArguments(const SimLaunch& l);

class SimProcess {
 public:
  SimProcess() = default;
  ~SimProcess();
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  // The khep-sim program: $KHEP_SIM if set, else next to khepd in the build
  // tree (<build>/host/app/khepd -> <build>/tools/sim/khep-sim), else
  // khep-sim on PATH. Empty when none is found.
  static std::string Find();

  // Starts exe with args in its own process group (so a terminal's Ctrl-C
  // reaches only khepd, which stops the wheels first), stdout and stderr to
  // log_path. Returns false with *error set on failure.
  bool Start(const std::string& exe, const std::vector<std::string>& args,
             const std::string& log_path, std::string* error);
  // Waits up to timeout_ms for path to exist. False (with *error) when the
  // child exits first or time runs out.
  bool WaitForPath(const std::string& path, int timeout_ms, std::string* error);
  // True while the child runs; reaps it when it has exited.
  bool Running();
  // Exit status text once it has exited ("exit 0", "signal 9").
  const std::string& how_it_ended() const { return ended_; }
  // SIGTERM, then SIGKILL after timeout_ms; reaps the child.
  void Stop(int timeout_ms);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::string ended_;
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_SIM_PROCESS_HPP_
