#include "khep/link/serial_link.hpp"

#include "khep/robot.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <type_traits>
#include <utility>

namespace khep::link {
namespace {

bool NeedsAck(uint8_t id) {
  return khep_msg_dir(id) == KHEP_DIR_H2R && id != KHEP_MSG_PING &&
         id != KHEP_MSG_REQUEST;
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
  const unsigned per_period = (KHEP_TELEMETRY_LEN + KHEP_FRAME_OVERHEAD) +
                              (KHEP_AMBIENT_LEN + KHEP_FRAME_OVERHEAD) / 5u;
  unsigned budget = static_cast<unsigned>(io::BytesPerSecond8N2(baud)) / 2u;
  unsigned ms = (per_period * 1000u + budget - 1u) / budget;
  ms = (ms + 9u) / 10u * 10u;
  return static_cast<uint16_t>(std::max(10u, ms));
}

}  // namespace

SerialLink::SerialLink(SerialLinkOptions options, RecordTap* tap,
                       uint64_t epoch_us)
    : opt_(std::move(options)), tap_(tap), epoch_us_(epoch_us) {
  attempt_ = opt_.protocol == Protocol::kStock ? Protocol::kStock
                                               : Protocol::kBinary;
}

SerialLink::~SerialLink() = default;

uint64_t SerialLink::Now() const { return io::MonotonicUs() - epoch_us_; }

const LinkStats& SerialLink::stats() const {
  const ::khep_parser& p = decoder_.counters();
  stats_.rx_bad_crc = parser_base_.rx_bad_crc + p.rx_bad_crc;
  stats_.rx_bad_len = parser_base_.rx_bad_len + p.rx_bad_len;
  stats_.rx_unknown_id = parser_base_.rx_unknown_id + p.rx_unknown_id;
  stats_.rx_seq_gaps = parser_base_.rx_seq_gaps + p.rx_seq_gaps;
  stats_.rx_skipped = parser_base_.rx_skipped + p.rx_skipped;
  return stats_;
}

void SerialLink::AccumulateParser() {
  stats();
  parser_base_.rx_bad_crc = stats_.rx_bad_crc;
  parser_base_.rx_bad_len = stats_.rx_bad_len;
  parser_base_.rx_unknown_id = stats_.rx_unknown_id;
  parser_base_.rx_seq_gaps = stats_.rx_seq_gaps;
  parser_base_.rx_skipped = stats_.rx_skipped;
  decoder_.Reset();
}

void SerialLink::Stamp(Record* r) {
  r->host_us = Now();
  if (!r->has_robot_t && have_robot_t_ && r->kind != RecordKind::kRxLine) {
    r->has_robot_t = true;
    r->robot_t_ms = robot_t_ms_;
  }
  if (tap_) {
    tap_->OnRecord(*r);
  }
}

void SerialLink::Emit(Record r) {
  Stamp(&r);
  if (std::optional<LinkEvent> e = assembler_.Assemble(r)) {
    events_.push_back(std::move(*e));
  }
}

void SerialLink::EmitReceived(Record r, const Message& m) {
  Stamp(&r);
  events_.push_back(assembler_.AssembleReceived(m));
}

void SerialLink::MarkShutdown() { Emit(MakeShutdownRecord(ShutdownPhase::kBegin)); }

void SerialLink::Note(const std::string& text) {
  Emit(MakeTextEvent(EventType::kNote, text));
}

void SerialLink::Fatal(const std::string& why) {
  error_ = why;
  Note("fatal: " + why);
  if (state_ == State::kUp) {
    EndSession(why, Now());
  }
  state_ = State::kFatal;
  port_.Close();
}

io::IoError SerialLink::Open() {
  io::IoError e = port_.Open(opt_.port, opt_.baud);
  if (!e.ok()) {
    return e;
  }
  Note("opened " + opt_.port + " at " + std::to_string(opt_.baud) +
       " baud 8N2, protocol " + ProtocolName(opt_.protocol));
  StartHandshake(Now());
  return e;
}

void SerialLink::PortFailed(const io::IoError& e) {
  uint64_t now = Now();
  Note("port failure: " + e.message);
  port_.Close();
  if (state_ == State::kUp) {
    EndSession(e.message, now);
  } else if (down_since_us_ == 0) {
    down_since_us_ = now;
  }
  state_ = State::kClosed;
  backoff_ms_ = opt_.reopen_min_ms;
  reopen_at_us_ = now + static_cast<uint64_t>(backoff_ms_) * 1000u;
  last_open_error_.clear();
}

void SerialLink::TryReopen(uint64_t now) {
  stats_.reopen_attempts++;
  io::IoError e = port_.Open(opt_.port, opt_.baud);
  if (e.ok()) {
    reopened_us_ = now;
    Note("port reopened after " +
         std::to_string((now - down_since_us_) / 1000u) + " ms, " +
         std::to_string(stats_.reopen_attempts) + " attempts so far");
    StartHandshake(now);
    return;
  }
  if (e.message != last_open_error_) {
    Note("reopen failed (will retry): " + e.message);
    last_open_error_ = e.message;
  }
  backoff_ms_ = std::min(opt_.reopen_max_ms, std::max(1, backoff_ms_) * 2);
  reopen_at_us_ = now + static_cast<uint64_t>(backoff_ms_) * 1000u;
}

void SerialLink::StartHandshake(uint64_t now) {
  if (reopened_us_ == 0) {
    reopened_us_ = now;
  }
  state_ = State::kHandshake;
  tries_ = 0;
  attempt_ = opt_.protocol == Protocol::kStock ? Protocol::kStock
                                               : Protocol::kBinary;
  AccumulateParser();
  line_.clear();
  in_flight_.clear();
  pending_.clear();
  pings_.clear();
  have_hello_ = false;
  last_rx_us_ = now;
  SendHandshake(now);
}

void SerialLink::SendHandshake(uint64_t now) {
  if (tries_ >= opt_.handshake_tries) {
    tries_ = 0;
    if (opt_.protocol == Protocol::kAuto) {
      attempt_ = attempt_ == Protocol::kBinary ? Protocol::kStock
                                               : Protocol::kBinary;
      in_flight_.clear();
      line_.clear();
    }
  }
  tries_++;
  last_try_us_ = now;
  if (attempt_ == Protocol::kBinary) {
    ::khep_request req{};
    req.what = KHEP_REQUEST_HELLO;
    SendFrame(Message(req), now);
  } else {
    in_flight_.clear();
    // A bare LF ends whatever partial line the ROM holds; its answer, if
    // any, is skipped as a stray line.
    if (tries_ == 1) {
      SendLine("", 0, now);
    }
    SendLine("B", 'b', now);
  }
}

void SerialLink::EndSession(const std::string& reason, uint64_t now) {
  stats_.disconnects++;
  down_since_us_ = now;
  reopened_us_ = 0;
  pending_.clear();
  in_flight_.clear();
  drive_.reset();
  Emit(MakeSessionDownRecord(reason));
}

void SerialLink::BeginSession(uint64_t now) {
  SessionUp up;
  up.protocol = attempt_;
  if (attempt_ == Protocol::kBinary) {
    up.hello = hello_;
    up.info = info_;
  }
  if (ever_up_ && down_since_us_ != 0) {
    up.gap_ms = static_cast<uint32_t>((now - down_since_us_) / 1000u);
    stats_.last_gap_ms = up.gap_ms;
    stats_.down_ms_total += up.gap_ms;
  }
  if (reopened_us_ != 0) {
    stats_.last_reconnect_ms = (now - reopened_us_) / 1000u;
  }
  down_since_us_ = 0;
  ever_up_ = true;
  state_ = State::kUp;
  stats_.sessions++;
  consecutive_timeouts_ = 0;
  last_rx_us_ = now;
  if (attempt_ == Protocol::kStock) {
    up.version = stock_version_;
  }
  Emit(MakeSessionUpRecord(up));
  if (attempt_ == Protocol::kBinary) {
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
}

bool SerialLink::Transmit(RecordKind kind, const uint8_t* data, size_t len) {
  if (!port_.is_open()) {
    return false;
  }
  Record r;
  r.kind = kind;
  r.data.assign(data, data + len);
  Emit(std::move(r));
  std::vector<uint8_t> wire(data, data + len);
  if (kind == RecordKind::kTxLine) {
    wire.push_back('\n');
  }
  io::IoError e = port_.Write(wire.data(), wire.size(), 200);
  if (!e.ok()) {
    PortFailed(e);
    return false;
  }
  stats_.tx_bytes += wire.size();
  stats_.tx_frames++;
  last_tx_us_ = Now();
  robot_t_at_tx_ms_ = robot_t_ms_;
  return true;
}

// ---- binary ----

bool SerialLink::SendFrame(const Message& m, uint64_t now) {
  (void)now;
  EncodedFrame f = Encode(m, tx_seq_++);
  if (std::holds_alternative<::khep_ping>(m)) {
    stats_.pings++;
  }
  return Transmit(RecordKind::kTxFrame, f.data(), f.size);
}

void SerialLink::SendCommand(const Message& m, uint64_t now) {
  uint8_t id = IdOf(m);
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(),
                                [id](const Pending& p) { return p.id == id; }),
                 pending_.end());
  Pending p;
  p.message = m;
  p.id = id;
  p.seq = tx_seq_;
  p.sent_us = now;
  p.sent_robot_t_ms = robot_t_ms_;
  p.tries = 1;
  if (SendFrame(m, now) && state_ == State::kUp) {
    pending_.push_back(std::move(p));
  }
}

