// BinarySession: the khep binary protocol (common/include/khep/proto.h)
// over SerialLink's port.
//   handshake  send REQUEST(HELLO); expect HELLO, then INFO. HELLO and
//              REQUEST are frozen, so a firmware of another protocol version
//              still answers, and a mismatch of version or schema hash is a
//              fatal error that names both sides' versions and hashes.
//   heartbeat  PING whenever nothing was sent for heartbeat_ms of robot
//              time (TELEMETRY t_ms) or of host time, so the firmware's
//              link watchdog (500 ms) stays fed even in fast simulation.
//   commands   every host-to-robot message but PING and REQUEST expects an
//              ACK (or NACK); after ack_timeout_ms it is sent again with a
//              new sequence number, at most max_retries times. A newer
//              command of the same id replaces an unacknowledged one.
//   stream     when the firmware's TELEMETRY period does not fit half the
//              baud rate (or telemetry_period_ms is set), SET_STREAM.
// Each frame is decoded once: its wire bytes go to the log, its message to
// the event.
#ifndef KHEP_HOST_LINK_BINARY_SESSION_HPP_
#define KHEP_HOST_LINK_BINARY_SESSION_HPP_

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "khep/link/protocol.hpp"
#include "khep/link/session.hpp"

namespace khep::link {

class BinarySession final : public Session {
 public:
  // host must outlive the session; options are copied.
  BinarySession(const SerialLinkOptions& options, SessionHost* host);

  Protocol protocol() const override { return Protocol::kBinary; }
  void Reset() override;
  void SendHandshake(int attempt, uint64_t now) override;
  void DescribeSession(SessionUp* up) const override;
  void OnSessionUp(uint64_t now) override;
  void OnSessionDown() override { pending_.clear(); }
  bool ListensDuringOtherHandshake() const override { return true; }
  void OnBytes(const uint8_t* data, size_t len, uint64_t now) override;
  void Tick(uint64_t now) override;
  bool Send(const Message& m, uint64_t now) override;
  Message StopMessage() const override;
  Message HoldMessage() const override;
  bool StopLost() const override;
  bool RequestFinalReport(uint64_t now) override;
  bool FinalReportIn() const override { return got_fw_stats_; }
  void ReportCounters(LinkStats* s) const override;

  // Commands sent and not yet acknowledged.
  size_t pending() const { return pending_.size(); }

 private:
  struct Pending {  // a command awaiting ACK
    Message message;
    uint8_t id = 0;
    uint8_t seq = 0;
    uint64_t sent_us = 0;
    uint32_t sent_robot_t_ms = 0;
    int tries = 0;
  };

  // Adds the parser's counters to parser_base_ and zeroes them.
  void FoldCounters();
  void OnFrame(const ::khep_frame& f, uint64_t now);
  bool SendFrame(const Message& m);
  void SendCommand(const Message& m, uint64_t now);

  SerialLinkOptions opt_;
  SessionHost* host_;
  FrameDecoder decoder_;
  LinkStats parser_base_;  // parser counters of earlier handshakes
  uint8_t tx_seq_ = 0;
  ::khep_hello hello_{};
  ::khep_info info_{};
  bool have_hello_ = false;
  std::vector<Pending> pending_;
  uint32_t ping_token_ = 0;
  std::deque<std::pair<uint32_t, uint64_t>> pings_;  // token, sent_us
  bool got_fw_stats_ = false;
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_BINARY_SESSION_HPP_
