#include "khep/link/serial_link.hpp"

#include <unistd.h>

#include <algorithm>
#include <utility>
#include <vector>

namespace khep::link {

SerialLink::SerialLink(SerialLinkOptions options, RecordTap* tap, uint64_t epoch_us)
    : opt_(std::move(options)),
      tap_(tap),
      epoch_us_(epoch_us),
      binary_(opt_, this),
      stock_(opt_, this),
      active_(FirstSession()) {}

SerialLink::~SerialLink() = default;

Session* SerialLink::FirstSession() {
  if (opt_.protocol == Protocol::kStock) {
    return &stock_;
  }
  return &binary_;
}

uint64_t SerialLink::Now() const { return io::MonotonicUs() - epoch_us_; }

const LinkStats& SerialLink::stats() const {
  binary_.ReportCounters(&stats_);
  stock_.ReportCounters(&stats_);
  return stats_;
}

void SerialLink::SetRobotTime(uint32_t t_ms) {
  clock_.t_ms = t_ms;
  clock_.known = true;
}

void SerialLink::Stamp(Record* r) {
  r->host_us = Now();
  if (!r->has_robot_t && clock_.known && r->kind != RecordKind::kRxLine) {
    r->has_robot_t = true;
    r->robot_t_ms = clock_.t_ms;
  }
  if (tap_) {
    tap_->OnRecord(*r);
  }
}

void SerialLink::Emit(Record r) {
  Stamp(&r);
  if (std::optional<LinkEvent> e = assembler_.Assemble(r)) {
    events_.push_back({std::move(*e), read_us_});
  }
}

void SerialLink::EmitReceived(Record r, const Message& m) {
  Stamp(&r);
  events_.push_back({assembler_.AssembleReceived(m), read_us_});
}

void SerialLink::MarkShutdown() { Emit(MakeShutdownRecord(ShutdownPhase::kBegin)); }

void SerialLink::Note(const std::string& text) { Emit(MakeTextEvent(EventType::kNote, text)); }

void SerialLink::Fatal(const std::string& why) {
  error_ = why;
  Note("fatal: " + why);
  if (state_ == Phase::kUp) {
    EndSession(why, Now());
  }
  state_ = Phase::kFatal;
  port_.Close();
}

io::IoError SerialLink::Open() {
  io::IoError e = port_.Open(opt_.port, opt_.baud);
  if (!e.ok()) {
    return e;
  }
  Note("opened " + opt_.port + " at " + std::to_string(opt_.baud) + " baud 8N2, protocol " +
       ProtocolName(opt_.protocol));
  StartHandshake(Now());
  return e;
}

void SerialLink::PortFailed(const io::IoError& e) {
  uint64_t now = Now();
  Note("port failure: " + e.message);
  port_.Close();
  command_due_ = false;
  if (state_ == Phase::kUp) {
    EndSession(e.message, now);
  } else if (down_since_us_ == 0) {
    down_since_us_ = now;
  }
  state_ = Phase::kClosed;
  backoff_ms_ = opt_.reopen_min_ms;
  reopen_at_us_ = now + static_cast<uint64_t>(backoff_ms_) * 1000u;
  last_open_error_.clear();
}

void SerialLink::TryReopen(uint64_t now) {
  stats_.reopen_attempts++;
  io::IoError e = port_.Open(opt_.port, opt_.baud);
  if (e.ok()) {
    stats_.reopens++;
    reopened_us_ = now;
    Note("port reopened after " + std::to_string((now - down_since_us_) / 1000u) + " ms, " +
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
  state_ = Phase::kHandshake;
  tries_ = 0;
  active_ = FirstSession();
  binary_.Reset();
  stock_.Reset();
  last_rx_us_ = now;
  SendHandshake(now);
}

void SerialLink::SendHandshake(uint64_t now) {
  if (tries_ >= opt_.handshake_tries) {
    tries_ = 0;
    if (opt_.protocol == Protocol::kAuto) {
      active_ = active_ == &binary_ ? static_cast<Session*>(&stock_) : &binary_;
      active_->Selected();
    }
  }
  tries_++;
  last_try_us_ = now;
  active_->SendHandshake(tries_, now);
}

void SerialLink::Claim(Session* s) {
  if (state_ == Phase::kHandshake && active_ != s) {
    active_ = s;
    tries_ = 0;
  }
}

void SerialLink::PeerReset(Session* s, const std::string& reason, uint64_t now) {
  EndSession(reason, now);
  state_ = Phase::kHandshake;
  tries_ = 0;
  last_try_us_ = now;
  active_ = s;
}

void SerialLink::EndSession(const std::string& reason, uint64_t now) {
  stats_.disconnects++;
  command_due_ = false;
  down_since_us_ = now;
  reopened_us_ = 0;
  binary_.OnSessionDown();
  stock_.OnSessionDown();
  Emit(MakeSessionDownRecord(reason));
}

void SerialLink::HandshakeDone(uint64_t now) {
  SessionUp up;
  up.protocol = active_->protocol();
  if (ever_up_ && down_since_us_ != 0) {
    up.gap_ms = static_cast<uint32_t>((now - down_since_us_) / 1000u);
    stats_.last_gap_ms = up.gap_ms;
    stats_.down_ms_total += up.gap_ms;
  }
  if (reopened_us_ != 0) {
    stats_.last_reconnect_ms = (now - reopened_us_) / 1000u;
  }
  if (ever_up_) {
    stats_.resyncs++;
  }
  down_since_us_ = 0;
  ever_up_ = true;
  state_ = Phase::kUp;
  stats_.sessions++;
  last_rx_us_ = now;
  held_ = false;
  active_->DescribeSession(&up);
  Emit(MakeSessionUpRecord(up));
  active_->OnSessionUp(now);
}

bool SerialLink::Transmit(RecordKind kind, const uint8_t* data, size_t len, size_t logged_len) {
  if (!port_.is_open()) {
    return false;
  }
  Record r;
  r.kind = kind;
  r.data.assign(data, data + std::min(len, logged_len));
  Emit(std::move(r));
  io::IoError e = port_.Write(data, len, 200);
  if (!e.ok()) {
    PortFailed(e);
    return false;
  }
  stats_.tx_bytes += len;
  stats_.tx_frames++;
  last_tx_us_ = Now();
  clock_.at_tx_ms = clock_.t_ms;
  // Sessions write a message of Send() before anything else they have
  // queued (the stock driver's D line comes before its polls).
  if (command_due_) {
    command_due_ = false;
    command_writes_++;
    last_command_write_us_ = last_tx_us_;
  }
  return true;
}

void SerialLink::ReadAvailable(uint64_t now) {
  uint8_t buf[4096];
  // A peer (or a pty) can deliver faster than we parse: leave the rest in
  // the kernel's buffer, which then holds the writer back.
  for (size_t budget = kReadBudgetBytes; budget > 0;) {
    io::ReadResult rr = port_.Read(buf, sizeof(buf));
    if (!rr.error.ok()) {
      PortFailed(rr.error);
      return;
    }
    if (rr.n == 0) {
      return;
    }
    read_us_ = Now();
    stats_.rx_bytes += rr.n;
    budget -= std::min(budget, rr.n);
    for (Session* s : {static_cast<Session*>(&binary_), static_cast<Session*>(&stock_)}) {
      if (s == active_ || (state_ == Phase::kHandshake && s->ListensDuringOtherHandshake())) {
        s->OnBytes(buf, rr.n, now);
        if (state_ == Phase::kFatal || !port_.is_open()) {
          return;
        }
      }
    }
  }
}

void SerialLink::Tick(uint64_t now) {
  if (state_ == Phase::kHandshake) {
    if (now - last_try_us_ >= static_cast<uint64_t>(opt_.handshake_timeout_ms) * 1000u) {
      SendHandshake(now);
    }
  } else if (state_ == Phase::kUp) {
    // Our commands answer its frames; heartbeats answer nothing, so a
    // silent peer is still found silent while we PING it.
    const uint64_t heard_us =
        opt_.peer_waits_for_us ? std::max(last_rx_us_, last_command_write_us_) : last_rx_us_;
    if (!held_ && !stopping_ &&
        now - heard_us >= static_cast<uint64_t>(opt_.silence_stop_ms) * 1000u) {
      // Stop while the robot may still hear us; its watchdog would not
      // fire while our heartbeats reach it.
      held_ = true;
      stats_.silences++;
      Note("robot silent for " + std::to_string((now - heard_us) / 1000u) +
           " ms: stopping the wheels");
      if (active_->Send(active_->HoldMessage(), now)) {
        stats_.silence_stops++;
      }
      if (state_ != Phase::kUp) {
        return;
      }
    }
    if (now - heard_us >= static_cast<uint64_t>(opt_.silence_ms) * 1000u ||
        active_->Unresponsive()) {
      EndSession("robot silent for " + std::to_string((now - heard_us) / 1000u) + " ms", now);
      StartHandshake(now);
      return;
    }
  }
  if (state_ == Phase::kHandshake || state_ == Phase::kUp) {
    active_->Tick(now);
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
      LinkEvent e = std::move(events_.front().event);
      polled_read_us_ = events_.front().read_us;
      events_.pop_front();
      return e;
    }
    uint64_t now = Now();
    if (state_ == Phase::kFatal || now >= deadline) {
      return std::nullopt;
    }
    if (state_ == Phase::kClosed) {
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
    if (state_ != Phase::kClosed && state_ != Phase::kFatal) {
      Tick(Now());
    }
  }
}

bool SerialLink::Send(const Message& m) {
  if (state_ != Phase::kUp) {
    return false;
  }
  const bool was_due = command_due_;
  command_due_ = true;
  const bool queued = active_->Send(m, Now());
  if (!queued) {
    command_due_ = was_due;
  }
  return queued;
}

bool SerialLink::StopWheels(int timeout_ms) {
  stop_confirmed_ = false;
  stopping_ = true;
  uint64_t deadline = Now() + static_cast<uint64_t>(timeout_ms) * 1000u;
  bool sent = false;
  while (!stop_confirmed_ && Now() < deadline && state_ != Phase::kFatal) {
    if (!sent && state_ == Phase::kUp) {
      sent = Send(active_->StopMessage());
    }
    if (sent && state_ == Phase::kUp && active_->StopLost() && !stop_confirmed_) {
      sent = false;  // given up or lost with the session: send again
    }
    if (sent && state_ != Phase::kUp) {
      sent = false;
    }
    Poll(5);
    events_.clear();  // the daemon is exiting: events are in the log
  }
  if (state_ == Phase::kUp && active_->RequestFinalReport(Now())) {
    uint64_t until = Now() + 200000u;
    while (!active_->FinalReportIn() && state_ == Phase::kUp && Now() < until) {
      Poll(5);
      events_.clear();
    }
  }
  Emit(MakeShutdownRecord(stop_confirmed_ ? ShutdownPhase::kConfirmed
                                          : ShutdownPhase::kUnconfirmed));
  Emit(MakeTextEvent(EventType::kStats, stats().ToString()));
  stopping_ = false;
  return stop_confirmed_;
}

}  // namespace khep::link
