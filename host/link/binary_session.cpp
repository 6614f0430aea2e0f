#include "khep/link/binary_session.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "khep/io/serial_port.hpp"
#include "khep/robot.h"

namespace khep::link {
namespace {

bool NeedsAck(uint8_t id) {
  return khep_msg_dir(id) == KHEP_DIR_H2R && id != KHEP_MSG_PING && id != KHEP_MSG_REQUEST;
}

std::string Hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%08x", v);
  return buf;
}

std::string FwVersion(uint16_t v) {
  return std::to_string(v >> 8) + "." + std::to_string(v & 0xff);
}

// Smallest TELEMETRY period (multiple of 10 ms) whose frames, plus an
// AMBIENT every 5th, use at most half of the link.
uint16_t MinPeriodForBaud(int baud) {
  const unsigned per_period =
      (KHEP_TELEMETRY_LEN + KHEP_FRAME_OVERHEAD) + (KHEP_AMBIENT_LEN + KHEP_FRAME_OVERHEAD) / 5u;
  unsigned budget = static_cast<unsigned>(io::BytesPerSecond8N2(baud)) / 2u;
  unsigned ms = (per_period * 1000u + budget - 1u) / budget;
  ms = (ms + 9u) / 10u * 10u;
  return static_cast<uint16_t>(std::max(10u, ms));
}

}  // namespace

BinarySession::BinarySession(const SerialLinkOptions& options, SessionHost* host)
    : opt_(options), host_(host) {}

void BinarySession::FoldCounters() {
  const ::khep_parser& p = decoder_.counters();
  parser_base_.rx_bad_crc += p.rx_bad_crc;
  parser_base_.rx_bad_len += p.rx_bad_len;
  parser_base_.rx_unknown_id += p.rx_unknown_id;
  parser_base_.rx_seq_gaps += p.rx_seq_gaps;
  parser_base_.rx_skipped += p.rx_skipped;
  decoder_.ResetCounters();
}

void BinarySession::Reset() {
  // The parser starts clean on every handshake; its counters carry on.
  FoldCounters();
  decoder_.Reset();
  pending_.clear();
  pings_.clear();
  have_hello_ = false;
}

void BinarySession::ReportCounters(LinkStats* s) const {
  const ::khep_parser& p = decoder_.counters();
  s->rx_bad_crc = parser_base_.rx_bad_crc + p.rx_bad_crc;
  s->rx_bad_len = parser_base_.rx_bad_len + p.rx_bad_len;
  s->rx_unknown_id = parser_base_.rx_unknown_id + p.rx_unknown_id;
  s->rx_seq_gaps = parser_base_.rx_seq_gaps + p.rx_seq_gaps;
  s->rx_skipped = parser_base_.rx_skipped + p.rx_skipped;
}

void BinarySession::SendHandshake(int attempt, uint64_t now) {
  (void)attempt;
  (void)now;
  ::khep_request req{};
  req.what = KHEP_REQUEST_HELLO;
  SendFrame(Message(req));
}

void BinarySession::DescribeSession(SessionUp* up) const {
  up->hello = hello_;
  up->info = info_;
}

void BinarySession::OnSessionUp(uint64_t now) {
  uint16_t min_period = MinPeriodForBaud(opt_.baud);
  uint16_t want = opt_.telemetry_period_ms;
  if (want == 0 && (info_.period_ms == 0 || info_.period_ms < min_period)) {
    want = std::max<uint16_t>(min_period, static_cast<uint16_t>(KHEP_TELEMETRY_PERIOD_MS));
  }
  if (want != 0 && want != info_.period_ms) {
    ::khep_set_stream s{};
    s.period_ms = want;
    s.flags = static_cast<uint8_t>(info_.stream_flags | KHEP_STREAM_TELEMETRY);
    s.ambient_every = info_.ambient_every;
    SendCommand(Message(s), now);
  }
}

bool BinarySession::SendFrame(const Message& m) {
  EncodedFrame f = Encode(m, tx_seq_++);
  if (std::holds_alternative<::khep_ping>(m)) {
    host_->counters().pings++;
  }
  return host_->Transmit(RecordKind::kTxFrame, f.data(), f.size, f.size);
}

