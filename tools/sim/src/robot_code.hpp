// Internal to khep::sim_app: the code that runs on the simulated robot,
// behind one interface so the runner's UART and time loop do not care
// which it is:
//   firmware core   firmware/core on the hal/sim board (binary protocol)
//   stock           the K-Team letter protocol (StockProtocol), with the
//                   ROM's word commands and S-loader in front when the
//                   processor-in-the-loop library is built, so khep-flash
//                   can download a program, which then runs on the
//                   emulated CPU (tools/sim/pil)
//   image           a robot image (.s37) on the emulated CPU (--image)
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "khep/sim/robot.hpp"

namespace khep::sim::internal {

// Where fast mode's lockstep waits (runner.hpp, rule 2).
enum class GateOn { kTelemetry, kLines };

class RobotCode {
 public:
  virtual ~RobotCode() = default;
  // UART receiver: one byte from the host.
  virtual void Receive(uint8_t byte) = 0;
  // Run the robot's code at sim time t_ms (every 1 ms step, sensors fresh)
  // and command the wheels of *robot. Returns false once the code has
  // stopped for good; *note then says why. *note may also carry a non-fatal
  // message for the log (e.g. a refused download).
  virtual bool Run(uint32_t t_ms, SimRobot* robot, std::string* note) = 0;
  // UART transmitter: take up to cap bytes to send.
  virtual size_t PopTx(uint8_t* buf, size_t cap) = 0;
  virtual GateOn gate_on() const = 0;
  // Lines for the log at exit (the emulated CPU's figures), "" if none.
  virtual std::string Report() const { return std::string(); }
};

// The firmware core on hal/sim (one per process: the board is global).
std::unique_ptr<RobotCode> MakeFirmwareCore(const SimRobot& robot);
// The letter protocol alone.
std::unique_ptr<RobotCode> MakePlainStock(SimRobot* robot);

// Defined by robot_code_pil.cpp or robot_code_nopil.cpp:
// the stock protocol as the robot has it (with the ROM when available),
std::unique_ptr<RobotCode> MakeStock(SimRobot* robot);
// a robot image on the emulated CPU, or nullptr with *err set,
std::unique_ptr<RobotCode> MakeImage(const std::string& path, std::string* err);
// and whether processor in the loop is built in.
bool HavePil();

}  // namespace khep::sim::internal
