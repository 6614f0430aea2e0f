#include "khep/pil/cpu.hpp"

#include <unicorn/unicorn.h>

#include <cstdio>

namespace khep::pil {
namespace {

std::string Hex(uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof(b), "0x%08llX", static_cast<unsigned long long>(v));
  return b;
}

// Block sizes are learnt after Run(); meanwhile assume 3 bytes an instruction.
constexpr uint32_t kGuessBytesPerInsn = 3;

}  // namespace

Cpu::Cpu() = default;

Cpu::~Cpu() {
  if (uc_) uc_close(uc_);
}

bool Cpu::Open(std::string* err) {
  uc_err e = uc_open(UC_ARCH_M68K, UC_MODE_BIG_ENDIAN, &uc_);
  if (e != UC_ERR_OK) {
    *err = std::string("unicorn: uc_open: ") + uc_strerror(e);
    uc_ = nullptr;
    return false;
  }
  // 68020: the nearest model that is a superset of the CPU32's user code.
  e = uc_ctl_set_cpu_model(uc_, UC_CPU_M68K_M68020);
  uc_hook h;
  if (e == UC_ERR_OK)
    e = uc_hook_add(uc_, &h, UC_HOOK_BLOCK, reinterpret_cast<void*>(&Cpu::OnBlock), this, 1, 0);
  if (e == UC_ERR_OK)
    e = uc_hook_add(uc_, &h, UC_HOOK_INTR, reinterpret_cast<void*>(&Cpu::OnInterrupt), this, 1, 0);
  if (e == UC_ERR_OK)
    e = uc_hook_add(uc_, &h, UC_HOOK_MEM_INVALID, reinterpret_cast<void*>(&Cpu::OnInvalid), this, 1,
                    0);
  if (e != UC_ERR_OK) {
    *err = std::string("unicorn: ") + uc_strerror(e);
    uc_close(uc_);
    uc_ = nullptr;
    return false;
  }
  return true;
}

bool Cpu::Map(uint32_t addr, uint32_t size, uint32_t prot, std::string* err) {
  uint32_t p = 0;
  if (prot & kCpuRead) p |= UC_PROT_READ;
  if (prot & kCpuWrite) p |= UC_PROT_WRITE;
  if (prot & kCpuExec) p |= UC_PROT_EXEC;
  const uc_err e = uc_mem_map(uc_, addr, size, p);
  if (e != UC_ERR_OK) {
    *err = "unicorn: map " + Hex(addr) + " + " + Hex(size) + ": " + uc_strerror(e);
    return false;
  }
  return true;
}

bool Cpu::Write(uint32_t addr, const void* data, size_t n) {
  return n == 0 || uc_mem_write(uc_, addr, data, n) == UC_ERR_OK;
}

bool Cpu::Read(uint32_t addr, void* data, size_t n) const {
  return n == 0 || uc_mem_read(uc_, addr, data, n) == UC_ERR_OK;
}

bool Cpu::Read16(uint32_t addr, uint16_t* v) const {
  uint8_t b[2];
  if (!Read(addr, b, 2)) return false;
  *v = static_cast<uint16_t>(b[0] << 8 | b[1]);
  return true;
}

bool Cpu::Read32(uint32_t addr, uint32_t* v) const {
  uint8_t b[4];
  if (!Read(addr, b, 4)) return false;
  *v = uint32_t{b[0]} << 24 | uint32_t{b[1]} << 16 | uint32_t{b[2]} << 8 | b[3];
  return true;
}

bool Cpu::Write32(uint32_t addr, uint32_t v) {
  const uint8_t b[4] = {static_cast<uint8_t>(v >> 24), static_cast<uint8_t>(v >> 16),
                        static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v)};
  return Write(addr, b, 4);
}

bool Cpu::Write16(uint32_t addr, uint16_t v) {
  const uint8_t b[2] = {static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v)};
  return Write(addr, b, 2);
}

uint32_t Cpu::Reg(int id) const {
  uint32_t v = 0;
  uc_reg_read(uc_, id, &v);
  return v;
}

void Cpu::SetReg(int id, uint32_t v) { uc_reg_write(uc_, id, &v); }

uint32_t Cpu::pc() const { return Reg(UC_M68K_REG_PC); }
void Cpu::set_pc(uint32_t v) { SetReg(UC_M68K_REG_PC, v); }
uint32_t Cpu::d(int i) const { return Reg(UC_M68K_REG_D0 + i); }
void Cpu::set_d(int i, uint32_t v) { SetReg(UC_M68K_REG_D0 + i, v); }
uint32_t Cpu::a(int i) const { return Reg(UC_M68K_REG_A0 + i); }
void Cpu::set_a(int i, uint32_t v) { SetReg(UC_M68K_REG_A0 + i, v); }
uint32_t Cpu::sr() const { return Reg(UC_M68K_REG_SR); }
void Cpu::set_sr(uint32_t v) { SetReg(UC_M68K_REG_SR, v); }

