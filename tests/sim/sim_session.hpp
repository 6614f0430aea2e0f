// Test helper for the session tests: start the real khep-sim binary with
// --link, open the pty through termios like a host would, and exchange
// bytes or frames with time limits. Plain POSIX, header-only.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "khep/proto.h"

namespace simtest {

inline double NowS() {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

// A khep-sim child process.
class SimProcess {
 public:
  ~SimProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (!link_.empty()) unlink(link_.c_str());
  }
  // Start bin with args (+ --link to a fresh path unless with_link is
  // false). Returns false if the link did not appear within 10 s.
  bool Start(const std::string& bin, std::vector<std::string> args, bool with_link = true) {
    static int n = 0;
    if (with_link) {
      link_ = "/tmp/khep-simtest-" + std::to_string(getpid()) + "-" + std::to_string(n++) + ".tty";
      unlink(link_.c_str());
      args.push_back("--link");
      args.push_back(link_);
    }
    pid_ = fork();
    if (pid_ == 0) {
      // A failed CMocka assertion longjmps past ~SimProcess: the child must
      // not outlive the test.
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (!log_.empty()) {  // its stdout and stderr, for tests that read them
        const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          dup2(fd, 1);
          dup2(fd, 2);
          close(fd);
        }
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(bin.c_str()));
      for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    if (!with_link) return pid_ > 0;
    const double end = NowS() + 10;
    struct stat st;
    while (NowS() < end) {
      if (lstat(link_.c_str(), &st) == 0) return true;
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      usleep(10000);
    }
    return false;
  }
  // Wait for exit (up to timeout_s). Returns the exit code, or -1.
  int Wait(double timeout_s) {
    const double end = NowS() + timeout_s;
    while (pid_ > 0 && NowS() < end) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      usleep(5000);
    }
    return -1;
  }
  // SIGTERM, then wait. Returns the exit code.
  int Stop() {
    if (pid_ > 0) kill(pid_, SIGTERM);
    return Wait(10);
  }
  const std::string& link() const { return link_; }
  // Send the child's stdout and stderr to this file (call before Start).
  void set_log(const std::string& path) { log_ = path; }

 private:
  pid_t pid_ = -1;
  std::string link_;
  std::string log_;
};

// Open a serial device the way a host does: raw, 115200 8N2, non-blocking,
// and locked as khepd and khep-flash lock theirs (flock, which holds
// against root as TIOCEXCL does not). A pty number is reused as soon as it
// is free, so a process of another test that reopens a path it held before
// (a reconnect after its simulator went) can land on this test's pty; the
// lock makes it fail there as busy instead of writing into this test's
// stream (once seen: nine frames more in test_image_stream_equals_core).
// -1 when the device cannot be opened or another process holds it.
inline int OpenRaw(const std::string& path) {
  const int fd = open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return -1;
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    return -1;
  }
  struct termios t;
  tcgetattr(fd, &t);
  cfmakeraw(&t);
  t.c_cflag |= CS8 | CSTOPB | CLOCAL | CREAD;
  cfsetispeed(&t, B115200);
  cfsetospeed(&t, B115200);
  tcsetattr(fd, TCSANOW, &t);
  return fd;
}

inline bool WriteAll(int fd, const void* buf, size_t len) {
  const uint8_t* p = static_cast<const uint8_t*>(buf);
  while (len > 0) {
    const ssize_t n = write(fd, p, len);
    if (n < 0) {
      if (errno == EAGAIN) {
        usleep(1000);
        continue;
      }
      return false;
    }
    p += n;
    len -= static_cast<size_t>(n);
  }
  return true;
}

// Append whatever arrives within timeout_s to *out. Returns bytes read.
inline size_t ReadFor(int fd, std::string* out, double timeout_s) {
  size_t total = 0;
  const double end = NowS() + timeout_s;
  for (;;) {
    const double left = end - NowS();
    if (left <= 0) return total;
    struct pollfd p = {fd, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
    char buf[1024];
    const ssize_t n = read(fd, buf, sizeof(buf));
    if (n > 0) {
      out->append(buf, static_cast<size_t>(n));
      total += static_cast<size_t>(n);
    }
  }
}

// Read until *out contains needle (or timeout). Returns whether it does.
inline bool ReadUntil(int fd, std::string* out, const std::string& needle, double timeout_s) {
  const double end = NowS() + timeout_s;
  while (out->find(needle) == std::string::npos) {
    const double left = end - NowS();
    if (left <= 0) return false;
    struct pollfd p = {fd, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
    char buf[1024];
    const ssize_t n = read(fd, buf, sizeof(buf));
    if (n > 0) out->append(buf, static_cast<size_t>(n));
  }
  return true;
}

// Binary protocol client: frames in, frames out, every raw byte kept.
class FrameClient {
 public:
  explicit FrameClient(int fd) : fd_(fd) { khep_parser_init(&parser_); }
  // Next frame within timeout_s; false on timeout.
  bool Next(struct khep_frame* f, double timeout_s) {
    const double end = NowS() + timeout_s;
    while (frames_.empty()) {
      const double left = end - NowS();
      if (left <= 0) return false;
      struct pollfd p = {fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) continue;
      uint8_t buf[512];
      const ssize_t n = read(fd_, buf, sizeof(buf));
      for (ssize_t i = 0; i < n; ++i) {
        raw_.push_back(static_cast<char>(buf[i]));
        struct khep_frame fr;
        enum khep_parse r = khep_parse_byte(&parser_, buf[i], &fr);
        while (r != KHEP_PARSE_MORE) {
          if (r == KHEP_PARSE_FRAME) {
            frames_.push_back(fr);
            ends_.push_back(raw_.size());
          }
          r = khep_parse_resume(&parser_, &fr);
        }
      }
    }
    *f = frames_.front();
    frames_.pop_front();
    last_end_ = ends_.front();
    ends_.pop_front();
    return true;
  }
  // Next frame with this id (others are skipped but counted in skipped()).
  bool NextOf(uint8_t id, struct khep_frame* f, double timeout_s) {
    const double end = NowS() + timeout_s;
    while (Next(f, end - NowS())) {
      if (f->id == id) return true;
      ++skipped_;
    }
    return false;
  }
  bool Send(uint8_t id, const uint8_t* payload, uint8_t len) {
    uint8_t out[KHEP_MAX_FRAME];
    const int n = khep_frame_encode(out, sizeof(out), id, seq_++, payload, len);
    return n > 0 && WriteAll(fd_, out, static_cast<size_t>(n));
  }
  bool SetSpeed(int16_t l, int16_t r) {
    struct khep_set_speed m = {l, r};
    uint8_t p[KHEP_SET_SPEED_LEN];
    khep_set_speed_pack(&m, p);
    return Send(KHEP_MSG_SET_SPEED, p, sizeof(p));
  }
  bool Request(uint8_t what) {
    struct khep_request m = {what};
    uint8_t p[KHEP_REQUEST_LEN];
    khep_request_pack(&m, p);
    return Send(KHEP_MSG_REQUEST, p, sizeof(p));
  }
  const std::string& raw() const { return raw_; }
  // Raw bytes up to the end of the frame Next() returned last.
  std::string RawUntilLast() const { return raw_.substr(0, last_end_); }
  const khep_parser& parser() const { return parser_; }
  int skipped() const { return skipped_; }

 private:
  int fd_;
  khep_parser parser_;
  std::deque<struct khep_frame> frames_;
  std::deque<size_t> ends_;
  size_t last_end_ = 0;
  std::string raw_;
  uint8_t seq_ = 0;
  int skipped_ = 0;
};

}  // namespace simtest