void BinarySession::SendCommand(const Message& m, uint64_t now) {
  uint8_t id = IdOf(m);
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                [id](const Pending& p) { return p.id == id; }),
                 pending_.end());
  Pending p;
  p.message = m;
  p.id = id;
  p.seq = tx_seq_;
  p.sent_us = now;
  p.sent_robot_t_ms = host_->robot_clock().t_ms;
  p.tries = 1;
  if (SendFrame(m) && host_->phase() == SessionHost::Phase::kUp) {
    pending_.push_back(std::move(p));
  }
}

bool BinarySession::Send(const Message& m, uint64_t now) {
  if (DirOf(m) != KHEP_DIR_H2R) {
    return false;
  }
  if (NeedsAck(IdOf(m))) {
    SendCommand(m, now);
  } else {
    SendFrame(m);
  }
  return true;
}

Message BinarySession::StopMessage() const {
  ::khep_stop stop{};
  stop.reason = KHEP_STOP_SHUTDOWN;
  return Message(stop);
}

Message BinarySession::HoldMessage() const {
  ::khep_stop stop{};
  stop.reason = KHEP_STOP_HOST;
  return Message(stop);
}

bool BinarySession::StopLost() const {
  return std::none_of(pending_.begin(), pending_.end(),
                      [](const Pending& p) { return p.id == KHEP_MSG_STOP; });
}

bool BinarySession::RequestFinalReport(uint64_t now) {
  (void)now;
  // The firmware's own link counters, for the log (khepd log info).
  got_fw_stats_ = false;
  ::khep_request req{};
  req.what = KHEP_REQUEST_STATS;
  SendFrame(Message(req));
  return true;
}

void BinarySession::OnBytes(const uint8_t* data, size_t len, uint64_t now) {
  decoder_.Feed(data, len, [&](const ::khep_frame& f) { OnFrame(f, now); });
  // The C parser counts in 32 bits: a flood wraps rx_skipped in minutes.
  if (decoder_.counters().rx_skipped > 0x80000000u) {
    FoldCounters();
  }
}

void BinarySession::OnFrame(const ::khep_frame& f, uint64_t now) {
  if (host_->phase() == SessionHost::Phase::kFatal || !host_->port_open()) {
    return;  // the rest of this read is not ours to act on
  }
  std::optional<Message> m = Decode(f);
  if (!m) {
    return;  // the parser only delivers valid frames; defensive
  }
  LinkStats& stats = host_->counters();
  stats.rx_frames++;
  stats.rx_accepted_bytes += f.len + KHEP_FRAME_OVERHEAD;
  host_->Heard(now);
  Record r = MakeFrameRecord(RecordKind::kRxFrame, f);
  if (std::optional<uint32_t> t = MessageTime(*m)) {
    host_->SetRobotTime(*t);
    r.has_robot_t = true;
    r.robot_t_ms = *t;
  }
  host_->EmitReceived(std::move(r), *m);

  if (host_->phase() == SessionHost::Phase::kHandshake) {
    host_->Claim(this);  // auto: a binary peer spoke up
  }
  if (const auto* hello = std::get_if<::khep_hello>(&*m)) {
    if (hello->proto_version != KHEP_PROTO_VERSION || hello->schema_hash != KHEP_SCHEMA_HASH) {
      host_->Fatal("protocol mismatch: the robot speaks khep protocol v" +
                   std::to_string(hello->proto_version) + " (schema " + Hex32(hello->schema_hash) +
                   ", firmware " + FwVersion(hello->fw_version) + "), khepd speaks v" +
                   std::to_string(KHEP_PROTO_VERSION) + " (schema " + Hex32(KHEP_SCHEMA_HASH) +
                   "); flash a firmware built from the same tree as khepd");
      return;
    }
    hello_ = *hello;
    have_hello_ = true;
    if (host_->phase() == SessionHost::Phase::kUp && hello->boot_reason == KHEP_BOOT_POWER_ON) {
      host_->PeerReset(this, "robot reset (HELLO at boot)", now);
    }
    return;
  }
  if (const auto* info = std::get_if<::khep_info>(&*m)) {
    info_ = *info;
    if (host_->phase() == SessionHost::Phase::kHandshake && have_hello_) {
      host_->HandshakeDone(now);
    }
    return;
  }
  if (const auto* ack = std::get_if<::khep_ack>(&*m)) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->id == ack->id && it->seq == ack->seq) {
        stats.acks++;
        stats.rtt.Add((now - it->sent_us));
        if (it->id == KHEP_MSG_STOP) {
          host_->StopConfirmed();
        }
        pending_.erase(it);
        break;
      }
    }
    return;
  }
  if (const auto* nack = std::get_if<::khep_nack>(&*m)) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->id == nack->id && it->seq == nack->seq) {
        stats.nacks++;
        host_->Note(std::string("NACK for ") + khep_msg_name(it->id) + " seq " +
                    std::to_string(it->seq) + ", reason " + std::to_string(nack->reason));
        pending_.erase(it);
        break;
      }
    }
    return;
  }
  if (std::holds_alternative<::khep_stats>(*m)) {
    got_fw_stats_ = true;
    return;
  }
  if (const auto* pong = std::get_if<::khep_pong>(&*m)) {
    for (auto it = pings_.begin(); it != pings_.end(); ++it) {
      if (it->first == pong->token) {
        stats.pongs++;
        stats.rtt.Add(now - it->second);
        pings_.erase(pings_.begin(), it + 1);
        break;
      }
    }
    return;
  }
}

