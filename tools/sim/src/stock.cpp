#include "khep/sim/stock.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace khep::sim {
namespace {

constexpr size_t kMaxLine = 128;
const char kError[] = "Command not found\r\n";

// Parse ",a,b,..." after the command letter into exactly n integers.
bool Args(const std::string& line, size_t n, std::vector<long>* out) {
  out->clear();
  size_t i = 1;
  while (i < line.size()) {
    if (line[i] != ',') return false;
    ++i;
    const char* s = line.c_str() + i;
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(s, &end, 10);
    if (end == s || errno != 0) return false;
    out->push_back(v);
    i += static_cast<size_t>(end - s);
  }
  return out->size() == n;
}

int16_t ClampSpeed(long v) { return static_cast<int16_t>(std::clamp(v, -127L, 127L)); }

std::string List(const std::array<uint16_t, kIrCount>& v) {
  std::string s;
  for (uint16_t x : v) s += "," + std::to_string(x);
  return s;
}

}  // namespace

StockProtocol::StockProtocol(SimRobot* robot, StockConfig config)
    : robot_(robot), config_(std::move(config)) {}

void StockProtocol::Queue(const std::string& s) {
  for (char c : s) tx_.push_back(static_cast<uint8_t>(c));
}

void StockProtocol::Boot() {
  // The Khepera I FAQ shows "ROM of minirobot KHEPERA ... Rev. 5.01 /
  // Serial Communication Protocol"; the Khepera II text is UNCERTAIN.
  Queue("\r\nROM of minirobot KHEPERA II (khep-sim) Rev. " + config_.bios_version +
        "\r\nSerial Communication Protocol\r\n");
}

void StockProtocol::Feed(uint8_t byte) {
  if (byte == '\r' || byte == '\n') {
    if (line_overflow_) {
      Queue(kError);
    } else if (!line_.empty()) {
      Queue(Execute(line_));
    }
    line_.clear();
    line_overflow_ = false;
    return;
  }
  if (line_.size() >= kMaxLine) {
    line_overflow_ = true;
    return;
  }
  line_.push_back(static_cast<char>(byte));
}

std::string StockProtocol::Execute(const std::string& line) {
  std::vector<long> a;
  const char c = line[0];
  const std::string ok = std::string(1, static_cast<char>(c - 'A' + 'a'));
  switch (c) {
    case 'A':  // speed PID: accepted, the lag model stays as configured
    case 'F':  // position PID
      if (!Args(line, 3, &a)) break;
      return ok + "\r\n";
    case 'B':
      if (!Args(line, 0, &a)) break;
      return "b," + config_.bios_version + "," + config_.protocol_version + "\r\n";
    case 'C':
      if (!Args(line, 2, &a)) break;
      for (int k = 0; k < 2; ++k) {
        wheel_[k].position_mode = true;
        wheel_[k].target = static_cast<int32_t>(a[k]);
        wheel_[k].speed = k == 0 ? robot_->left_speed_units() : robot_->right_speed_units();
        wheel_[k].on_target = false;
      }
      return "c\r\n";
    case 'D':
      if (!Args(line, 2, &a)) break;
      for (int k = 0; k < 2; ++k) {
        wheel_[k].position_mode = false;
        wheel_[k].command = ClampSpeed(a[k]);
        wheel_[k].on_target = true;
      }
      robot_->SetWheelCommand(wheel_[0].command, wheel_[1].command);
      return "d\r\n";
    case 'E':
      if (!Args(line, 0, &a)) break;
      return "e," + std::to_string(measured_[0]) + "," + std::to_string(measured_[1]) + "\r\n";
    case 'G':
      if (!Args(line, 2, &a)) break;
      robot_->SetEncoders(static_cast<int32_t>(a[0]), static_cast<int32_t>(a[1]));
      for (int k = 0; k < 2; ++k) last_pulses_[k] = static_cast<int32_t>(a[k] - measured_[k]);
      return "g\r\n";
    case 'H':
      if (!Args(line, 0, &a)) break;
      return "h," + std::to_string(robot_->left_pulses()) + "," +
             std::to_string(robot_->right_pulses()) + "\r\n";
    case 'I': {
      if (!Args(line, 1, &a) || a[0] < 0 || a[0] > 5) break;
      // Internal channels 0..2 (UNCERTAIN meaning: battery, temperature...)
      // read a fixed mid-scale value; the user channels 3..5 read 0.
      const int v = a[0] <= 2 ? 512 : 0;
      return "i," + std::to_string(v) + "\r\n";
    }
    case 'J':
      if (!Args(line, 4, &a)) break;
      vmax_[0] = static_cast<int>(std::clamp(a[0], 1L, 127L));
      acc_[0] = static_cast<int>(std::clamp(a[1], 1L, 255L));
      vmax_[1] = static_cast<int>(std::clamp(a[2], 1L, 127L));
      acc_[1] = static_cast<int>(std::clamp(a[3], 1L, 255L));
      return "j\r\n";
    case 'K': {
      if (!Args(line, 0, &a)) break;
      std::string s = "k";
      for (int k = 0; k < 2; ++k) {
        const Wheel& w = wheel_[k];
        const long pos = k == 0 ? robot_->left_pulses() : robot_->right_pulses();
        const long err = w.position_mode ? w.target - pos : w.command - measured_[k];
        s += "," + std::to_string(w.on_target ? 1 : 0) + "," +
             std::to_string(w.position_mode ? 0 : 1) + "," + std::to_string(err);
      }
      return s + "\r\n";
    }
    case 'L':
      if (!Args(line, 2, &a) || a[0] < 0 || a[0] > 1 || a[1] < 0 || a[1] > 2) break;
      led_[a[0]] = a[1] == 2 ? !led_[a[0]] : a[1] == 1;
      return "l\r\n";
    case 'N':
      if (!Args(line, 0, &a)) break;
      return "n" + List(robot_->ir()) + "\r\n";
    case 'O':
      if (!Args(line, 0, &a)) break;
      return "o" + List(robot_->ambient()) + "\r\n";
    case 'P':
      if (!Args(line, 2, &a)) break;
      for (int k = 0; k < 2; ++k) {
        wheel_[k].position_mode = false;
        wheel_[k].command = ClampSpeed(std::clamp(a[k], -255L, 255L) * 127 / 255);
        wheel_[k].on_target = true;
      }
      robot_->SetWheelCommand(wheel_[0].command, wheel_[1].command);
      return "p\r\n";
    case 'R':
      if (!Args(line, 1, &a) || a[0] < 0 || a[0] > 63) break;
      return "r,0\r\n";  // no extension turret: the bus reads 0
    case 'W':
      if (!Args(line, 2, &a) || a[1] < 0 || a[1] > 63) break;
      return "w\r\n";
    default:
      break;
  }
  return kError;
}

