// The download hand-shake (see khep/flash/loader.hpp).
#include "khep/flash/loader.hpp"

#include <algorithm>

namespace khep::flash {
namespace {

constexpr size_t kMaxLine = 512;          // longer runs are split (noise)
constexpr size_t kTtyBufferBytes = 4096;  // Linux n_tty output buffer

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Reads the port, splits lines, and hands each to a judge that says
// whether it ends the current wait. After a line judged kDoneOutput
// ("S: download terminated" on the RAM route) every byte, starting with
// the rest of the same read, is the program's output.
class Session {
 public:
  enum class Wait : uint8_t { kContinue = 0, kDone, kDoneOutput, kError };

  Session(io::SerialPort& port, Observer& obs, DownloadResult& res, const std::atomic<bool>* cancel)
      : port_(port), obs_(obs), res_(res), cancel_(cancel) {}

  // Waits up to timeout_ms (0: only what is there now), passing complete
  // lines to judge(line) until it returns something other than kContinue.
  // Lines after a kDone in the same read are still judged (kError wins).
  // Returns kContinue on timeout. A link failure or the cancel flag sets
  // res_.status and returns kError.
  template <typename Judge>
  Wait Pump(int timeout_ms, Judge&& judge) {
    const uint64_t deadline =
        io::MonotonicUs() + static_cast<uint64_t>(std::max(timeout_ms, 0)) * 1000;
    for (;;) {
      uint8_t buf[256];
      io::ReadResult r = port_.Read(buf, sizeof buf);
      if (!r.error.ok()) {
        res_.status = Status::kLinkError;
        res_.message = "read " + port_.path() + ": " + r.error.message;
        return Wait::kError;
      }
      Wait result = Wait::kContinue;
      for (size_t i = 0; i < r.n; i++) {
        if (output_started_) {
          AddOutput(buf[i]);
          continue;
        }
        const char c = static_cast<char>(buf[i]);
        const bool eol = (c == '\n' || c == '\r');
        if (!eol) {
          const unsigned char u = static_cast<unsigned char>(c);
          if ((u < 0x20 && c != '\t') || u >= 0x7F) res_.unreadable_bytes++;
          line_.push_back(c);
          if (line_.size() < kMaxLine) continue;
        }
        if (line_.empty()) continue;
        std::string line;
        line.swap(line_);
        obs_.OnRobotLine(line);
        const Wait w = judge(line);
        if (w == Wait::kError) return w;
        if (w == Wait::kDoneOutput) {
          output_started_ = true;
          skip_lf_ = (c == '\r');
        }
        if (w != Wait::kContinue) result = w;
      }
      if (result != Wait::kContinue) return result;
      if (cancel_ && cancel_->load()) {
        res_.status = Status::kInterrupted;
        res_.message = "interrupted";
        return Wait::kError;
      }
      const uint64_t now = io::MonotonicUs();
      if (now >= deadline) return Wait::kContinue;
      if (r.n == 0) {
        const uint64_t left_ms = (deadline - now + 999) / 1000;
        port_.WaitReadable(static_cast<int>(std::min<uint64_t>(left_ms, 50)));
      }
    }
  }

  // From now on every byte is program output (flash route, after the
  // last command); an unfinished line is output too.
  void StartOutput() {
    if (output_started_) return;
    output_started_ = true;
    for (char c : line_) AddOutput(static_cast<uint8_t>(c));
    line_.clear();
  }

  bool Write(const std::string& text, int baud) {
    const int timeout_ms = 2000 + static_cast<int>(2 * text.size() * 11 * 1000 / std::max(baud, 1));
    io::IoError e =
        port_.Write(reinterpret_cast<const uint8_t*>(text.data()), text.size(), timeout_ms);
    if (!e.ok()) {
      res_.status = Status::kLinkError;
      res_.message = "write " + port_.path() + ": " + e.message;
      return false;
    }
    return true;
  }

 private:
  io::SerialPort& port_;
  Observer& obs_;
  DownloadResult& res_;
  const std::atomic<bool>* cancel_;
  void AddOutput(uint8_t b) {
    if (skip_lf_) {
      skip_lf_ = false;
      if (b == '\n') return;  // the LF of the done line's CR LF
    }
    res_.program_output.push_back(b);
  }

