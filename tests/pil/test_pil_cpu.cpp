// The emulated CPU and kernel on tiny hand-assembled images: trap decoding,
// unknown codes, CPU exceptions, memory faults, timed suspends, serial
// queues, tasks, the wheel-argument order and instruction counting.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "khep/pil/bios.hpp"
#include "khep/pil/pil_board.hpp"
#include "khep/srec.hpp"
#include "pil_asm.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

using khep::pil::PilBoard;
using khep::pil::PilConfig;
using khep::pil::testing::Asm;
using khep::pil::testing::kOrg;

PilBoard Loaded(const Asm& a, PilConfig c = {}) {
  PilBoard pil(c);
  std::string err;
  if (!pil.Load(a.image(), 0, &err)) {
    std::printf("load: %s\n", err.c_str());
    fail();
  }
  return pil;
}

// RunUntil that says why it stopped.
bool Run(PilBoard& pil, uint32_t t) {
  const bool ok = pil.RunUntil(t);
  if (!ok) std::printf("  stopped at %u ms: %s\n", t, pil.fault().c_str());
  return ok;
}

uint32_t Mem32(PilBoard& pil, uint32_t addr) {
  uint32_t v = 0;
  assert_true(pil.cpu()->Read32(addr, &v));
  return v;
}

void ExpectFault(PilBoard& pil, const std::vector<std::string>& parts) {
  assert_false(pil.RunUntil(0));
  assert_true(pil.faulted());
  std::printf("  fault: %s\n", pil.fault().c_str());
  for (const std::string& p : parts) {
    if (pil.fault().find(p) == std::string::npos) {
      std::printf("  missing \"%s\"\n", p.c_str());
      fail();
    }
  }
  assert_false(pil.RunUntil(1));  // stays stopped
  assert_int_equal(pil.cmd_left(), 0);
}

void test_unknown_trap_code_names_code_and_pc(void** state) {
  (void)state;
  Asm a;
  a.w(0x4E71);      // nop
  a.trap(0, 0x60);  // var_reset: known
  a.trap(0, 0xEE);  // not in kbios_codes.h
  PilBoard pil = Loaded(a);
  ExpectFault(pil, {"unknown BIOS call", "trap #0", "code 0x00EE", "PC 0x00108006"});

  Asm b;
  b.trap(6, 0x05);  // trap #6 knows only com_reset (0x00)
  PilBoard p6 = Loaded(b);
  ExpectFault(p6, {"trap #6", "code 0x0005", "PC 0x00108000"});

  Asm c;
  c.trap(0, 0x40);
  c.trap(3, 0x00);  // a trap vector the kernel does not use
  PilBoard p3 = Loaded(c);
  ExpectFault(p3, {"trap #3", "PC 0x00108004"});
}

void test_cpu_exceptions_and_memory_faults(void** state) {
  (void)state;
  Asm a;
  a.w(0x4E71);
  a.w(0x4AFC);  // illegal
  PilBoard ill = Loaded(a);
  ExpectFault(ill, {"illegal instruction", "vector 4", "PC 0x00108002"});

  Asm d;
  d.w(0x7000);  // moveq #0,d0
  d.w(0x7205);  // moveq #5,d1
  d.w(0x82C0);  // divu.w d0,d1
  PilBoard div = Loaded(d);
  ExpectFault(div, {"divide by zero", "vector 5"});

  Asm m;
  m.w(0x2039);  // move.l 0x00300000,d0
  m.l(0x00300000);
  PilBoard mem = Loaded(m);
  ExpectFault(mem, {"unmapped", "0x00300000"});

  Asm r;
  r.w(0x42B9);  // clr.l 0x00000100: the ROM is read-only
  r.l(0x00000100);
  PilBoard rom = Loaded(r);
  ExpectFault(rom, {"0x00000100"});
}

void test_runaway_is_stopped(void** state) {
  (void)state;
  Asm a;
  a.bra_s(a.here());  // bra.s * : never suspends
  PilConfig c;
  c.bios.runaway_instructions = 200000;
  PilBoard pil = Loaded(a, c);
  ExpectFault(pil, {"runaway", "200000", "PC 0x00108000"});
}