void BinarySession::Tick(uint64_t now) {
  if (host_->phase() != SessionHost::Phase::kUp) {
    return;
  }
  const RobotClock& clock = host_->robot_clock();
  LinkStats& stats = host_->counters();
  const uint32_t period = info_.period_ms ? info_.period_ms : 20u;
  for (size_t i = 0; i < pending_.size();) {
    Pending& p = pending_[i];
    // Plus four longest frames' time on the line: at 9600 baud the ACK may
    // queue behind telemetry in the firmware's TX ring.
    const uint64_t line_us =
        4u * KHEP_MAX_FRAME * 1000000u / static_cast<uint64_t>(io::BytesPerSecond8N2(opt_.baud));
    bool host_late =
        now - p.sent_us >= static_cast<uint64_t>(opt_.ack_timeout_ms) * 1000u + line_us;
    bool robot_late = clock.known && clock.t_ms - p.sent_robot_t_ms >=
                                         static_cast<uint32_t>(opt_.ack_timeout_ms) + 2u * period +
                                             static_cast<uint32_t>(line_us / 1000u);
    if (!host_late && !robot_late) {
      i++;
      continue;
    }
    if (p.tries > opt_.max_retries) {
      stats.cmd_failed++;
      host_->Note(std::string("no ACK for ") + khep_msg_name(p.id) + " after " +
                  std::to_string(p.tries) + " tries");
      pending_.erase(pending_.begin() + static_cast<long>(i));
      continue;
    }
    stats.retries++;
    p.tries++;
    p.seq = tx_seq_;
    p.sent_us = now;
    p.sent_robot_t_ms = clock.t_ms;
    Message copy = p.message;
    if (!SendFrame(copy)) {
      return;  // port failed; pending_ was cleared
    }
    i++;
  }
  bool host_quiet = now - host_->last_tx_us() >= static_cast<uint64_t>(opt_.heartbeat_ms) * 1000u;
  bool robot_quiet =
      clock.known && clock.t_ms - clock.at_tx_ms >= static_cast<uint32_t>(opt_.heartbeat_ms);
  if (host_quiet || robot_quiet) {
    ::khep_ping ping{};
    ping.token = ++ping_token_;
    pings_.emplace_back(ping.token, now);
    if (pings_.size() > 16) {
      pings_.pop_front();
    }
    SendFrame(Message(ping));
  }
}

}  // namespace khep::link