void SerialLink::OnFrame(const ::khep_frame& f, uint64_t now) {
  if (state_ == State::kFatal || !port_.is_open()) {
    return;  // the rest of this read is not ours to act on
  }
  std::optional<Message> m = Decode(f);
  if (!m) {
    return;  // the parser only delivers valid frames; defensive
  }
  stats_.rx_frames++;
  last_rx_us_ = now;
  Record r = MakeFrameRecord(RecordKind::kRxFrame, f);
  if (std::optional<uint32_t> t = MessageTime(*m)) {
    robot_t_ms_ = *t;
    have_robot_t_ = true;
    r.has_robot_t = true;
    r.robot_t_ms = *t;
  }
  EmitReceived(std::move(r), *m);

  if (state_ == State::kHandshake && attempt_ != Protocol::kBinary) {
    attempt_ = Protocol::kBinary;  // auto: a binary peer spoke up
    tries_ = 0;
  }
  if (const auto* hello = std::get_if<::khep_hello>(&*m)) {
    if (hello->proto_version != KHEP_PROTO_VERSION ||
        hello->schema_hash != KHEP_SCHEMA_HASH) {
      Fatal("protocol mismatch: the robot speaks khep protocol v" +
            std::to_string(hello->proto_version) + " (schema " +
            Hex32(hello->schema_hash) + ", firmware " +
            FwVersion(hello->fw_version) + "), khepd speaks v" +
            std::to_string(KHEP_PROTO_VERSION) + " (schema " +
            Hex32(KHEP_SCHEMA_HASH) +
            "); flash a firmware built from the same tree as khepd");
      return;
    }
    hello_ = *hello;
    have_hello_ = true;
    if (state_ == State::kUp && hello->boot_reason == KHEP_BOOT_POWER_ON) {
      EndSession("robot reset (HELLO at boot)", now);
      state_ = State::kHandshake;
      tries_ = 0;
      last_try_us_ = now;
      attempt_ = Protocol::kBinary;
    }
    return;
  }
  if (const auto* info = std::get_if<::khep_info>(&*m)) {
    info_ = *info;
    if (state_ == State::kHandshake && have_hello_) {
      BeginSession(now);
    }
    return;
  }
  if (const auto* ack = std::get_if<::khep_ack>(&*m)) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->id == ack->id && it->seq == ack->seq) {
        stats_.acks++;
        stats_.rtt.Add((now - it->sent_us));
        if (it->id == KHEP_MSG_STOP) {
          stop_confirmed_ = true;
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
        stats_.nacks++;
        Note(std::string("NACK for ") + khep_msg_name(it->id) + " seq " +
             std::to_string(it->seq) + ", reason " +
             std::to_string(nack->reason));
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
        stats_.pongs++;
        stats_.rtt.Add(now - it->second);
        pings_.erase(pings_.begin(), it + 1);
        break;
      }
    }
    return;
  }
}