// Program: log tim_get_ticcount() to 0x120000.. and suspend 5 ms, for ever.
Asm TickLogger() {
  Asm a;
  a.w(0x41F9);  // lea 0x120000,a0
  a.l(0x120000);
  const uint32_t loop = a.here();
  a.trap(0, 0x17);  // tim_get_ticcount
  a.w(0x20C0);      // move.l d0,(a0)+
  a.suspend(5);
  a.bra_s(loop);
  return a;
}

void test_suspend_is_how_time_passes(void** state) {
  (void)state;
  PilBoard pil = Loaded(TickLogger());
  for (uint32_t t = 0; t <= 52; ++t) assert_true(Run(pil, t));
  for (uint32_t k = 0; k <= 10; ++k) assert_int_equal(Mem32(pil, 0x120000 + 4 * k), 5 * k);
  assert_int_equal(Mem32(pil, 0x120000 + 4 * 11), 0);  // 55 ms not reached yet
  // One big step runs every expired suspend, each at its own time.
  assert_true(Run(pil, 100));
  for (uint32_t k = 11; k <= 20; ++k) assert_int_equal(Mem32(pil, 0x120000 + 4 * k), 5 * k);
}

void test_serial_echo_through_the_kernel(void** state) {
  (void)state;
  const Asm a = khep::pil::testing::EchoPlusOne();
  PilBoard pil = Loaded(a);
  assert_true(Run(pil, 0));
  const std::string in = "HAL";
  assert_int_equal(pil.PushRx(reinterpret_cast<const uint8_t*>(in.data()), in.size()), 3);
  assert_true(Run(pil, 1));
  uint8_t out[8] = {};
  assert_int_equal(pil.PopTx(out, sizeof(out)), 3);
  assert_memory_equal(out, "IBM", 3);
  assert_int_equal(pil.PopTx(out, sizeof(out)), 0);
}

void test_speed_2m_argument_order(void** state) {
  (void)state;
  Asm a;
  a.pea(static_cast<uint32_t>(-3));  // second argument
  a.pea(5);                          // first argument
  a.trap(0, 0x39);                   // mot_new_speed_2m(5, -3)
  a.pop(2);
  a.suspend(1000);
  for (int right_first : {1, 0, -1}) {
    PilConfig c;
    c.bios.speed_2m_right_first = right_first;
    PilBoard pil = Loaded(a, c);
    assert_true(Run(pil, 0));
    // -1 = the board's KHEP_K2_SPEED_2M_RIGHT_FIRST, which is 1 (right first).
    const bool rf = right_first != 0;
    assert_int_equal(pil.cmd_right(), rf ? 5 : -3);
    assert_int_equal(pil.cmd_left(), rf ? -3 : 5);
  }
}

void test_tasks_run_and_end(void** state) {
  (void)state;
  Asm a;
  const uint32_t kCounter = 0x121000;
  const size_t entry_at = a.b.size() + 2;
  a.pea(0);         // entry, patched below
  a.pea(0x130000);  // stack top
  const size_t name_at = a.b.size() + 2;
  a.pea(0);         // name, patched below
  a.trap(0, 0x11);  // tim_new_task(name, stack top, entry)
  a.pop(3);
  a.w(0x23C0);  // move.l d0,0x121004: the id
  a.l(kCounter + 4);
  const size_t entry2_at = a.b.size() + 2;
  a.pea(0);
  a.pea(0x12F000);
  a.pea(0);
  a.trap(0, 0x11);  // a second task that returns at once
  a.pop(3);
  const uint32_t main_loop = a.here();
  a.suspend(1000);
  a.bra_s(main_loop);
  const uint32_t task = a.here();
  a.w(0x52B9);  // addq.l #1,counter
  a.l(kCounter);
  a.suspend(10);
  a.bra_s(task);
  const uint32_t task2 = a.here();
  a.w(0x4E75);  // rts: into the kernel's exit trap
  const uint32_t name = a.here();
  for (char ch : std::string("worker")) a.b.push_back(static_cast<uint8_t>(ch));
  a.b.push_back(0);
  auto patch = [&](size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k)
      a.b[at + static_cast<size_t>(k)] = static_cast<uint8_t>(v >> (24 - 8 * k));
  };
  patch(entry_at, task);
  patch(entry2_at, task2);
  patch(name_at, name);
  PilBoard pil = Loaded(a);
  for (uint32_t t = 0; t <= 95; ++t) assert_true(Run(pil, t));
  assert_int_equal(Mem32(pil, kCounter + 4), 1);   // first new task id
  assert_int_equal(Mem32(pil, kCounter), 10);      // ran at 0, 10, ..., 90
  assert_int_equal(pil.bios()->alive_tasks(), 2);  // main and the worker
}

