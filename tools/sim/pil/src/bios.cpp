#include "khep/pil/bios.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "kbios_codes.h"

namespace khep::pil {
namespace {

std::string Hex(uint32_t v, int digits = 8) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%0*X", digits, static_cast<unsigned>(v));
  return b;
}

const char* VectorName(uint32_t v) {
  switch (v) {
    case 2:
      return "bus error";
    case 3:
      return "address error";
    case 4:
      return "illegal instruction";
    case 5:
      return "divide by zero";
    case 6:
      return "chk";
    case 7:
      return "trapcc/trapv";
    case 8:
      return "privilege violation";
    case 9:
      return "trace";
    case 10:
      return "line 1010 emulator";
    case 11:
      return "line 1111 emulator";
    default:
      return "exception";
  }
}

int32_t AsI32(uint32_t v) { return static_cast<int32_t>(v); }

int16_t ClampI16(int32_t v) {
  return static_cast<int16_t>(std::clamp<int32_t>(v, std::numeric_limits<int16_t>::min(),
                                                  std::numeric_limits<int16_t>::max()));
}

constexpr uint16_t kTrapInsn = 0x4E40;  // trap #n = 0x4E40 | n

}  // namespace

// ---- the handlers: exactly one per kbios_codes.h entry, named like it ----

struct BiosImpl {
  using A = const uint32_t*;

  static Bios::Task& Self(Bios& b) { return b.tasks_[static_cast<size_t>(b.current_)]; }
  static bool MotorOk(uint32_t m) { return m <= 1; }

  // tim
  static int32_t tim_reset(Bios&, A) { return 0; }
  static int32_t tim_new_task(Bios& b, A a) {
    // (name, stack top, entry), sheet 8.5.
    const uint32_t stack_top = a[1], entry = a[2];
    int alive = 0;
    for (const Bios::Task& t : b.tasks_) alive += t.alive ? 1 : 0;
    if (alive >= kMaxTasks || (entry & 1) || (stack_top & 1) || stack_top < 8) return -1;
    Bios::Task t;
    t.id = b.next_id_++;
    if (!b.ReadString(a[0], 32, &t.name)) t.name = "?";
    t.ctx.sr = b.cpu_->sr();
    t.ctx.a[7] = stack_top - 4;
    t.ctx.pc = entry;
    t.wake_ms = b.now_;
    t.alive = true;
    if (!b.cpu_->Write32(t.ctx.a[7], kTaskExitAddr)) return -1;
    b.tasks_.push_back(t);
    return t.id;
  }
  static int32_t tim_kill_task(Bios& b, A a) {
    Bios::Task* t = b.FindTask(AsI32(a[0]));
    if (t == nullptr) return -1;
    t->alive = false;
    if (t == &Self(b)) b.action_ = Bios::Action::kExit;
    return 0;
  }
  static int32_t tim_suspend_task(Bios& b, A a) {
    const int32_t ms = AsI32(a[0]);
    Self(b).wake_ms = b.now_ + static_cast<uint32_t>(std::max<int32_t>(ms, 0));
    b.action_ = ms > 0 ? Bios::Action::kSuspend : Bios::Action::kYield;
    return 0;
  }
  static int32_t tim_generate_event(Bios& b, A) {
    b.events_++;
    for (Bios::Task& t : b.tasks_) {
      if (t.waiting_event) {
        t.waiting_event = false;
        t.wake_ms = b.now_;
      }
    }
    return 0;
  }
  static int32_t tim_wait_event(Bios& b, A) {
    // Minimal model (UNCERTAIN): sleep until any task generates an event.
    Self(b).waiting_event = true;
    b.action_ = Bios::Action::kWait;
    return 0;
  }
  static int32_t tim_get_task_id(Bios& b, A) { return Self(b).id; }
  static int32_t tim_get_ticcount(Bios& b, A) { return AsI32(b.now_); }
  static int32_t tim_switch_task(Bios& b, A) {
    b.action_ = Bios::Action::kYield;
    return 0;
  }
  static int32_t tim_lock(Bios& b, A) {
    b.lock_depth_++;
    return 0;
  }
  static int32_t tim_unlock(Bios& b, A) {
    if (b.lock_depth_ > 0) b.lock_depth_--;
    return 0;
  }
  static int32_t tim_define_association(Bios& b, A a) {
    std::string name;
    if (!b.ReadString(a[0], 64, &name)) return -1;
    b.associations_[name] = a[1];
    return 0;
  }
  static int32_t tim_find_association(Bios& b, A a) {
    std::string name;
    if (!b.ReadString(a[0], 64, &name)) return 0;
    const auto it = b.associations_.find(name);
    return it == b.associations_.end() ? 0 : AsI32(it->second);
  }