void SerialLink::BinaryTick(uint64_t now) {
  if (state_ != State::kUp) {
    return;
  }
  const uint32_t period = info_.period_ms ? info_.period_ms : 20u;
  for (size_t i = 0; i < pending_.size();) {
    Pending& p = pending_[i];
    // Plus four longest frames' time on the line: at 9600 baud the ACK may
    // queue behind telemetry in the firmware's TX ring.
    const uint64_t line_us = 4u * KHEP_MAX_FRAME * 1000000u /
                             static_cast<uint64_t>(io::BytesPerSecond8N2(opt_.baud));
    bool host_late = now - p.sent_us >=
                     static_cast<uint64_t>(opt_.ack_timeout_ms) * 1000u + line_us;
    bool robot_late = have_robot_t_ &&
                      robot_t_ms_ - p.sent_robot_t_ms >=
                          static_cast<uint32_t>(opt_.ack_timeout_ms) + 2u * period +
                              static_cast<uint32_t>(line_us / 1000u);
    if (!host_late && !robot_late) {
      i++;
      continue;
    }
    if (p.tries > opt_.max_retries) {
      stats_.cmd_failed++;
      Note(std::string("no ACK for ") + khep_msg_name(p.id) + " after " +
           std::to_string(p.tries) + " tries");
      pending_.erase(pending_.begin() + static_cast<long>(i));
      continue;
    }
    stats_.retries++;
    p.tries++;
    p.seq = tx_seq_;
    p.sent_us = now;
    p.sent_robot_t_ms = robot_t_ms_;
    Message copy = p.message;
    if (!SendFrame(copy, now)) {
      return;  // port failed; pending_ was cleared
    }
    i++;
  }
  bool host_quiet = now - last_tx_us_ >=
                    static_cast<uint64_t>(opt_.heartbeat_ms) * 1000u;
  bool robot_quiet = have_robot_t_ && robot_t_ms_ - robot_t_at_tx_ms_ >=
                                          static_cast<uint32_t>(opt_.heartbeat_ms);
  if (host_quiet || robot_quiet) {
    ::khep_ping ping{};
    ping.token = ++ping_token_;
    pings_.emplace_back(ping.token, now);
    if (pings_.size() > 16) {
      pings_.pop_front();
    }
    SendFrame(Message(ping), now);
  }
}

