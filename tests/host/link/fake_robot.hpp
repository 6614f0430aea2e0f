// A small robot for the link tests: the master side of a real pty, in its
// own thread, speaking the binary protocol through the C codec (or the
// stock ASCII protocol). Tests configure how it misbehaves and read back
// what the host sent. Test support only.
#ifndef KHEP_TESTS_HOST_LINK_FAKE_ROBOT_HPP_
#define KHEP_TESTS_HOST_LINK_FAKE_ROBOT_HPP_

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "khep/io/pty.hpp"
#include "khep/proto.h"

namespace khep::testing {

struct HostFrame {
  khep_frame frame;
  uint32_t robot_t_ms;  // the fake robot's clock when it arrived
};

class FakeRobot {
 public:
  struct Options {
    bool stock = false;
    uint16_t proto_version = KHEP_PROTO_VERSION;
    uint32_t schema_hash = KHEP_SCHEMA_HASH;
    int ignore_commands = 0;  // ackable commands dropped before ACKing
    bool never_ack = false;
    bool nack = false;        // NACK every command instead
    int stream_every_us = 0;  // TELEMETRY every this much wall time
    uint32_t start_t_ms = 1000;
    bool stray_lines = true;  // stock: banner and a stray line
    std::string link_path;    // make this symlink to the slave
  };

  explicit FakeRobot(Options o) : opt_(std::move(o)) {
    khep_parser_init(&parser_);
    pty_.Open(115200);
    if (!opt_.link_path.empty()) {
      unlink(opt_.link_path.c_str());
      if (symlink(pty_.slave_path().c_str(), opt_.link_path.c_str()) != 0) std::perror("symlink");
    }
    t_ms_ = opt_.start_t_ms;
    thread_ = std::thread([this] { Loop(); });
  }
  ~FakeRobot() {
    running_ = false;
    thread_.join();
  }

  std::string path() const { return opt_.link_path.empty() ? pty_.slave_path() : opt_.link_path; }

  std::vector<HostFrame> frames() {
    std::lock_guard<std::mutex> g(mu_);
    return frames_;
  }
  std::vector<std::string> lines() {
    std::lock_guard<std::mutex> g(mu_);
    return lines_;
  }
  uint32_t robot_t_ms() const { return t_ms_.load(); }
  int CountId(uint8_t id) {
    int n = 0;
    for (const HostFrame& f : frames()) n += f.frame.id == id;
    return n;
  }