  std::string line_;
  bool output_started_ = false;
  bool skip_lf_ = false;
};

}  // namespace

std::optional<int> BaudForMode(int mode) {
  for (const ModeBaud& m : kModes) {
    if (m.mode == mode) return m.baud;
  }
  return std::nullopt;
}

const char* StatusName(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kLinkError:
      return "link error";
    case Status::kLoaderError:
      return "loader error";
    case Status::kNoBanner:
      return "no banner";
    case Status::kNoEnd:
      return "no end of download";
    case Status::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

DownloadResult Download(io::SerialPort& port, const std::vector<std::string>& lines,
                        const DownloadOptions& o, Observer& obs, const std::atomic<bool>* cancel) {
  DownloadResult res;
  Session s(port, obs, res, cancel);
  const LoaderStrings& str = o.strings;
  const int baud = port.baud();

  auto is_error_line = [&str](const std::string& l) {
    return StartsWith(l, str.error_prefix) && !StartsWith(l, str.done_prefix);
  };
  auto loader_failed = [&res](const std::string& l) {
    res.status = Status::kLoaderError;
    res.message = "the loader reported \"" + l + "\"";
    return Session::Wait::kError;
  };

  if (o.wait_banner) {
    obs.OnNote("waiting " + std::to_string(o.banner_timeout_ms / 1000) +
               " s for the robot's banner: press reset on the robot");
    Session::Wait w = s.Pump(o.banner_timeout_ms, [&str](const std::string& l) {
      return EndsWith(l, str.banner_suffix) ? Session::Wait::kDone : Session::Wait::kContinue;
    });
    if (w == Session::Wait::kError) return res;
    if (w != Session::Wait::kDone) {
      res.status = Status::kNoBanner;
      res.message = "no line ending \"" + str.banner_suffix + "\" within " +
                    std::to_string(o.banner_timeout_ms) +
                    " ms (reset pressed? right mode and baud rate?)";
      return res;
    }
    obs.OnNote("banner seen");
  }

  const std::string& start = o.route == Route::kRam ? str.ram_command : str.flash_fill_command;
  if (!s.Write(start + "\n", baud)) return res;
  obs.OnNote("sent \"" + start + "\"");
  {
    Session::Wait w = s.Pump(o.loader_wait_ms, [&](const std::string& l) {
      if (StartsWith(l, str.loader_banner_prefix)) return Session::Wait::kDone;
      if (is_error_line(l)) return loader_failed(l);
      return Session::Wait::kContinue;
    });
    if (w == Session::Wait::kError) return res;
    res.saw_loader_banner = (w == Session::Wait::kDone);
    if (!res.saw_loader_banner) {
      obs.OnNote("no loader banner within " + std::to_string(o.loader_wait_ms) +
                 " ms; sending anyway");
    }
  }

  Progress p;
  p.records_total = lines.size();
  for (const std::string& l : lines) p.bytes_total += l.size() + 1;
  const uint64_t t0 = io::MonotonicUs();
  auto judge_stream = [&](const std::string& l) {
    if (StartsWith(l, str.done_prefix)) {
      return o.route == Route::kRam ? Session::Wait::kDoneOutput : Session::Wait::kDone;
    }
    if (is_error_line(l)) return loader_failed(l);
    return Session::Wait::kContinue;
  };
  for (size_t i = 0; i < lines.size(); i++) {
    if (!s.Write(lines[i] + "\n", baud)) return res;
    res.records_sent++;
    res.bytes_sent += lines[i].size() + 1;
    p.records_done = res.records_sent;
    p.bytes_done = res.bytes_sent;
    p.elapsed_us = io::MonotonicUs() - t0;
    obs.OnProgress(p);
    Session::Wait w = s.Pump(o.pace_ms, judge_stream);
    if (w == Session::Wait::kError) {
      res.elapsed_us = io::MonotonicUs() - t0;
      return res;
    }
    if (w == Session::Wait::kDone || w == Session::Wait::kDoneOutput) {
      res.saw_done = true;
      if (i + 1 < lines.size()) {
        obs.OnNote("the loader finished after record " + std::to_string(i + 1) + " of " +
                   std::to_string(lines.size()) + "; not sending the rest");
      }
      break;
    }
  }
  res.elapsed_us = io::MonotonicUs() - t0;

  if (!res.saw_done) {
    // The writes may finish long before the last byte is on the line: a
    // kernel tty buffer holds 4096 bytes, a pseudo-terminal about 20 KB.
    // So the wait counts from when the line can have carried everything
    // (8N2 at the port's baud since the first record), at the earliest.
    const uint64_t per_byte_us = 11ull * 1000000 / static_cast<uint64_t>(std::max(baud, 1));
    const int drain_ms = static_cast<int>(kTtyBufferBytes * per_byte_us / 1000);
    const uint64_t line_done_us = t0 + res.bytes_sent * per_byte_us;
    const uint64_t now_us = io::MonotonicUs();
    const int line_ms =
        line_done_us > now_us ? static_cast<int>((line_done_us - now_us) / 1000) : 0;
    Session::Wait w = s.Pump(o.end_timeout_ms + std::max(drain_ms, line_ms), judge_stream);
    if (w == Session::Wait::kError) return res;
    res.saw_done = (w == Session::Wait::kDone || w == Session::Wait::kDoneOutput);
  }
  res.elapsed_us = io::MonotonicUs() - t0;

  if (o.route == Route::kRam) {
    if (!res.saw_done) {
      res.status = Status::kNoEnd;
      res.message = "no \"" + str.done_prefix + "\" within " + std::to_string(o.end_timeout_ms) +
                    " ms of the last record";
      return res;
    }
    s.StartOutput();
    return res;
  }

  if (!res.saw_done) {
    obs.OnNote("no \"" + str.done_prefix + "\" after sfill; carrying on as NRS does");
  }
  for (size_t i = 0; i < str.flash_commands.size(); i++) {
    const std::string& cmd = str.flash_commands[i];
    const bool last = (i + 1 == str.flash_commands.size());
    if (!s.Write(cmd + "\n", baud)) return res;
    obs.OnNote("sent \"" + cmd + "\"");
    if (last) break;
    Session::Wait w = s.Pump(o.flash_step_ms, [&](const std::string& l) {
      if (is_error_line(l)) return loader_failed(l);
      return Session::Wait::kContinue;
    });
    if (w == Session::Wait::kError) return res;
  }
  s.StartOutput();
  return res;
}

}  // namespace khep::flash