  // mot: motor 0 left, 1 right (KHEP_K2_MOTOR_LEFT / _RIGHT)
  static int32_t mot_reset(Bios& b, A) {
    b.cmd_[0] = b.cmd_[1] = 0;
    return 0;
  }
  static int32_t mot_config_speed_1m(Bios& b, A a) {
    if (!MotorOk(a[0])) return -1;
    for (int k = 0; k < 3; ++k) b.speed_pid_[a[0]][k] = AsI32(a[1 + k]);
    return 0;
  }
  static int32_t mot_get_position(Bios& b, A a) {
    if (!MotorOk(a[0])) return 0;
    const int32_t raw = a[0] == KHEP_K2_MOTOR_LEFT ? b.in_.left_pulses : b.in_.right_pulses;
    return static_cast<int32_t>(static_cast<uint32_t>(raw) -
                                static_cast<uint32_t>(b.pos_offset_[a[0]]));
  }
  static int32_t mot_get_speed(Bios& b, A a) {
    if (!MotorOk(a[0])) return 0;
    const double v = a[0] == KHEP_K2_MOTOR_LEFT ? b.in_.left_speed : b.in_.right_speed;
    return static_cast<int32_t>(std::lround(v));
  }
  static int32_t mot_stop(Bios& b, A) {
    b.cmd_[0] = b.cmd_[1] = 0;
    b.wheel_commands_++;
    return 0;
  }
  static int32_t mot_new_speed_2m(Bios& b, A a) {
    const bool right_first = b.config_.speed_2m_right_first < 0
                                 ? KHEP_K2_SPEED_2M_RIGHT_FIRST != 0
                                 : b.config_.speed_2m_right_first != 0;
    const int32_t first = AsI32(a[0]), second = AsI32(a[1]);
    b.cmd_[KHEP_K2_MOTOR_LEFT] = ClampI16(right_first ? second : first);
    b.cmd_[KHEP_K2_MOTOR_RIGHT] = ClampI16(right_first ? first : second);
    b.wheel_commands_++;
    return 0;
  }
  static int32_t mot_config_position_1m(Bios& b, A a) {
    if (!MotorOk(a[0])) return -1;
    for (int k = 0; k < 3; ++k) b.pos_pid_[a[0]][k] = AsI32(a[1 + k]);
    return 0;
  }
  static int32_t mot_config_profil_1m(Bios& b, A a) {
    if (!MotorOk(a[0])) return -1;
    b.profile_[a[0]][0] = AsI32(a[1]);
    b.profile_[a[0]][1] = AsI32(a[2]);
    return 0;
  }
  // Not in kbios_codes.h yet (its code is unknown: one of the 2-argument
  // mot codes, sheet 8.5); used automatically once the table names it.
  // Same argument order as mot_new_speed_2m (UNCERTAIN).
  static int32_t mot_put_sensors_2m(Bios& b, A a) {
    const bool right_first = b.config_.speed_2m_right_first < 0
                                 ? KHEP_K2_SPEED_2M_RIGHT_FIRST != 0
                                 : b.config_.speed_2m_right_first != 0;
    const int32_t left = AsI32(right_first ? a[1] : a[0]);
    const int32_t right = AsI32(right_first ? a[0] : a[1]);
    b.pos_offset_[KHEP_K2_MOTOR_LEFT] = static_cast<int32_t>(
        static_cast<uint32_t>(b.in_.left_pulses) - static_cast<uint32_t>(left));
    b.pos_offset_[KHEP_K2_MOTOR_RIGHT] = static_cast<int32_t>(
        static_cast<uint32_t>(b.in_.right_pulses) - static_cast<uint32_t>(right));
    return 0;
  }

  // sens
  static int32_t sens_reset(Bios&, A) { return 0; }
  static int32_t sens_get_pointer(Bios& b, A) { return AsI32(b.config_.ir_block_addr); }

  // var: user LEDs
  static int32_t Led(Bios& b, uint32_t n, int op) {
    const int32_t k = AsI32(n) - KHEP_K2_LED_BASE;
    if (k < 0 || k > 1) return -1;
    b.led_[k] = op == 2 ? !b.led_[k] : op == 1;
    return 0;
  }
  static int32_t var_reset(Bios& b, A) {
    b.led_[0] = b.led_[1] = false;
    return 0;
  }
  static int32_t var_on_led(Bios& b, A a) { return Led(b, a[0], 1); }
  static int32_t var_off_led(Bios& b, A a) { return Led(b, a[0], 0); }
  static int32_t var_change_led(Bios& b, A a) { return Led(b, a[0], 2); }