// ---- stock ----

uint64_t SerialLink::StockReplyTimeoutUs() const {
  // Two command lines and the longest reply (n or o: 8 values of 4 digits)
  // at the baud rate, twice over, plus the ROM's own latency.
  const uint64_t bytes = 2u * 12u + 44u;
  const uint64_t bps = static_cast<uint64_t>(io::BytesPerSecond8N2(opt_.baud));
  return 50000u + 2u * bytes * 1000000u / bps;
}

bool SerialLink::SendLine(const std::string& line, char reply, uint64_t now,
                          bool stop) {
  if (!Transmit(RecordKind::kTxLine,
                reinterpret_cast<const uint8_t*>(line.data()), line.size())) {
    return false;
  }
  if (reply != 0) {
    in_flight_.push_back(InFlight{reply, now, stop});
  }
  return true;
}

void SerialLink::OnLine(const std::string& line, uint64_t now) {
  Record r;
  r.kind = RecordKind::kRxLine;
  r.data.assign(line.begin(), line.end());
  r.has_robot_t = true;
  r.robot_t_ms = static_cast<uint32_t>(now / 1000u);
  std::optional<StockReply> reply = ParseStockReply(line);
  if (reply) {
    robot_t_ms_ = r.robot_t_ms;
    have_robot_t_ = true;
  }
  Emit(std::move(r));
  if (!reply) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) {
      stats_.stock_stray++;
    }
    return;
  }
  if (reply->letter == 'b' && state_ == State::kHandshake && attempt_ == Protocol::kStock) {
    // A B reply ends the handshake even if it came after its timeout.
    in_flight_.clear();
    stats_.rx_frames++;
    last_rx_us_ = now;
    stock_version_ = line;
    BeginSession(now);
    return;
  }
  auto it = std::find_if(in_flight_.begin(), in_flight_.end(),
                         [&](const InFlight& f) { return f.letter == reply->letter; });
  if (it == in_flight_.end()) {
    stats_.stock_stray++;
    return;
  }
  stats_.stock_timeouts += static_cast<uint64_t>(it - in_flight_.begin());
  stats_.rx_frames++;
  stats_.rtt.Add(now - it->sent_us);
  bool stop = it->stop;
  in_flight_.erase(in_flight_.begin(), it + 1);
  last_rx_us_ = now;
  consecutive_timeouts_ = 0;
  if (stop) {
    stop_confirmed_ = true;
  }
}

