#include "khep/app/sim_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "khep/io/serial_port.hpp"

namespace khep::app {
namespace {

bool IsExecutable(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(p.c_str(), X_OK) == 0;
}

std::string SelfDir() {
  char buf[4096];
  ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "";
  std::string p(buf, static_cast<size_t>(n));
  size_t s = p.find_last_of('/');
  return s == std::string::npos ? "" : p.substr(0, s);
}

std::string Describe(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

}  // namespace

std::vector<std::string> SimArguments(const SimLaunch& l) {
  std::vector<std::string> args = {"--world",   l.world_file, "--link",
                                   l.link_path, "--out",      l.out_dir};
  if (l.fast) {
    args.push_back("--fast");
    if (l.wait_for_answers) {
      args.push_back("--fast-wait-ms");
      args.push_back("10000");
    }
  }
  if (l.seed) {
    args.push_back("--seed");
    args.push_back(std::to_string(*l.seed));
  }
  for (const std::string& k : l.kidnaps) {
    args.push_back("--kidnap");
    args.push_back(k);
  }
  for (int k : l.dead_sensors) {
    args.push_back("--dead-sensor");
    args.push_back(std::to_string(k));
  }
  for (int k : l.stuck_sensors) {
    args.push_back("--stuck-sensor");
    args.push_back(std::to_string(k));
  }
  if (!l.link_faults.empty()) {
    args.push_back("--link-faults");
    args.push_back(l.link_faults);
  }
  if (!l.robot_file.empty()) {
    args.push_back("--robot");
    args.push_back(l.robot_file);
  }
  if (l.stock) {
    args.push_back("--protocol");
    args.push_back("stock");
  }
  args.push_back("--baud");
  args.push_back(std::to_string(l.baud));
  return args;
}

SimProcess::~SimProcess() { Stop(1000); }

std::string SimProcess::Find() {
  if (const char* env = std::getenv("KHEP_SIM")) {
    if (*env) return env;
  }
  std::string self = SelfDir();
  if (!self.empty()) {
    for (const char* rel : {"/../../tools/sim/khep-sim", "/khep-sim"}) {
      std::string p = self + rel;
      if (IsExecutable(p)) return p;
    }
  }
  if (const char* path = std::getenv("PATH")) {
    std::string all = path;
    size_t from = 0;
    while (from <= all.size()) {
      size_t to = all.find(':', from);
      if (to == std::string::npos) to = all.size();
      std::string p = all.substr(from, to - from) + "/khep-sim";
      if (to > from && IsExecutable(p)) return p;
      from = to + 1;
    }
  }
  return "";
}

bool SimProcess::Start(const std::string& exe, const std::vector<std::string>& args,
                       const std::string& log_path, std::string* error) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    *error = "cannot create " + log_path + ": " + std::strerror(errno);
    return false;
  }
  const pid_t parent = getpid();
  pid_t pid = fork();
  if (pid < 0) {
    *error = std::string("fork: ") + std::strerror(errno);
    ::close(log_fd);
    return false;
  }
  if (pid == 0) {
    // The simulator belongs to this khepd: when khepd dies, even of SIGKILL
    // or a crash, the kernel sends the simulator SIGTERM (Linux), so no
    // simulated robot is left running. If khepd is already gone, stop.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    setpgid(0, 0);
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    signal(SIGXFSZ, SIG_DFL);  // khepd ignores it; the simulator keeps its own
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  ::close(log_fd);
  setpgid(pid, pid);
  pid_ = pid;
  ended_.clear();
  return true;
}

bool SimProcess::Running() {
  if (pid_ < 0) return false;
  int status = 0;
  pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    ended_ = Describe(status);
    pid_ = -1;
    return false;
  }
  return true;
}

bool SimProcess::WaitForPath(const std::string& path, int timeout_ms, std::string* error) {
  uint64_t deadline = io::MonotonicUs() + static_cast<uint64_t>(timeout_ms) * 1000u;
  for (;;) {
    if (access(path.c_str(), F_OK) == 0) return true;
    if (!Running()) {
      *error = "khep-sim ended (" + ended_ + ") before making " + path;
      return false;
    }
    if (io::MonotonicUs() >= deadline) {
      *error = "khep-sim did not make " + path + " within " + std::to_string(timeout_ms) + " ms";
      return false;
    }
    usleep(10000);
  }
}

void SimProcess::Stop(int timeout_ms) {
  if (!Running()) return;
  kill(pid_, SIGTERM);
  uint64_t deadline = io::MonotonicUs() + static_cast<uint64_t>(timeout_ms) * 1000u;
  while (Running()) {
    if (io::MonotonicUs() >= deadline) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
      ended_ = Describe(status);
      pid_ = -1;
      return;
    }
    usleep(5000);
  }
}

}  // namespace khep::app
