// StockDriver: an unmodified Khepera II, through the ROM's ASCII protocol
// (khepera2-hardware.md section 4), over SerialLink's port. B is the
// handshake; then H, N and O are polled round-robin with up to
// stock_in_flight commands queued (the ROM answers in order), D goes out
// for wheel speeds ahead of the polls and L for LEDs. CR LF replies are
// parsed line by line; banners, echoes and "Command not found" lines are
// skipped and counted. Robot time is synthesised from host time, as the ROM
// has no clock to read.
#ifndef KHEP_HOST_LINK_STOCK_DRIVER_HPP_
#define KHEP_HOST_LINK_STOCK_DRIVER_HPP_

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "khep/link/session.hpp"

namespace khep::link {

class StockDriver final : public Session {
 public:
  // host must outlive the driver; options are copied.
  StockDriver(const SerialLinkOptions& options, SessionHost* host);

  Protocol protocol() const override { return Protocol::kStock; }
  void Reset() override;
  void Selected() override { Reset(); }
  void SendHandshake(int attempt, uint64_t now) override;
  void DescribeSession(SessionUp* up) const override { up->version = version_; }
  void OnSessionUp(uint64_t now) override;
  void OnSessionDown() override;
  void OnBytes(const uint8_t* data, size_t len, uint64_t now) override;
  void Tick(uint64_t now) override;
  // Ten replies in a row never came.
  bool Unresponsive() const override { return consecutive_timeouts_ >= 10; }
  bool Send(const Message& m, uint64_t now) override;
  Message StopMessage() const override { return Message(::khep_set_speed{0, 0}); }

  // Commands written whose replies have not come yet.
  size_t in_flight() const { return in_flight_.size(); }

 private:
  struct InFlight {   // a command awaiting its reply
    char letter = 0;  // expected reply letter (lower case)
    uint64_t sent_us = 0;
    bool stop = false;  // D,0,0
  };

  // Longest reply line kept; a longer one is counted as stray and dropped.
  static constexpr size_t kMaxLineBytes = 256;
  // Text of stray lines noted in the log per second of host time.
  static constexpr size_t kStrayNoteBytes = 256;

  void OnLine(const std::string& line, uint64_t now);
  // A line that answers nothing we asked: counted, and noted in the log
  // within kStrayNoteBytes a second (escaped, at most 48 bytes of it).
  void Stray(const std::string& line, uint64_t now);
  bool SendLine(const std::string& line, char reply, uint64_t now, bool stop = false);
  uint64_t ReplyTimeoutUs() const;

  SerialLinkOptions opt_;
  SessionHost* host_;
  std::string line_;  // the reply being read
  std::deque<InFlight> in_flight_;
  int poll_index_ = 0;
  std::optional<std::pair<int, int>> drive_;  // D to send next
  std::deque<std::pair<int, int>> leds_;      // L to send
  int consecutive_timeouts_ = 0;
  std::string version_;           // the B reply
  uint64_t stray_window_us_ = 0;  // start of the current note second
  size_t stray_noted_bytes_ = 0;  // note text written in it
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_STOCK_DRIVER_HPP_