 private:
  void Send(uint8_t id, const uint8_t* payload, size_t len) {
    uint8_t out[KHEP_MAX_FRAME];
    int n = khep_frame_encode(out, sizeof(out), id, seq_++, payload, static_cast<uint8_t>(len));
    if (n > 0) pty_.Write(out, static_cast<size_t>(n));
  }
  void SendHello() {
    struct khep_hello h = {opt_.proto_version, 0x0203, opt_.schema_hash, KHEP_BOARD_FAKE,
                           KHEP_BOOT_REQUEST};
    uint8_t p[KHEP_MAX_PAYLOAD];
    Send(KHEP_MSG_HELLO, p, khep_hello_pack(&h, p));
  }
  void SendInfo() {
    struct khep_info i = {53000, 80000, 500, 127, 8, 20, KHEP_STREAM_TELEMETRY, 5, 10, 8};
    uint8_t p[KHEP_MAX_PAYLOAD];
    Send(KHEP_MSG_INFO, p, khep_info_pack(&i, p));
  }
  void SendTelemetry() {
    struct khep_telemetry t;
    std::memset(&t, 0, sizeof(t));
    t.t_ms = t_ms_;
    t.left_pulses = static_cast<int32_t>(t.t_ms / 10);
    t.right_pulses = static_cast<int32_t>(t.t_ms / 10);
    uint8_t p[KHEP_MAX_PAYLOAD];
    Send(KHEP_MSG_TELEMETRY, p, khep_telemetry_pack(&t, p));
  }
  void OnFrame(const khep_frame& f) {
    {
      std::lock_guard<std::mutex> g(mu_);
      frames_.push_back({f, t_ms_});
    }
    uint8_t p[KHEP_MAX_PAYLOAD];
    if (f.id == KHEP_MSG_REQUEST && f.len == 1) {
      if (f.payload[0] == KHEP_REQUEST_HELLO) {
        SendHello();
        if (opt_.proto_version == KHEP_PROTO_VERSION && opt_.schema_hash == KHEP_SCHEMA_HASH) {
          SendInfo();
        }
      } else if (f.payload[0] == KHEP_REQUEST_INFO) {
        SendInfo();
      }
      return;
    }
    if (f.id == KHEP_MSG_PING) {
      struct khep_ping ping;
      if (khep_ping_unpack(&ping, f.payload, f.len) != 0) return;
      struct khep_pong pong = {ping.token, t_ms_};
      Send(KHEP_MSG_PONG, p, khep_pong_pack(&pong, p));
      return;
    }
    if (opt_.never_ack) return;
    if (ignored_ < opt_.ignore_commands) {
      ignored_++;
      return;
    }
    if (opt_.nack) {
      struct khep_nack n = {f.id, f.seq, KHEP_NACK_RANGE};
      Send(KHEP_MSG_NACK, p, khep_nack_pack(&n, p));
    } else {
      struct khep_ack a = {f.id, f.seq};
      Send(KHEP_MSG_ACK, p, khep_ack_pack(&a, p));
    }
  }
  void OnLine(const std::string& l) {
    {
      std::lock_guard<std::mutex> g(mu_);
      lines_.push_back(l);
    }
    if (!banner_sent_ && opt_.stray_lines) {
      pty_.Write("\r\nROM of minirobot KHEPERA II\r\nSerial Communication Protocol\r\n");
      banner_sent_ = true;
    }
    char buf[160];
    if (l == "B") {
      pty_.Write("b,6.01,6.01\r\n");
    } else if (l == "H") {
      stock_count_ += 7;
      std::snprintf(buf, sizeof(buf), "h,%d,%d\r\n", stock_count_, -stock_count_);
      pty_.Write(buf);
      if (opt_.stray_lines && stock_count_ == 7 * 5) pty_.Write("Command not found\r\n");
    } else if (l == "N") {
      pty_.Write("n,1,2,3,4,5,6,7,1023\r\n");
    } else if (l == "O") {
      pty_.Write("o,500,501,502,503,504,505,506,507\r\n");
    } else if (l.rfind("D,", 0) == 0) {
      pty_.Write("d\r\n");
    } else if (l.rfind("L,", 0) == 0) {
      pty_.Write("l\r\n");
    } else if (!l.empty()) {
      pty_.Write("Command not found\r\n");
    }
  }
  void Loop() {
    uint64_t next_tel = khep::io::MonotonicUs();
    uint8_t buf[512];
    while (running_) {
      // No slave opener makes the master poll as hung up: do not spin.
      if (!pty_.WaitReadable(1)) usleep(500);
      size_t n = pty_.Read(buf, sizeof(buf));
      for (size_t i = 0; i < n; i++) {
        if (opt_.stock) {
          char c = static_cast<char>(buf[i]);
          if (c == '\n' || c == '\r') {
            OnLine(line_);
            line_.clear();
          } else {
            line_.push_back(c);
          }
          continue;
        }
        khep_frame f;
        enum khep_parse r = khep_parse_byte(&parser_, buf[i], &f);
        while (r != KHEP_PARSE_MORE) {
          if (r == KHEP_PARSE_FRAME) OnFrame(f);
          r = khep_parse_resume(&parser_, &f);
        }
      }
      if (!opt_.stock && opt_.stream_every_us > 0 && khep::io::MonotonicUs() >= next_tel) {
        next_tel += static_cast<uint64_t>(opt_.stream_every_us);
        t_ms_ += 20;
        SendTelemetry();
      }
    }
    if (!opt_.link_path.empty()) unlink(opt_.link_path.c_str());
  }

  Options opt_;
  khep::io::PtyMaster pty_;
  khep_parser parser_;
  std::atomic<bool> running_{true};
  std::atomic<uint32_t> t_ms_{0};
  std::thread thread_;
  std::mutex mu_;
  std::vector<HostFrame> frames_;
  std::vector<std::string> lines_;
  std::string line_;
  uint8_t seq_ = 0;
  int ignored_ = 0;
  int stock_count_ = 0;
  bool banner_sent_ = false;
};

}  // namespace khep::testing

#endif  // KHEP_TESTS_HOST_LINK_FAKE_ROBOT_HPP_