  // ser
  static int32_t ser_reset(Bios& b, A) {
    b.ser_owner_ = -1;
    return 0;
  }
  static int32_t ser_reserve_channel(Bios& b, A) {
    const int32_t me = Self(b).id;
    if (b.ser_owner_ >= 0 && b.ser_owner_ != me) {
      const Bios::Task* owner = b.FindTask(b.ser_owner_);
      if (owner != nullptr) return -1;  // held by a live task: busy
    }
    b.ser_owner_ = me;
    return 0;
  }
  static int32_t ser_release_channel(Bios& b, A) {
    if (b.ser_owner_ == Self(b).id) b.ser_owner_ = -1;
    return 0;
  }
  static int32_t ser_config(Bios&, A) { return 0; }
  static int32_t ser_send_buffer(Bios& b, A a) {
    const int32_t len = AsI32(a[1]);
    if (len < 0 || static_cast<size_t>(len) > b.config_.tx_capacity) return -1;
    if (b.tx_.size() + static_cast<size_t>(len) > b.config_.tx_capacity) return -1;  // busy
    std::vector<uint8_t> buf(static_cast<size_t>(len));
    if (!b.cpu_->Read(a[0], buf.data(), buf.size())) return -1;
    b.tx_.insert(b.tx_.end(), buf.begin(), buf.end());
    return 0;
  }
  static int32_t ser_receive_byte(Bios& b, A) {
    if (b.rx_.empty()) return -1;
    const uint8_t c = b.rx_.front();
    b.rx_.pop_front();
    return c;
  }

  static int32_t str_reset(Bios&, A) { return 0; }
  static int32_t com_reset(Bios&, A) { return 0; }
};

namespace {

struct Entry {
  BiosCallInfo info;
  int32_t (*fn)(Bios&, const uint32_t*);
};

// Generated from THE table: a kbios_codes.h entry without a BiosImpl
// handler of the same name does not compile.
const std::vector<Entry>& Entries() {
  static const std::vector<Entry> t = {
#define KHEP_PIL_X(trap, code, name, nargs, conf, src) \
  {{trap, code, #name, nargs, conf, src}, &BiosImpl::name},
      KHEP_K2_BIOS_CALLS(KHEP_PIL_X)
#undef KHEP_PIL_X
  };
  return t;
}

}  // namespace

const std::vector<BiosCallInfo>& BiosCalls() {
  static const std::vector<BiosCallInfo> t = [] {
    std::vector<BiosCallInfo> v;
    for (const Entry& e : Entries()) v.push_back(e.info);
    return v;
  }();
  return t;
}

const BiosCallInfo* FindBiosCall(uint8_t trap, uint16_t code) {
  for (const BiosCallInfo& c : BiosCalls())
    if (c.trap == trap && c.code == code) return &c;
  return nullptr;
}

const BiosCallInfo* FindBiosCall(const std::string& name) {
  for (const BiosCallInfo& c : BiosCalls())
    if (name == c.name) return &c;
  return nullptr;
}

const char* BiosConfidenceName(int confidence) {
  switch (confidence) {
    case KHEP_K2_CONFIRMED:
      return "CONFIRMED";
    case KHEP_K2_INFERRED:
      return "INFERRED";
    default:
      return "GUESSED";
  }
}

// ---- the kernel ----

Bios::Bios(Cpu* cpu, BiosConfig config)
    : cpu_(cpu), config_(std::move(config)), calls_(Entries().size(), 0) {
  cpu_->set_exception_handler([this](uint32_t v) { OnException(v); });
  cpu_->set_stop_address(kCpuStopAddr);
}

bool Bios::Boot(uint32_t entry, uint32_t stack_top, uint32_t initial_sr, uint32_t start_ms,
                std::string* err) {
  // The exit trap every task returns into: trap #15, code 0.
  if (!cpu_->Write16(kTaskExitAddr, kTrapInsn | 15) || !cpu_->Write16(kTaskExitAddr + 2, 0)) {
    *err = "ROM page not mapped at " + Hex(kTaskExitAddr);
    return false;
  }
  Task main;
  main.id = 0;
  main.name = "main";
  main.ctx.sr = initial_sr;
  main.ctx.a[7] = stack_top - 4;
  main.ctx.pc = entry;
  main.wake_ms = start_ms;
  main.alive = true;
  if (!cpu_->Write32(main.ctx.a[7], kTaskExitAddr)) {
    *err = "stack top " + Hex(stack_top) + " not in mapped RAM";
    return false;
  }
  tasks_.assign(1, main);
  cpu_->Restore(main.ctx);
  current_ = 0;
  now_ = start_ms;
  // Zeros until the first RunUntil() writes the simulator's readings.
  WriteIrBlock();
  next_refresh_ = start_ms;
  if (faulted_) {
    *err = fault_;
    return false;
  }
  return true;
}

bool Bios::ended() const {
  return std::none_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.alive; });
}

