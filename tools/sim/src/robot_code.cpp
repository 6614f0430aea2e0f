#include "robot_code.hpp"

#include <algorithm>

#include "fw/fw.h"
#include "hal_sim.h"
#include "khep/sim/stock.hpp"

namespace khep::sim::internal {
namespace {

// The board and firmware state are process-wide, like the robot's RAM.
hal_sim_board g_board;
struct fw g_fw;

void LoadBoard(uint32_t t_ms, const SimRobot& robot) {
  g_board.now_ms = t_ms;
  g_board.left_pulses = robot.left_pulses();
  g_board.right_pulses = robot.right_pulses();
  std::copy(robot.ir().begin(), robot.ir().end(), g_board.ir);
  std::copy(robot.ambient().begin(), robot.ambient().end(), g_board.ambient);
}

class FirmwareCore : public RobotCode {
 public:
  explicit FirmwareCore(const SimRobot& robot) {
    hal_sim_attach(&g_board);
    LoadBoard(0, robot);
    fw_init(&g_fw);
  }
  void Receive(uint8_t byte) override { (void)hal_sim_rx_push(&g_board, &byte, 1); }
  bool Run(uint32_t t_ms, SimRobot* robot, std::string*) override {
    LoadBoard(t_ms, *robot);
    fw_step(&g_fw);
    robot->SetWheelCommand(g_board.cmd_left, g_board.cmd_right);
    return true;
  }
  size_t PopTx(uint8_t* buf, size_t cap) override { return hal_sim_tx_pop(&g_board, buf, cap); }
  GateOn gate_on() const override { return GateOn::kTelemetry; }
};

class PlainStock : public RobotCode {
 public:
  explicit PlainStock(SimRobot* robot) : stock_(robot, StockConfig{}) { stock_.Boot(); }
  void Receive(uint8_t byte) override { stock_.Feed(byte); }
  bool Run(uint32_t t_ms, SimRobot*, std::string*) override {
    stock_.Tick(t_ms);
    return true;
  }
  size_t PopTx(uint8_t* buf, size_t cap) override { return stock_.PopTx(buf, cap); }
  GateOn gate_on() const override { return GateOn::kLines; }

 private:
  StockProtocol stock_;
};

}  // namespace

std::unique_ptr<RobotCode> MakeFirmwareCore(const SimRobot& robot) {
  return std::make_unique<FirmwareCore>(robot);
}

std::unique_ptr<RobotCode> MakePlainStock(SimRobot* robot) {
  return std::make_unique<PlainStock>(robot);
}

}  // namespace khep::sim::internal