void SerialLink::StockTick(uint64_t now) {
  while (!in_flight_.empty() &&
         now - in_flight_.front().sent_us > StockReplyTimeoutUs()) {
    in_flight_.pop_front();
    if (state_ == State::kUp) {
      stats_.stock_timeouts++;
      consecutive_timeouts_++;
    }
  }
  if (state_ != State::kUp) {
    return;
  }
  while (port_.is_open() &&
         static_cast<int>(in_flight_.size()) < opt_.stock_in_flight) {
    if (drive_) {
      auto [l, r] = *drive_;
      drive_.reset();
      if (!SendLine("D," + std::to_string(l) + "," + std::to_string(r), 'd',
                    now, l == 0 && r == 0)) {
        return;
      }
      continue;
    }
    if (!leds_.empty()) {
      auto [led, action] = leds_.front();
      leds_.pop_front();
      if (!SendLine("L," + std::to_string(led) + "," + std::to_string(action),
                    'l', now)) {
        return;
      }
      continue;
    }
    static const char* const kPoll[] = {"H", "N", "O"};
    static const char kReply[] = {'h', 'n', 'o'};
    int i = poll_index_;
    poll_index_ = (poll_index_ + 1) % 3;
    if (!SendLine(kPoll[i], kReply[i], now)) {
      return;
    }
  }
}

// ---- common ----

void SerialLink::ReadAvailable(uint64_t now) {
  uint8_t buf[4096];
  for (;;) {
    io::ReadResult rr = port_.Read(buf, sizeof(buf));
    if (!rr.error.ok()) {
      PortFailed(rr.error);
      return;
    }
    if (rr.n == 0) {
      return;
    }
    stats_.rx_bytes += rr.n;
    bool lines = attempt_ == Protocol::kStock;
    if (!lines || state_ == State::kHandshake) {
      // In auto mode a binary frame during the stock attempt wins.
      decoder_.Feed(buf, rr.n,
                    [&](const ::khep_frame& f) { OnFrame(f, now); });
      if (state_ == State::kFatal || !port_.is_open()) {
        return;
      }
      lines = attempt_ == Protocol::kStock;
    }
    if (lines) {
      for (size_t i = 0; i < rr.n; i++) {
        char c = static_cast<char>(buf[i]);
        if (c == '\n' || c == '\r') {
          if (!line_.empty()) {
            std::string l;
            l.swap(line_);
            OnLine(l, now);
            if (!port_.is_open()) {
              return;
            }
          }
        } else if (line_.size() < 256) {
          line_.push_back(c);
        } else {
          stats_.stock_stray++;
          line_.clear();
        }
      }
    }
  }
}

void SerialLink::Tick(uint64_t now) {
  if (state_ == State::kHandshake) {
    if (now - last_try_us_ >=
        static_cast<uint64_t>(opt_.handshake_timeout_ms) * 1000u) {
      SendHandshake(now);
    }
  } else if (state_ == State::kUp) {
    if (now - last_rx_us_ >= static_cast<uint64_t>(opt_.silence_ms) * 1000u ||
        consecutive_timeouts_ >= 10) {
      EndSession("robot silent for " +
                     std::to_string((now - last_rx_us_) / 1000u) + " ms",
                 now);
      StartHandshake(now);
      return;
    }
    if (attempt_ == Protocol::kBinary) {
      BinaryTick(now);
    } else {
      StockTick(now);
    }
  }
  if (state_ == State::kHandshake && attempt_ == Protocol::kStock) {
    StockTick(now);  // expire the B reply
  }
  if (now - last_stats_us_ >= static_cast<uint64_t>(opt_.stats_every_ms) * 1000u) {
    last_stats_us_ = now;
    Emit(MakeTextEvent(EventType::kStats, stats().ToString()));
  }
}