int Bios::alive_tasks() const {
  return static_cast<int>(
      std::count_if(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.alive; }));
}

int Bios::current_task() const {
  return current_ >= 0 ? tasks_[static_cast<size_t>(current_)].id : -1;
}

Bios::Task* Bios::FindTask(int32_t id) {
  for (Task& t : tasks_)
    if (t.alive && t.id == id) return &t;
  return nullptr;
}

bool Bios::ReadString(uint32_t addr, size_t max, std::string* s) const {
  s->clear();
  for (size_t i = 0; i < max; ++i) {
    uint8_t c;
    if (!cpu_->Read(addr + static_cast<uint32_t>(i), &c, 1)) return false;
    if (c == 0) return true;
    s->push_back(static_cast<char>(c));
  }
  return true;
}

void Bios::Fault(const std::string& why) {
  if (!faulted_) {
    faulted_ = true;
    fault_ = why;
  }
  cpu_->Stop();
}

void Bios::WriteIrBlock() {
  for (int i = 0; i < 8; ++i) {
    const uint32_t p = config_.ir_block_addr + KHEP_K2_IR_PROX_OFFSET +
                       static_cast<uint32_t>(i) * KHEP_K2_IR_ELEM_BYTES;
    const uint32_t q = config_.ir_block_addr + KHEP_K2_IR_AMBIENT_OFFSET +
                       static_cast<uint32_t>(i) * KHEP_K2_IR_ELEM_BYTES;
    const bool ok = KHEP_K2_IR_ELEM_BYTES == 2
                        ? cpu_->Write16(p, in_.ir[static_cast<size_t>(i)]) &&
                              cpu_->Write16(q, in_.ambient[static_cast<size_t>(i)])
                        : cpu_->Write32(p, in_.ir[static_cast<size_t>(i)]) &&
                              cpu_->Write32(q, in_.ambient[static_cast<size_t>(i)]);
    if (!ok) {
      Fault("IR block at " + Hex(config_.ir_block_addr) + " is not in mapped RAM");
      return;
    }
  }
}

void Bios::RefreshSensors(uint32_t now_ms) {
  const uint32_t period = std::max<uint32_t>(config_.ir_refresh_ms, 1);
  if (now_ms < next_refresh_) return;
  WriteIrBlock();
  next_refresh_ = (now_ms / period + 1) * period;
}

int Bios::PickReady(uint32_t now_ms) const {
  // Earliest wake-up first; among equals, the task after the current one.
  int best = -1;
  const int n = static_cast<int>(tasks_.size());
  for (int k = 1; k <= n; ++k) {
    const int i = (std::max(current_, 0) + k) % n;
    const Task& t = tasks_[static_cast<size_t>(i)];
    if (!t.alive || t.waiting_event || t.wake_ms > now_ms) continue;
    if (best < 0 || t.wake_ms < tasks_[static_cast<size_t>(best)].wake_ms) best = i;
  }
  return best;
}

void Bios::SwitchTo(int index) {
  if (index == current_) return;
  if (current_ >= 0 && tasks_[static_cast<size_t>(current_)].alive)
    tasks_[static_cast<size_t>(current_)].ctx = cpu_->Save();
  current_ = index;
  cpu_->Restore(tasks_[static_cast<size_t>(index)].ctx);
}

