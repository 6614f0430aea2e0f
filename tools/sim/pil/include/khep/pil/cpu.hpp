// An emulated 68020-class CPU (Unicorn 2, Debian's libunicorn-dev) for the
// robot image. The Khepera II's MC68331 has a CPU32 core; GCC's
// -mcpu=cpu32 output is a subset of the 68020 (tests/image proves the image
// uses no 68020-only instruction), so Unicorn's M68020 model runs it.
// Not modelled: CPU32-only instructions (tbl, lpstop, bgnd), the address
// error a CPU32 raises on an odd word access (the 68020 allows it), cycle
// timing, the SIM/QSM/GPT peripherals.
//
// The CPU knows nothing of the K-Team kernel: every exception (trap #n,
// illegal instruction, divide by zero, ...) goes to the exception handler
// (bios.hpp installs one). Run() executes from the current PC until a
// handler calls Stop(), an instruction limit is reached, or a fault
// (unmapped or protected memory) ends it.
//
// Instruction counting: a block hook (UC_HOOK_BLOCK) adds each executed
// translation block's instruction count, learnt once per block address from
// Unicorn's TB cache (uc_ctl_request_cache, outside the hook). Exact for
// straight blocks; a block left early (a fault, Stop) counts whole.
// Per-instruction hooks are avoided: they slow Unicorn down several times.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

// Unicorn's handle, without its header in ours.
struct uc_struct;

namespace khep::pil {

// Register file of one task (for context switches).
struct CpuContext {
  uint32_t d[8] = {};
  uint32_t a[8] = {};  // a[7] = the active stack pointer
  uint32_t pc = 0;
  uint32_t sr = 0;
};

enum class CpuStop : uint8_t {
  kStopped,  // a handler called Stop()
  kLimit,    // the instruction limit was reached
  kFault,    // memory fault or emulator error: fault() says what
};

// Memory permissions for Map().
enum CpuProt : uint32_t {
  kCpuRead = 1,
  kCpuWrite = 2,
  kCpuExec = 4,
  kCpuAll = 7,
};

class Cpu {
 public:
  // vector: the m68k exception vector (32 + n for trap #n, 4 illegal,
  // 5 divide by zero, ...). PC is the faulting / trap instruction's address.
  using ExceptionHandler = std::function<void(uint32_t vector)>;

  Cpu();
  ~Cpu();
  Cpu(const Cpu&) = delete;
  Cpu& operator=(const Cpu&) = delete;

  // Create the engine (M68020 model) and its hooks. False with *err set.
  bool Open(std::string* err);
  bool is_open() const { return uc_ != nullptr; }

  // Map [addr, addr + size), both multiples of 4 KiB, zero-filled.
  bool Map(uint32_t addr, uint32_t size, uint32_t prot, std::string* err);
  // Byte access to emulated memory (big-endian target). False if any byte
  // is unmapped.
  bool Write(uint32_t addr, const void* data, size_t n);
  bool Read(uint32_t addr, void* data, size_t n) const;
  bool Read16(uint32_t addr, uint16_t* v) const;
  bool Read32(uint32_t addr, uint32_t* v) const;
  bool Write32(uint32_t addr, uint32_t v);
  bool Write16(uint32_t addr, uint16_t v);

  uint32_t pc() const;
  void set_pc(uint32_t v);
  uint32_t d(int i) const;
  void set_d(int i, uint32_t v);
  uint32_t a(int i) const;
  void set_a(int i, uint32_t v);
  uint32_t sr() const;
  void set_sr(uint32_t v);
  CpuContext Save() const;
  void Restore(const CpuContext& c);

  void set_exception_handler(ExceptionHandler h) { on_exception_ = std::move(h); }

  // Run from pc() until Stop(), the limit or a fault (see CpuStop).
  CpuStop Run();
  // From an exception handler: end Run() once the handler returns, before
  // any further instruction (the PC the handler leaves is kept for the next
  // Run()). Implemented by sending the CPU to stop_address(), the `until`
  // address of every run: uc_emu_stop() is ignored inside Unicorn 2.0's
  // interrupt hooks.
  void Stop();
  // Where Stop() parks the CPU: must be mapped executable and never be
  // reached by the program itself (it would look like a fault).
  void set_stop_address(uint32_t a) { stop_addr_ = a; }
  uint32_t stop_address() const { return stop_addr_; }
  static constexpr uint32_t kDefaultStopAddress = 0x00000408;
  // Run() ends with kLimit once instructions() reaches this (block
  // granularity); 0 = no limit.
  void set_instruction_limit(uint64_t total) { limit_ = total; }

  // What ended the last Run() with kFault.
  const std::string& fault() const { return fault_; }

  uint64_t instructions() const { return instructions_; }
  uint64_t blocks() const { return blocks_; }

 private:
  static void OnBlock(uc_struct* uc, uint64_t addr, uint32_t size, void* self);
  static void OnInterrupt(uc_struct* uc, uint32_t intno, void* self);
  static bool OnInvalid(uc_struct* uc, int type, uint64_t addr, int size, int64_t value,
                        void* self);
  void ResolvePending();
  uint32_t Reg(int id) const;
  void SetReg(int id, uint32_t v);

  uc_struct* uc_ = nullptr;
  ExceptionHandler on_exception_;
  std::unordered_map<uint32_t, uint16_t> icount_;  // block address -> instructions
  struct Pending {
    uint64_t execs = 0;    // executions since the last Run() began
    uint64_t guessed = 0;  // instructions already counted for them
  };
  std::unordered_map<uint32_t, Pending> pending_;  // blocks not yet known
  uint64_t instructions_ = 0;
  uint64_t blocks_ = 0;
  uint64_t limit_ = 0;
  bool limit_hit_ = false;
  uint32_t stop_addr_ = kDefaultStopAddress;
  bool stop_requested_ = false;
  uint32_t resume_pc_ = 0;  // the PC to continue from after a Stop()
  std::string fault_;
  std::string invalid_;  // the last invalid access, from its hook
};

}  // namespace khep::pil