void StockProtocol::RunPosition(Wheel* w, int32_t position) {
  const int k = w == &wheel_[0] ? 0 : 1;
  const double rem = static_cast<double>(w->target) - position;
  const double acc = acc_[k] / 256.0;  // speed units per 10 ms tick
  if (std::fabs(rem) < 1.0) {
    w->speed = 0;
    w->command = 0;
    w->on_target = true;
    return;
  }
  // Trapezoid: accelerate towards vmax, brake so as to stop at the target.
  const double brake = std::sqrt(2 * acc * std::fabs(rem));
  const double want = std::copysign(std::min<double>(vmax_[k], brake), rem);
  if (want > w->speed)
    w->speed = std::min(want, w->speed + acc);
  else
    w->speed = std::max(want, w->speed - acc);
  // Near the target the profile speed falls below one unit; keep creeping.
  double cmd = w->speed;
  if (std::fabs(cmd) < 1.0) cmd = std::copysign(1.0, rem);
  w->command = static_cast<int16_t>(std::lround(cmd));
  w->on_target = false;
}

void StockProtocol::Tick(uint32_t now_ms) {
  if (static_cast<int32_t>(now_ms - next_tick_ms_) < 0) return;
  next_tick_ms_ = now_ms + 10;
  // Speed as the controller measures it: encoder pulses over the last 10 ms
  // (quantised, hence the noisy E readings of real robots).
  const int32_t l = robot_->left_pulses(), r = robot_->right_pulses();
  measured_[0] =
      static_cast<int32_t>(static_cast<uint32_t>(l) - static_cast<uint32_t>(last_pulses_[0]));
  measured_[1] =
      static_cast<int32_t>(static_cast<uint32_t>(r) - static_cast<uint32_t>(last_pulses_[1]));
  last_pulses_[0] = l;
  last_pulses_[1] = r;
  if (!wheel_[0].position_mode && !wheel_[1].position_mode) return;
  if (wheel_[0].position_mode) RunPosition(&wheel_[0], robot_->left_pulses());
  if (wheel_[1].position_mode) RunPosition(&wheel_[1], robot_->right_pulses());
  robot_->SetWheelCommand(wheel_[0].command, wheel_[1].command);
}

size_t StockProtocol::PopTx(uint8_t* buf, size_t cap) {
  size_t n = 0;
  while (n < cap && !tx_.empty()) {
    buf[n++] = tx_.front();
    tx_.pop_front();
  }
  return n;
}

}  // namespace khep::sim
