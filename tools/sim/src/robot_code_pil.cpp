// Processor in the loop (tools/sim/pil): the ROM in front of the stock
// protocol, and robot images on the emulated CPU. The glue follows
// tools/sim/pil/README.md.
#include <algorithm>
#include <cstdio>
#include <deque>
#include <vector>

#include "khep/pil/pil_board.hpp"
#include "khep/pil/rom.hpp"
#include "khep/sim/stock.hpp"
#include "robot_code.hpp"

namespace khep::sim::internal {
namespace {

pil::PilInputs InputsFrom(const SimRobot& robot) {
  pil::PilInputs in;
  in.left_pulses = robot.left_pulses();
  in.right_pulses = robot.right_pulses();
  in.left_speed = robot.left_speed_units();
  in.right_speed = robot.right_speed_units();
  std::copy(robot.ir().begin(), robot.ir().end(), in.ir.begin());
  std::copy(robot.ambient().begin(), robot.ambient().end(), in.ambient.begin());
  return in;
}

// Run a loaded board one step; false (with *note) once it has stopped.
bool RunBoard(pil::PilBoard* board, uint32_t t_ms, SimRobot* robot, std::string* note) {
  board->SetInputs(InputsFrom(*robot));
  const bool ok = board->RunUntil(t_ms);
  robot->SetWheelCommand(board->cmd_left(), board->cmd_right());
  if (!ok) *note = "the program stopped at " + std::to_string(t_ms) + " ms: " + board->fault();
  return ok;
}

// Instructions per 10 ms firmware tick, and the load they would put on
// the robot's 25 MHz CPU32 at an assumed 4..6 clocks per instruction
// (UNCERTAIN: no cycle timing is emulated; sheet 6 for the clock).
std::string TickReport(const pil::PilBoard& board) {
  const pil::TickStats& s = board.tick_stats();
  char b[512];
  std::snprintf(b, sizeof(b),
                "emulated CPU: %llu instructions; per 10 ms tick (%llu windows): mean %.0f, "
                "median %llu, p99 %llu, max %llu; on a 25 MHz CPU32 at 4..6 clocks per "
                "instruction (assumed): mean load %.1f..%.1f %%, worst tick %.1f..%.1f %%",
                static_cast<unsigned long long>(board.instructions()),
                static_cast<unsigned long long>(s.windows), s.mean(),
                static_cast<unsigned long long>(board.TickPercentile(50)),
                static_cast<unsigned long long>(board.TickPercentile(99)),
                static_cast<unsigned long long>(s.max), 100.0 * s.mean() * 4 / 250000.0,
                100.0 * s.mean() * 6 / 250000.0, 100.0 * static_cast<double>(s.max) * 4 / 250000.0,
                100.0 * static_cast<double>(s.max) * 6 / 250000.0);
  std::string r = b;
  if (const pil::Bios* bios = board.bios()) {
    r += "\nkernel calls: " + std::to_string(bios->total_calls());
    const std::vector<uint64_t>& counts = bios->call_counts();
    for (size_t i = 0; i < counts.size(); ++i)
      if (counts[i] > 0)
        r += std::string(" ") + pil::BiosCalls()[i].name + " " + std::to_string(counts[i]);
  }
  return r;
}

class Image : public RobotCode {
 public:
  bool Load(const std::string& path, std::string* err) { return board_.LoadFile(path, 0, err); }
  void Receive(uint8_t byte) override { (void)board_.PushRx(&byte, 1); }
  bool Run(uint32_t t_ms, SimRobot* robot, std::string* note) override {
    return RunBoard(&board_, t_ms, robot, note);
  }
  size_t PopTx(uint8_t* buf, size_t cap) override { return board_.PopTx(buf, cap); }
  GateOn gate_on() const override { return GateOn::kTelemetry; }
  std::string Report() const override { return TickReport(board_); }

 private:
  pil::PilBoard board_;
};

// The robot in serial-protocol mode: ROM word commands and S-loader, the
// letter commands behind them; a downloaded program then owns the line.
class RomStock : public RobotCode {
 public:
  explicit RomStock(SimRobot* robot)
      : stock_(robot, StockConfig{}), rom_(pil::LoaderConfig{}, [this](uint8_t b) {
          stock_.Feed(b);
          std::string s;
          uint8_t x[64];
          size_t k;
          while ((k = stock_.PopTx(x, sizeof(x))) > 0) s.append(reinterpret_cast<char*>(x), k);
          return s;
        }) {
    stock_.Boot();
  }
  void Receive(uint8_t byte) override {
    if (board_ || start_pending_) {
      pending_rx_.push_back(byte);  // the program's, once it runs
      return;
    }
    switch (rom_.Feed(byte)) {
      case pil::RomEvent::kStart:
        start_pending_ = true;
        break;
      case pil::RomEvent::kRestart:
        stock_.Boot();
        break;
      default:
        break;
    }
  }
  bool Run(uint32_t t_ms, SimRobot* robot, std::string* note) override {
    if (start_pending_) {
      start_pending_ = false;
      board_ = std::make_unique<pil::PilBoard>();
      std::string err;
      if (!board_->Load(rom_.TakeProgram(), t_ms, &err)) {
        *note = "downloaded program refused: " + err;
        board_.reset();
        pending_rx_.clear();
        rom_.Reset();
      } else {
        *note = "downloaded program started at " + std::to_string(t_ms) + " ms";
      }
    }
    if (!board_) {
      stock_.Tick(t_ms);
      return true;
    }
    while (!pending_rx_.empty()) {
      const uint8_t b = pending_rx_.front();
      if (board_->PushRx(&b, 1) == 0) break;  // its receive buffer is full
      pending_rx_.pop_front();
    }
    return RunBoard(board_.get(), t_ms, robot, note);
  }
  size_t PopTx(uint8_t* buf, size_t cap) override {
    size_t n = stock_.PopTx(buf, cap);  // its boot banner
    n += rom_.PopTx(buf + n, cap - n);
    if (board_) n += board_->PopTx(buf + n, cap - n);
    return n;
  }
  GateOn gate_on() const override { return board_ ? GateOn::kTelemetry : GateOn::kLines; }
  std::string Report() const override { return board_ ? TickReport(*board_) : std::string(); }

 private:
  StockProtocol stock_;
  pil::Rom rom_;
  std::unique_ptr<pil::PilBoard> board_;
  bool start_pending_ = false;
  std::deque<uint8_t> pending_rx_;
};

}  // namespace

std::unique_ptr<RobotCode> MakeStock(SimRobot* robot) { return std::make_unique<RomStock>(robot); }

std::unique_ptr<RobotCode> MakeImage(const std::string& path, std::string* err) {
  auto image = std::make_unique<Image>();
  if (!image->Load(path, err)) return nullptr;
  return image;
}

bool HavePil() { return true; }

}  // namespace khep::sim::internal