std::optional<LinkEvent> SerialLink::Poll(int timeout_ms) {
  uint64_t deadline = Now() + static_cast<uint64_t>(std::max(0, timeout_ms)) * 1000u;
  for (;;) {
    if (!events_.empty()) {
      LinkEvent e = std::move(events_.front());
      events_.pop_front();
      return e;
    }
    uint64_t now = Now();
    if (state_ == State::kFatal || now >= deadline) {
      return std::nullopt;
    }
    if (state_ == State::kClosed) {
      if (now >= reopen_at_us_) {
        TryReopen(now);
      } else {
        uint64_t wake = std::min(reopen_at_us_, deadline);
        usleep(static_cast<useconds_t>(std::min<uint64_t>(wake - now, 10000u)));
      }
      continue;
    }
    int wait_ms = static_cast<int>(std::min<uint64_t>((deadline - now + 999u) / 1000u, 5u));
    if (port_.WaitReadable(wait_ms)) {
      ReadAvailable(Now());
    }
    if (state_ != State::kClosed && state_ != State::kFatal) {
      Tick(Now());
    }
  }
}

bool SerialLink::Send(const Message& m) {
  if (state_ != State::kUp) {
    return false;
  }
  uint64_t now = Now();
  if (attempt_ == Protocol::kBinary) {
    if (DirOf(m) != KHEP_DIR_H2R) {
      return false;
    }
    if (NeedsAck(IdOf(m))) {
      SendCommand(m, now);
    } else {
      SendFrame(m, now);
    }
    return true;
  }
  if (const auto* s = std::get_if<::khep_set_speed>(&m)) {
    drive_ = std::make_pair(static_cast<int>(s->left), static_cast<int>(s->right));
  } else if (std::holds_alternative<::khep_stop>(m)) {
    drive_ = std::make_pair(0, 0);
  } else if (const auto* led = std::get_if<::khep_led>(&m)) {
    leds_.emplace_back(led->led, led->action);
  } else {
    return false;
  }
  StockTick(now);
  return true;
}

bool SerialLink::StopWheels(int timeout_ms) {
  stop_confirmed_ = false;
  uint64_t deadline = Now() + static_cast<uint64_t>(timeout_ms) * 1000u;
  bool sent = false;
  while (!stop_confirmed_ && Now() < deadline && state_ != State::kFatal) {
    if (!sent && state_ == State::kUp) {
      if (attempt_ == Protocol::kBinary) {
        ::khep_stop stop{};
        stop.reason = KHEP_STOP_SHUTDOWN;
        sent = Send(Message(stop));
      } else {
        sent = Send(Message(::khep_set_speed{0, 0}));
      }
    }
    if (sent && state_ == State::kUp && attempt_ == Protocol::kBinary) {
      bool still_pending = std::any_of(pending_.begin(), pending_.end(),
                                       [](const Pending& p) { return p.id == KHEP_MSG_STOP; });
      if (!still_pending && !stop_confirmed_) {
        sent = false;  // given up or lost with the session: send again
      }
    }
    if (sent && state_ != State::kUp) {
      sent = false;
    }
    Poll(5);
    events_.clear();  // the daemon is exiting: events are in the log
  }
  if (state_ == State::kUp && attempt_ == Protocol::kBinary) {
    // The firmware's own link counters, for the log (khepd log info).
    got_fw_stats_ = false;
    ::khep_request req{};
    req.what = KHEP_REQUEST_STATS;
    SendFrame(Message(req), Now());
    uint64_t until = Now() + 200000u;
    while (!got_fw_stats_ && state_ == State::kUp && Now() < until) {
      Poll(5);
      events_.clear();
    }
  }
  Emit(MakeShutdownRecord(stop_confirmed_ ? ShutdownPhase::kConfirmed
                                         : ShutdownPhase::kUnconfirmed));
  Emit(MakeTextEvent(EventType::kStats, stats().ToString()));
  return stop_confirmed_;
}

}  // namespace khep::link