void test_instruction_counting_is_exact(void** state) {
  (void)state;
  Asm a;
  a.w(0x223C);  // move.l #1000,d1
  a.l(1000);
  const uint32_t loop = a.here();
  a.w(0x5381);            // subq.l #1,d1
  a.bcc_s(0x6600, loop);  // bne.s loop
  const uint32_t idle = a.here();
  a.pea(1);
  a.trap(0, 0x13);  // tim_suspend_task(1)
  a.pop(1);
  a.bra_s(idle);
  PilBoard pil = Loaded(a);
  assert_true(Run(pil, 0));
  // move.l + 1000 x (subq, bne) + pea + trap.
  std::printf("  instructions after the loop: %llu (blocks %llu)\n",
              static_cast<unsigned long long>(pil.instructions()),
              static_cast<unsigned long long>(pil.blocks()));
  assert_int_equal(pil.instructions(), 1 + 2000 + 2);
  // Each later ms: lea, bra, pea, trap = 4 instructions.
  for (uint32_t t = 1; t <= 30; ++t) assert_true(Run(pil, t));
  assert_int_equal(pil.instructions(), 2003 + 30 * 4);
  // Windows [0,10), [10,20) and [20,30) are complete.
  assert_int_equal(pil.tick_stats().windows, 3);
  assert_int_equal(pil.tick_stats().max, 2003 + 9 * 4);
  assert_int_equal(pil.tick_stats().min, 40);
}

void test_cpu_speed_model_delays_time(void** state) {
  (void)state;
  Asm a;
  a.w(0x223C);  // move.l #2000,d1
  a.l(2000);
  const uint32_t loop = a.here();
  a.w(0x5381);
  a.bcc_s(0x6600, loop);
  a.trap(0, 0x17);  // tim_get_ticcount after 4000 instructions
  a.w(0x23C0);      // move.l d0,0x120000
  a.l(0x120000);
  a.suspend(1000);
  PilConfig c;
  c.bios.instructions_per_ms = 500;  // a slow CPU: the loop takes 8 ms
  PilBoard pil = Loaded(a, c);
  for (uint32_t t = 0; t <= 20; ++t) assert_true(Run(pil, t));
  const uint32_t tic = Mem32(pil, 0x120000);
  std::printf("  loop of 4001 instructions at 500/ms ended at %u ms\n", tic);
  assert_true(tic >= 7 && tic <= 9);
}

void test_table_is_the_boards(void** state) {
  (void)state;
  // Spot checks against kbios_codes.h (sheet 8.5 CONFIRMED entries).
  const khep::pil::BiosCallInfo* s = khep::pil::FindBiosCall(0, 0x13);
  assert_non_null(s);
  assert_string_equal(s->name, "tim_suspend_task");
  assert_int_equal(s->nargs, 1);
  assert_string_equal(khep::pil::BiosConfidenceName(s->confidence), "CONFIRMED");
  const khep::pil::BiosCallInfo* c = khep::pil::FindBiosCall("com_reset");
  assert_non_null(c);
  assert_int_equal(c->trap, 6);
  assert_null(khep::pil::FindBiosCall(0, 0xEE));
  int confirmed = 0;
  for (const auto& e : khep::pil::BiosCalls()) confirmed += e.confidence == 2;
  std::printf("  %zu table entries, %d confirmed\n", khep::pil::BiosCalls().size(), confirmed);
  assert_int_equal(confirmed, 14);  // the sheet's confirmed set
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_unknown_trap_code_names_code_and_pc),
      cmocka_unit_test(test_cpu_exceptions_and_memory_faults),
      cmocka_unit_test(test_runaway_is_stopped),
      cmocka_unit_test(test_suspend_is_how_time_passes),
      cmocka_unit_test(test_serial_echo_through_the_kernel),
      cmocka_unit_test(test_speed_2m_argument_order),
      cmocka_unit_test(test_tasks_run_and_end),
      cmocka_unit_test(test_instruction_counting_is_exact),
      cmocka_unit_test(test_cpu_speed_model_delays_time),
      cmocka_unit_test(test_table_is_the_boards),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
