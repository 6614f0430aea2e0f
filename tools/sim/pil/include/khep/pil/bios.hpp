// The K-Team Khepera II kernel ("BIOS") emulated at its trap interface, for
// a robot image running on the emulated CPU (cpu.hpp).
//
// Call interface (hardware sheet 8.5; firmware/hal/khepera2/README.md): a
// library stub pushes its 32-bit arguments (first at the lowest address),
// executes `trap #0` (`trap #6` for the com_* group) followed by an inline
// 16-bit function code, and takes the result from d0. The handler here
// reads the code word after the trap instruction, the arguments at 0(a7),
// 4(a7), ..., sets d0 and resumes after the code word.
//
// THE function-code table is firmware/hal/khepera2/kbios_codes.h, the one
// the robot's stubs are generated from. The dispatch table in bios.cpp is
// expanded from the same X-macro and names one handler per entry, so an
// entry added there without a handler here fails to compile, and no code
// can be emulated that the firmware does not also know. A trap code not in
// the table, a trap vector other than #0 and #6, and any other CPU
// exception stop the emulation with a message naming the trap, the code
// and the PC of the trap instruction (fault()).
//
// What the calls do here (our model; the real kernel's behaviour is known
// only through its users, sheet 8.5-8.7; every "returns 0" is UNCERTAIN):
//   tim_*    cooperative tasks: tim_new_task(name, stack top, entry)
//            starts a task (id 1, 2, ...; the program's own task is 0,
//            at most 32); a task whose entry returns, or that kills itself
//            (tim_kill_task), ends. tim_suspend_task(ms) puts the caller to
//            sleep for ms of sim time: the ONLY way emulated time passes
//            unless BiosConfig::instructions_per_ms models a CPU speed.
//            tim_switch_task yields; tim_get_ticcount returns sim ms;
//            tim_lock/unlock nest (no preemption to lock out);
//            tim_wait_event(task) sleeps until any tim_generate_event();
//            tim_define/find_association keep a name -> pointer table.
//   mot_*    two wheels: mot_new_speed_2m(a, b) takes (right, left) when
//            BiosConfig::speed_2m_right_first (default: the board's
//            KHEP_K2_SPEED_2M_RIGHT_FIRST, so firmware and emulation agree;
//            set it the other way to see what a wrong guess does);
//            mot_get_position / mot_get_speed read the simulator's counters
//            and measured speeds (motor 0 left, 1 right); mot_stop zeroes
//            both set points; the config calls are stored and return 0.
//   sens_*   sens_get_pointer returns the IR block in BIOS RAM, laid out as
//            the board assumes (kbios_codes.h KHEP_K2_IR_*: 8 proximity then
//            8 ambient big-endian elements), rewritten from the inputs at
//            every multiple of ir_refresh_ms of sim time.
//   var_*    LEDs 0 and 1 (minus KHEP_K2_LED_BASE); other numbers return -1.
//   ser_*    byte queues for the simulator's UART: ser_receive_byte pops
//            one byte or returns -1; ser_send_buffer(buf, len) appends len
//            bytes or returns -1 (busy) when they do not fit the transmit
//            buffer (tx_capacity); reserve/release keep an owner task
//            (-1 when another task holds the channel).
//   resets   every *_reset returns 0; var_reset turns the LEDs off,
//            mot_reset stops the wheels; ser_reset keeps queued bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "khep/pil/cpu.hpp"

namespace khep::pil {

// One entry of the kbios_codes.h table.
struct BiosCallInfo {
  uint8_t trap = 0;         // 0 or 6
  uint16_t code = 0;        // inline function code
  const char* name = "";    // C symbol, e.g. "tim_suspend_task"
  uint8_t nargs = 0;        // 32-bit arguments
  int confidence = 0;       // KHEP_K2_CONFIRMED 2, INFERRED 1, GUESSED 0
  const char* source = "";  // where the entry comes from
};

// The table, in kbios_codes.h order.
const std::vector<BiosCallInfo>& BiosCalls();
// Lookups; nullptr when absent.
const BiosCallInfo* FindBiosCall(uint8_t trap, uint16_t code);
const BiosCallInfo* FindBiosCall(const std::string& name);
// "CONFIRMED", "INFERRED" or "GUESSED".
const char* BiosConfidenceName(int confidence);

// Fixed addresses of the emulated kernel. UNCERTAIN: the real BIOS's data
// lives somewhere below 0x108000; nothing depends on where.
inline constexpr uint32_t kRomBase = 0x00000000;  // "ROM", read + execute
inline constexpr uint32_t kRomSize = 0x00010000;
inline constexpr uint32_t kTaskExitAddr = 0x00000400;  // trap #15 here: task returned
inline constexpr uint32_t kCpuStopAddr = 0x00000408;   // Cpu::set_stop_address
inline constexpr uint32_t kBiosRamBase = 0x00100000;   // kernel data
inline constexpr uint32_t kIrBlockAddr = 0x00104000;   // sens_get_pointer()
inline constexpr int kMaxTasks = 32;                   // sheet 8.6

struct BiosConfig {
  // mot_new_speed_2m argument order: -1 = the board's choice
  // (KHEP_K2_SPEED_2M_RIGHT_FIRST), 1 = (right, left), 0 = (left, right).
  int speed_2m_right_first = -1;
  uint32_t ir_block_addr = kIrBlockAddr;
  uint32_t ir_refresh_ms = 20;  // sheet 3: the BIOS samples every 20 ms
  size_t tx_capacity = 256;     // transmit buffer, bytes (UNCERTAIN)
  size_t rx_capacity = 512;     // receive buffer, bytes; more are overruns
  // CPU speed model: a task that has executed this many instructions in
  // one ms of sim time is preempted until the next ms. 0 = an infinitely
  // fast CPU: time passes only in suspends (firmware time then equals sim
  // time exactly, as in the core-in-sim path).
  uint32_t instructions_per_ms = 0;
  // With instructions_per_ms 0: this many instructions in one RunUntil()
  // without every task sleeping past now is a runaway (fault).
  uint64_t runaway_instructions = 50000000;
};

// What the simulator gives the kernel before each RunUntil().
struct BiosInputs {
  int32_t left_pulses = 0;  // cumulative encoder counters (SimRobot)
  int32_t right_pulses = 0;
  double left_speed = 0;  // measured wheel speeds, pulses per 10 ms
  double right_speed = 0;
  std::array<uint16_t, 8> ir{};       // proximity 0..1023
  std::array<uint16_t, 8> ambient{};  // ambient 0..1023
};

class Bios {
 public:
  // cpu is not owned; its memory must already be mapped (PilBoard does).
  Bios(Cpu* cpu, BiosConfig config);

