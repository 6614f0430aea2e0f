// FakeSessionHost: a SessionHost with no port, for testing one Session
// alone. It keeps what the session wrote (the logged bytes and the wire
// bytes of each Transmit), what it logged and every call it made, and lets
// the test set the phase, the port state and the clock.
#ifndef KHEP_TESTS_HOST_LINK_FAKE_SESSION_HOST_HPP_
#define KHEP_TESTS_HOST_LINK_FAKE_SESSION_HOST_HPP_

#include <cstdint>
#include <string>
#include <vector>

#include "khep/link/session.hpp"

namespace khep::testing {

class FakeSessionHost : public link::SessionHost {
 public:
  struct Write {
    link::RecordKind kind;
    std::vector<uint8_t> logged;
    std::vector<uint8_t> wire;
  };

  uint64_t Now() const override { return now_us; }
  Phase phase() const override { return phase_; }
  bool port_open() const override { return open; }
  const link::RobotClock& robot_clock() const override { return clock; }
  void SetRobotTime(uint32_t t_ms) override {
    clock.t_ms = t_ms;
    clock.known = true;
  }
  uint64_t last_tx_us() const override { return last_tx; }
  link::LinkStats& counters() override { return stats; }
  bool Transmit(link::RecordKind kind, const uint8_t* data, size_t len,
                size_t logged_len) override {
    if (!open) return false;
    writes.push_back({kind, std::vector<uint8_t>(data, data + logged_len),
                      std::vector<uint8_t>(data, data + len)});
    last_tx = now_us;
    clock.at_tx_ms = clock.t_ms;
    return true;
  }
  void Emit(link::Record r) override { records.push_back(r); }
  void EmitReceived(link::Record r, const link::Message& m) override {
    records.push_back(r);
    received.push_back(m);
  }
  void Note(const std::string& text) override { notes.push_back(text); }
  void Heard(uint64_t now) override { heard_us = now; }
  void HandshakeDone(uint64_t now) override {
    (void)now;
    handshakes++;
    phase_ = Phase::kUp;
  }
  void Claim(link::Session* s) override { claimed = s; }
  void PeerReset(link::Session* s, const std::string& reason, uint64_t now) override {
    (void)now;
    reset_by = s;
    reset_reason = reason;
    phase_ = Phase::kHandshake;
  }
  void StopConfirmed() override { stops_confirmed++; }
  void Fatal(const std::string& why) override {
    fatal = why;
    phase_ = Phase::kFatal;
  }

  void set_phase(Phase p) { phase_ = p; }
  // The wire bytes of every write, as one string (stock lines).
  std::string WireText() const {
    std::string s;
    for (const Write& w : writes) s.append(w.wire.begin(), w.wire.end());
    return s;
  }

  uint64_t now_us = 0;
  bool open = true;
  link::RobotClock clock;
  uint64_t last_tx = 0;
  link::LinkStats stats;
  std::vector<Write> writes;
  std::vector<link::Record> records;
  std::vector<link::Message> received;
  std::vector<std::string> notes;
  uint64_t heard_us = 0;
  int handshakes = 0;
  link::Session* claimed = nullptr;
  link::Session* reset_by = nullptr;
  std::string reset_reason;
  int stops_confirmed = 0;
  std::string fatal;

 private:
  Phase phase_ = Phase::kHandshake;
};

}  // namespace khep::testing

#endif  // KHEP_TESTS_HOST_LINK_FAKE_SESSION_HOST_HPP_