bool Bios::RunUntil(uint32_t now_ms) {
  if (faulted_) return false;
  RefreshSensors(now_ms);
  const uint64_t call_start = cpu_->instructions();
  for (;;) {
    const int next = PickReady(now_ms);
    if (next < 0) break;
    Task& t = tasks_[static_cast<size_t>(next)];
    now_ = std::max(now_, t.wake_ms);
    SwitchTo(next);
    if (config_.instructions_per_ms > 0) {
      if (!budget_valid_ || budget_ms_ != now_) {
        budget_ms_ = now_;
        budget_start_ = cpu_->instructions();
        budget_valid_ = true;
      }
      cpu_->set_instruction_limit(budget_start_ + config_.instructions_per_ms);
    } else {
      cpu_->set_instruction_limit(call_start + config_.runaway_instructions);
    }
    action_ = Action::kNone;
    const CpuStop stop = cpu_->Run();
    if (faulted_) return false;
    Task& cur = tasks_[static_cast<size_t>(current_)];
    if (stop == CpuStop::kFault) {
      Fault("CPU fault in task " + std::to_string(cur.id) + " (" + cur.name +
            "): " + cpu_->fault());
      return false;
    }
    if (stop == CpuStop::kLimit) {
      if (config_.instructions_per_ms > 0) {
        cur.wake_ms = now_ + 1;  // preempted: this ms of CPU is used up
        continue;
      }
      Fault("runaway: " + std::to_string(config_.runaway_instructions) +
            " instructions without every task sleeping past sim time " + std::to_string(now_ms) +
            " ms (task " + std::to_string(cur.id) + ", PC " + Hex(cpu_->pc()) + ")");
      return false;
    }
    // kStopped: a call asked for it (suspend, yield, wait, exit).
    if (action_ == Action::kExit) cur.alive = false;
  }
  now_ = std::max(now_, now_ms);
  cpu_->set_instruction_limit(0);
  return true;
}

size_t Bios::PushRx(const uint8_t* buf, size_t len) {
  size_t n = 0;
  for (; n < len; ++n) {
    if (rx_.size() >= config_.rx_capacity) {
      rx_overruns_ += len - n;
      break;
    }
    rx_.push_back(buf[n]);
  }
  return n;
}

size_t Bios::PopTx(uint8_t* buf, size_t cap) {
  const size_t n = std::min(cap, tx_.size());
  std::copy(tx_.begin(), tx_.begin() + static_cast<long>(n), buf);
  tx_.erase(tx_.begin(), tx_.begin() + static_cast<long>(n));
  return n;
}

void Bios::OnException(uint32_t vector) {
  const uint32_t pc = cpu_->pc();
  if (vector < 32 || vector > 47) {
    Fault(std::string("CPU exception: ") + VectorName(vector) + " (vector " +
          std::to_string(vector) + ") at PC " + Hex(pc));
    return;
  }
  const uint8_t trap = static_cast<uint8_t>(vector - 32);
  // Unicorn leaves PC at the trap instruction (QEMU adds the 2 bytes only
  // when it builds the real exception frame); accept a PC already past it.
  uint16_t w = 0;
  const bool at_trap = cpu_->Read16(pc, &w) && w == (kTrapInsn | trap);
  const uint32_t trap_pc = at_trap ? pc : pc - 2;
  const uint32_t code_addr = trap_pc + 2;
  if (trap == 15 && trap_pc == kTaskExitAddr) {
    action_ = Action::kExit;  // a task's entry function returned
    cpu_->Stop();
    return;
  }
  uint16_t code = 0;
  if (!cpu_->Read16(code_addr, &code)) {
    Fault("trap #" + std::to_string(trap) + " at PC " + Hex(trap_pc) + ": code word not readable");
    return;
  }
  const std::vector<Entry>& table = Entries();
  size_t idx = 0;
  while (idx < table.size() && !(table[idx].info.trap == trap && table[idx].info.code == code))
    ++idx;
  if (idx == table.size()) {
    Fault("unknown BIOS call: trap #" + std::to_string(trap) + " code " + Hex(code, 4) + " at PC " +
          Hex(trap_pc));
    return;
  }
  const Entry& e = table[idx];
  uint32_t args[8] = {};
  const uint32_t sp = cpu_->a(7);
  for (int i = 0; i < e.info.nargs; ++i) {
    if (!cpu_->Read32(sp + 4u * static_cast<uint32_t>(i), &args[i])) {
      Fault(std::string("BIOS call ") + e.info.name + " at PC " + Hex(trap_pc) +
            ": arguments not readable at SP " + Hex(sp));
      return;
    }
  }
  cpu_->set_pc(code_addr + 2);
  calls_[idx]++;
  total_calls_++;
  const int32_t r = e.fn(*this, args);
  cpu_->set_d(0, static_cast<uint32_t>(r));
  if (trace_) trace_(e.info, args, r);
  if (action_ != Action::kNone) cpu_->Stop();
}

}  // namespace khep::pil
