// PilBoard: the robot image itself on an emulated CPU, with the K-Team
// kernel emulated at its trap interface (processor in the loop). Shaped
// like the simulator's firmware-core-in-sim path (tools/sim runner: the
// hal/sim mailbox plus fw_step), so the runner can switch between the two
// with one flag:
//
//   core in sim                          processor in the loop
//   hal_sim_attach(&board); fw_init()    pil.Load(image, t0, &err)
//   hal_sim_rx_push(&board, &b, 1)       pil.PushRx(&b, 1)
//   load_board(t) (encoders, IR, amb.)   pil.SetInputs(PilInputsFrom(robot))
//   fw_step(&fw)                         pil.RunUntil(t)  (false: stopped)
//   board.cmd_left / cmd_right           pil.cmd_left() / cmd_right()
//   hal_sim_tx_pop(&board, buf, n)       pil.PopTx(buf, n)
//
// Time: RunUntil(t) runs every task whose timed suspend has expired by sim
// time t (the firmware's main loop suspends 1 ms after every fw_step, so
// one call per sim ms runs one pass). The image's clock is the sum of its
// suspends, so with the default infinitely fast CPU (BiosConfig::
// instructions_per_ms = 0) firmware time equals sim time - t0 exactly.
//
// Memory map (UNCERTAIN beyond the image's own addresses, sheet 8.4):
//   0x000000..0x00FFFF  "ROM", read + execute (the task-exit trap)
//   0x100000..0x107FFF  kernel RAM (the IR block)
//   0x108000..0x13FFFF  user RAM: the image, its BSS, the stack (top 0x140000)
//   0x140000..ram_end   more RAM (the Khepera II has 512 KiB)
// Everything else is unmapped: a stray access stops the emulation with its
// address and PC.
//
// Statistics: emulated instructions per 10 ms firmware tick (the window
// [10k, 10k + 10) ms of sim time gets everything RunUntil(t) executes for t
// in it), for estimating the load on a 25 MHz CPU32.
//
// One PilBoard per emulated robot; several may coexist (no globals). Not
// thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "khep/pil/bios.hpp"
#include "khep/pil/cpu.hpp"
#include "khep/srec.hpp"

namespace khep::pil {

struct PilConfig {
  BiosConfig bios;
  uint32_t ram_begin = kBiosRamBase;  // kernel + user RAM, one mapping
  uint32_t ram_end = 0x00180000;      // exclusive; 512 KiB from 0x100000
  uint32_t stack_top = 0x00140000;    // KHEP_K2_STACK_TOP
  // Status register at entry: 0 = user mode, interrupts enabled. How the
  // ROM starts a program is UNCERTAIN; the image does not care.
  uint32_t initial_sr = 0x0000;
  // Tick windows kept for percentiles (10 ms each; 100000 = 1000 s).
  size_t window_log_cap = 100000;
};

// The simulator's side of the board, written before each RunUntil().
using PilInputs = BiosInputs;

struct TickStats {
  uint64_t windows = 0;  // complete 10 ms windows
  uint64_t sum = 0;      // instructions in them
  uint64_t min = 0;
  uint64_t max = 0;
  double mean() const { return windows ? static_cast<double>(sum) / windows : 0.0; }
};

class PilBoard {
 public:
  explicit PilBoard(PilConfig config = {});
  ~PilBoard();
  PilBoard(PilBoard&&) = default;
  PilBoard& operator=(PilBoard&&) = default;

  // Fresh CPU and kernel; the image's segments written at their addresses
  // (each must lie in mapped RAM), the program started at image.entry
  // (required) at sim time start_ms. Clears queues and statistics.
  bool Load(const srec::Image& image, uint32_t start_ms, std::string* err);
  // Read an S-record file through khep::srec::ValidateFile (user RAM
  // 0x108000..0x13FFFF), then Load(). Errors name the line.
  bool LoadFile(const std::string& path, uint32_t start_ms, std::string* err);
  bool loaded() const { return bios_ != nullptr; }

  void SetInputs(const PilInputs& in);
  // UART receiver: queue bytes for ser_receive_byte. Returns the bytes
  // queued; the rest are counted as overruns (a full receive buffer).
  size_t PushRx(const uint8_t* buf, size_t len);
  // UART transmitter: take up to cap bytes the program sent.
  size_t PopTx(uint8_t* buf, size_t cap);
  size_t TxPending() const;

  // Run the program up to sim time now_ms. Returns false once it has
  // stopped for good (fault(): unknown trap code, CPU exception, memory
  // fault, runaway); the wheels are then commanded to 0.
  bool RunUntil(uint32_t now_ms);

  int16_t cmd_left() const;
  int16_t cmd_right() const;
  bool led(int k) const;
  bool faulted() const;
  const std::string& fault() const;

  // Instructions per 10 ms tick window, and totals.
  const TickStats& tick_stats() const { return ticks_; }
  // The logged windows (oldest first, up to window_log_cap).
  const std::vector<uint32_t>& tick_log() const { return tick_log_; }
  // Forget the windows so far; counting restarts with the next RunUntil().
  void ResetTickStats();
  // Percentile (0..100) of the logged windows; 0 when none.
  uint64_t TickPercentile(double p) const;
  uint64_t instructions() const;
  uint64_t blocks() const;

  // The kernel and the CPU, for tests and tools (valid after Load()).
  Bios* bios() { return bios_.get(); }
  const Bios* bios() const { return bios_.get(); }
  Cpu* cpu() { return cpu_.get(); }

 private:
  void Account(uint32_t now_ms);

  PilConfig config_;
  std::unique_ptr<Cpu> cpu_;
  std::unique_ptr<Bios> bios_;
  std::string fault_;  // load-time or no-program message
  TickStats ticks_;
  std::vector<uint32_t> tick_log_;
  uint64_t window_ = 0;        // index of the open window (now / 10)
  uint64_t window_start_ = 0;  // instruction count when it opened
  bool window_open_ = false;
};

}  // namespace khep::pil
