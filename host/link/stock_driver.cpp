#include "khep/link/stock_driver.hpp"

#include <algorithm>
#include <vector>

#include "khep/io/serial_port.hpp"

namespace khep::link {

StockDriver::StockDriver(const SerialLinkOptions& options, SessionHost* host)
    : opt_(options), host_(host) {}

void StockDriver::Reset() {
  line_.clear();
  in_flight_.clear();
}

void StockDriver::OnSessionUp(uint64_t now) {
  (void)now;
  consecutive_timeouts_ = 0;
}

void StockDriver::OnSessionDown() {
  in_flight_.clear();
  drive_.reset();
}

uint64_t StockDriver::ReplyTimeoutUs() const {
  // Two command lines and the longest reply (n or o: 8 values of 4 digits)
  // at the baud rate, twice over, plus the ROM's own latency.
  const uint64_t bytes = 2u * 12u + 44u;
  const uint64_t bps = static_cast<uint64_t>(io::BytesPerSecond8N2(opt_.baud));
  return 50000u + 2u * bytes * 1000000u / bps;
}

void StockDriver::SendHandshake(int attempt, uint64_t now) {
  in_flight_.clear();
  // A bare LF ends whatever partial line the ROM holds; its answer, if
  // any, is skipped as a stray line.
  if (attempt == 1) {
    SendLine("", 0, now);
  }
  SendLine("B", 'b', now);
}

bool StockDriver::SendLine(const std::string& line, char reply, uint64_t now, bool stop) {
  std::vector<uint8_t> wire(line.begin(), line.end());
  wire.push_back('\n');  // the ROM takes LF or CR; the log keeps the line
  if (!host_->Transmit(RecordKind::kTxLine, wire.data(), wire.size(), line.size())) {
    return false;
  }
  if (reply != 0) {
    in_flight_.push_back(InFlight{reply, now, stop});
  }
  return true;
}

void StockDriver::OnBytes(const uint8_t* data, size_t len, uint64_t now) {
  for (size_t i = 0; i < len; i++) {
    char c = static_cast<char>(data[i]);
    if (c == '\n' || c == '\r') {
      if (!line_.empty()) {
        std::string l;
        l.swap(line_);
        OnLine(l, now);
        if (!host_->port_open()) {
          return;
        }
      }
    } else if (line_.size() < kMaxLineBytes) {
      line_.push_back(c);
    } else {
      host_->counters().stock_stray++;
      host_->counters().stock_stray_bytes += line_.size() + 1u;
      line_.clear();
    }
  }
}

void StockDriver::OnLine(const std::string& line, uint64_t now) {
  std::optional<StockReply> reply = ParseStockReply(line);
  // The B reply carries the ROM's versions ("b,5.02,5.01"); a bare "b" is
  // as likely a fragment of noise.
  const bool greeting = reply && reply->letter == 'b' && !reply->text.empty() &&
                        host_->phase() == SessionHost::Phase::kHandshake;
  auto it = in_flight_.end();
  if (reply && !greeting) {
    it = std::find_if(in_flight_.begin(), in_flight_.end(),
                      [&](const InFlight& f) { return f.letter == reply->letter; });
  }
  if (!greeting && it == in_flight_.end()) {
    Stray(line, now);
    return;
  }
  // Only a line that answers us is a record: it is what replay assembles
  // into events, so a stray "h,..." can never move the pose.
  Record r;
  r.kind = RecordKind::kRxLine;
  r.data.assign(line.begin(), line.end());
  r.has_robot_t = true;
  r.robot_t_ms = static_cast<uint32_t>(now / 1000u);
  host_->SetRobotTime(r.robot_t_ms);
  host_->Emit(std::move(r));
  LinkStats& stats = host_->counters();
  stats.rx_accepted_bytes += line.size() + 2u;  // the ROM ends a reply with CR LF
  if (greeting) {
    // A B reply ends the handshake even if it came after its timeout.
    in_flight_.clear();
    stats.rx_frames++;
    host_->Heard(now);
    version_ = line;
    host_->HandshakeDone(now);
    return;
  }
  stats.stock_timeouts += static_cast<uint64_t>(it - in_flight_.begin());
  stats.rx_frames++;
  stats.rtt.Add(now - it->sent_us);
  bool stop = it->stop;
  in_flight_.erase(in_flight_.begin(), it + 1);
  host_->Heard(now);
  consecutive_timeouts_ = 0;
  if (stop) {
    host_->StopConfirmed();
  }
}

void StockDriver::Stray(const std::string& line, uint64_t now) {
  if (line.find_first_not_of(" \t\r") == std::string::npos) {
    return;  // a blank line: the ROM's own spacing
  }
  LinkStats& stats = host_->counters();
  stats.stock_stray++;
  stats.stock_stray_bytes += line.size() + 1u;
  // A banner or an echo is worth a look in the log; a flood of them is
  // worth only its count (kStats), so notes get kStrayNoteBytes a second.
  if (now - stray_window_us_ >= 1000000u) {
    stray_window_us_ = now;
    stray_noted_bytes_ = 0;
  }
  if (stray_noted_bytes_ >= kStrayNoteBytes) {
    return;
  }
  std::string text = "stray line from the robot (" + std::to_string(line.size()) + " bytes): ";
  for (size_t i = 0; i < line.size() && i < 48u; i++) {
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      text.push_back(static_cast<char>(c));
    } else {
      static const char kHex[] = "0123456789abcdef";
      text += "\\x";
      text.push_back(kHex[c >> 4]);
      text.push_back(kHex[c & 15]);
    }
  }
  if (line.size() > 48u) {
    text += "...";
  }
  stray_noted_bytes_ += text.size();
  host_->Note(text);
}

void StockDriver::Tick(uint64_t now) {
  const bool up = host_->phase() == SessionHost::Phase::kUp;
  while (!in_flight_.empty() && now - in_flight_.front().sent_us > ReplyTimeoutUs()) {
    in_flight_.pop_front();
    if (up) {
      host_->counters().stock_timeouts++;
      consecutive_timeouts_++;
    }
  }
  if (!up) {
    return;  // a handshake: the B reply has expired
  }
  while (host_->port_open() && static_cast<int>(in_flight_.size()) < opt_.stock_in_flight) {
    if (drive_) {
      auto [l, r] = *drive_;
      drive_.reset();
      if (!SendLine("D," + std::to_string(l) + "," + std::to_string(r), 'd', now,
                    l == 0 && r == 0)) {
        return;
      }
      continue;
    }
    if (!leds_.empty()) {
      auto [led, action] = leds_.front();
      leds_.pop_front();
      if (!SendLine("L," + std::to_string(led) + "," + std::to_string(action), 'l', now)) {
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

bool StockDriver::Send(const Message& m, uint64_t now) {
  if (const auto* s = std::get_if<::khep_set_speed>(&m)) {
    drive_ = std::make_pair(static_cast<int>(s->left), static_cast<int>(s->right));
  } else if (std::holds_alternative<::khep_stop>(m)) {
    drive_ = std::make_pair(0, 0);
  } else if (const auto* led = std::get_if<::khep_led>(&m)) {
    leds_.emplace_back(led->led, led->action);
  } else {
    return false;
  }
  Tick(now);
  return true;
}

}  // namespace khep::link
