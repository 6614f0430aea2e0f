// The K-Team stock ASCII protocol ("serial communication protocol" mode of
// the Khepera II BIOS), emulated on a SimRobot (hardware sheet section 4).
//
// A command is an upper-case letter, optional comma-separated decimal
// arguments and CR or LF. The reply echoes the letter in lower case, then
// ",values" where there are any, then CR LF. Empty lines are ignored (so
// CR LF terminated commands get one reply). Commands are executed in
// arrival order, so pipelined commands are answered in order. Unknown
// commands and malformed arguments get the line "Command not found" (the
// only error text the sources give; the real BIOS's message for bad
// arguments is UNCERTAIN).
//
// Implemented: A B C D E F G H I J K L N O P R W. Speeds are pulses per
// 10 ms, positions pulses; E reports the encoder pulses counted in the last
// 10 ms, as the speed controller measures them. Position mode (C) runs a trapezoidal profile per
// wheel with the J parameters (max speed, acceleration; default 20, 64). The
// acceleration unit is UNCERTAIN; here 64 means 64/256 speed units per
// 10 ms. P (PWM) is mapped linearly, 255 -> 127 speed units (UNCERTAIN).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>

#include "khep/sim/robot.hpp"

namespace khep::sim {

struct StockConfig {
  // "B" reply. UNCERTAIN: Khepera II values are unknown; the toolchain pack
  // is "kh2pack601", hence 6.01.
  std::string bios_version = "6.01";
  std::string protocol_version = "6.01";
};

class StockProtocol {
 public:
  // robot is not owned and must outlive this.
  StockProtocol(SimRobot* robot, StockConfig config);

  // Queue the reset banner (ends with "Serial Communication Protocol").
  void Boot();
  // One byte from the UART receiver at sim time now_ms.
  void Feed(uint8_t byte);
  // Run the 10 ms motor-controller jobs due at now_ms (call every ms).
  void Tick(uint32_t now_ms);

  // UART transmitter side: take up to cap queued reply bytes.
  size_t PopTx(uint8_t* buf, size_t cap);
  size_t TxPending() const { return tx_.size(); }

  // The reply (with CR LF) the emulator gives to one command line
  // (without its terminator). Public for tests.
  std::string Execute(const std::string& line);

  bool led(int k) const { return led_[k & 1]; }

 private:
  struct Wheel {
    bool position_mode = false;
    int32_t target = 0;   // position target, pulses
    double speed = 0;     // current profile speed, units (position mode)
    int16_t command = 0;  // speed set point sent to the robot, units
    bool on_target = true;
  };
  void Queue(const std::string& s);
  void RunPosition(Wheel* w, int32_t position);

  SimRobot* robot_;
  StockConfig config_;
  std::string line_;
  bool line_overflow_ = false;
  std::deque<uint8_t> tx_;
  Wheel wheel_[2];
  int vmax_[2] = {20, 20};
  int acc_[2] = {64, 64};
  bool led_[2] = {false, false};
  uint32_t next_tick_ms_ = 0;
  int32_t last_pulses_[2] = {0, 0};  // encoder counters at the last 10 ms tick
  int32_t measured_[2] = {0, 0};     // pulses in the last 10 ms (E, K)
};

}  // namespace khep::sim