  // Start a program: task 0 ("main") at entry with a7 = stack_top - 4, the
  // task-exit address as its return address, sr = initial_sr; ready at
  // start_ms. Writes the ROM's exit trap and the first IR block.
  bool Boot(uint32_t entry, uint32_t stack_top, uint32_t initial_sr, uint32_t start_ms,
            std::string* err);

  void set_inputs(const BiosInputs& in) { in_ = in; }

  // Run every task whose wake-up time is <= now_ms, until all sleep past
  // now_ms (or the CPU budget of each ms is spent). Returns false once the
  // emulation has stopped for good (fault() says why); later calls do
  // nothing and return false.
  bool RunUntil(uint32_t now_ms);

  bool faulted() const { return faulted_; }
  const std::string& fault() const { return fault_; }
  // No task is left (all ended or were killed).
  bool ended() const;
  int alive_tasks() const;

  // UART side.
  size_t PushRx(const uint8_t* buf, size_t len);
  size_t PopTx(uint8_t* buf, size_t cap);
  size_t TxPending() const { return tx_.size(); }
  size_t RxPending() const { return rx_.size(); }
  uint64_t rx_overruns() const { return rx_overruns_; }

  // Wheel set points (pulses per 10 ms) and LEDs, as last commanded.
  int16_t cmd_left() const { return cmd_[0]; }
  int16_t cmd_right() const { return cmd_[1]; }
  uint64_t wheel_commands() const { return wheel_commands_; }
  bool led(int k) const { return led_[k & 1]; }

  // Calls made per table entry (BiosCalls() order) and in total.
  const std::vector<uint64_t>& call_counts() const { return calls_; }
  uint64_t total_calls() const { return total_calls_; }

  // Called after every emulated call (for logs and tests): entry, the
  // arguments (entry.nargs of them), d0.
  using Trace = std::function<void(const BiosCallInfo&, const uint32_t* args, int32_t result)>;
  void set_trace(Trace t) { trace_ = std::move(t); }

  uint32_t now_ms() const { return now_; }
  int current_task() const;

 private:
  friend struct BiosImpl;
  enum class Action : uint8_t { kNone, kSuspend, kYield, kExit, kWait };
  struct Task {
    int32_t id = 0;
    std::string name;
    CpuContext ctx;
    uint32_t wake_ms = 0;
    bool alive = false;
    bool waiting_event = false;
  };

  void OnException(uint32_t vector);
  void Fault(const std::string& why);
  void RefreshSensors(uint32_t now_ms);
  void WriteIrBlock();
  int PickReady(uint32_t now_ms) const;
  void SwitchTo(int index);
  bool ReadString(uint32_t addr, size_t max, std::string* s) const;
  Task* FindTask(int32_t id);

  Cpu* cpu_;
  BiosConfig config_;
  BiosInputs in_;
  bool faulted_ = false;
  std::string fault_;
  uint32_t now_ = 0;
  uint32_t next_refresh_ = 0;

  std::vector<Task> tasks_;
  int current_ = -1;  // index into tasks_ whose registers the CPU holds
  int32_t next_id_ = 1;
  Action action_ = Action::kNone;
  int lock_depth_ = 0;
  uint64_t events_ = 0;
  uint32_t budget_ms_ = 0;     // CPU speed model: the ms being charged
  uint64_t budget_start_ = 0;  // instruction count when it began
  bool budget_valid_ = false;

  int16_t cmd_[2] = {0, 0};
  uint64_t wheel_commands_ = 0;
  int32_t pos_offset_[2] = {0, 0};
  int32_t speed_pid_[2][3] = {};
  int32_t pos_pid_[2][3] = {};
  int32_t profile_[2][2] = {};
  bool led_[2] = {false, false};
  std::map<std::string, uint32_t> associations_;

  std::deque<uint8_t> rx_;
  std::deque<uint8_t> tx_;
  uint64_t rx_overruns_ = 0;
  int32_t ser_owner_ = -1;

  std::vector<uint64_t> calls_;
  uint64_t total_calls_ = 0;
  Trace trace_;
};

}  // namespace khep::pil