CpuContext Cpu::Save() const {
  CpuContext c;
  for (int i = 0; i < 8; ++i) {
    c.d[i] = d(i);
    c.a[i] = a(i);
  }
  c.sr = sr();
  c.pc = pc();
  return c;
}

void Cpu::Restore(const CpuContext& c) {
  set_sr(c.sr);  // first: the mode bits select which stack pointer a7 is
  for (int i = 0; i < 8; ++i) {
    set_d(i, c.d[i]);
    set_a(i, c.a[i]);
  }
  set_pc(c.pc);
}

void Cpu::Stop() {
  if (stop_requested_) return;
  stop_requested_ = true;
  resume_pc_ = pc();
  set_pc(stop_addr_);
}

void Cpu::OnBlock(uc_struct* /*uc*/, uint64_t addr, uint32_t size, void* self) {
  Cpu* c = static_cast<Cpu*>(self);
  c->blocks_++;
  const uint32_t a = static_cast<uint32_t>(addr);
  const auto it = c->icount_.find(a);
  if (it != c->icount_.end()) {
    c->instructions_ += it->second;
  } else {
    const uint64_t g = size / kGuessBytesPerInsn + 1;
    Pending& p = c->pending_[a];
    p.execs++;
    p.guessed += g;
    c->instructions_ += g;
  }
  if (c->limit_ != 0 && c->instructions_ >= c->limit_ && !c->limit_hit_) {
    c->limit_hit_ = true;
    uc_emu_stop(c->uc_);
  }
}

void Cpu::OnInterrupt(uc_struct* /*uc*/, uint32_t intno, void* self) {
  Cpu* c = static_cast<Cpu*>(self);
  if (c->on_exception_) {
    c->on_exception_(intno);
  } else {
    c->fault_ = "exception vector " + std::to_string(intno) + " with no handler";
    c->Stop();
  }
}

bool Cpu::OnInvalid(uc_struct* /*uc*/, int type, uint64_t addr, int size, int64_t /*value*/,
                    void* self) {
  Cpu* c = static_cast<Cpu*>(self);
  const char* what = "access";
  switch (type) {
    case UC_MEM_READ_UNMAPPED:
      what = "read of unmapped";
      break;
    case UC_MEM_WRITE_UNMAPPED:
      what = "write to unmapped";
      break;
    case UC_MEM_FETCH_UNMAPPED:
      what = "fetch from unmapped";
      break;
    case UC_MEM_WRITE_PROT:
      what = "write to read-only";
      break;
    case UC_MEM_READ_PROT:
      what = "read of protected";
      break;
    case UC_MEM_FETCH_PROT:
      what = "fetch from non-executable";
      break;
    default:
      break;
  }
  c->invalid_ =
      std::string(what) + " memory at " + Hex(addr) + " (" + std::to_string(size) + " bytes)";
  return false;  // not handled: the emulation stops with an error
}

void Cpu::ResolvePending() {
  for (const auto& [addr, p] : pending_) {
    uc_tb tb{};
    if (uc_ctl_request_cache(uc_, addr, &tb) != UC_ERR_OK || tb.icount == 0) continue;
    icount_[addr] = tb.icount;
    instructions_ = instructions_ - p.guessed + p.execs * tb.icount;
  }
  pending_.clear();
}

CpuStop Cpu::Run() {
  limit_hit_ = false;
  stop_requested_ = false;
  fault_.clear();
  invalid_.clear();
  if (limit_ != 0 && instructions_ >= limit_) return CpuStop::kLimit;
  const uint32_t start = pc();
  const uc_err e = uc_emu_start(uc_, start, stop_addr_, 0, 0);
  ResolvePending();
  if (stop_requested_) set_pc(resume_pc_);
  if (e != UC_ERR_OK) {
    fault_ = std::string(uc_strerror(e));
    if (!invalid_.empty()) fault_ += ": " + invalid_;
    fault_ += " at PC " + Hex(pc());
    return CpuStop::kFault;
  }
  if (!fault_.empty()) return CpuStop::kFault;
  if (limit_hit_) return CpuStop::kLimit;
  if (!stop_requested_) {
    fault_ = "the program reached the kernel's stop address " + Hex(stop_addr_);
    return CpuStop::kFault;
  }
  return CpuStop::kStopped;
}

}  // namespace khep::pil
