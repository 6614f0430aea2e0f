// Test helper: a minimal 68k assembler for hand-made robot images (big-endian
// words from kOrg, the image's load address), plus programs shared by tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "khep/srec.hpp"

namespace khep::pil::testing {

inline constexpr uint32_t kOrg = 0x108000;

struct Asm {
  std::vector<uint8_t> b;
  uint32_t here() const { return kOrg + static_cast<uint32_t>(b.size()); }
  void w(uint16_t v) {
    b.push_back(static_cast<uint8_t>(v >> 8));
    b.push_back(static_cast<uint8_t>(v));
  }
  void l(uint32_t v) {
    w(static_cast<uint16_t>(v >> 16));
    w(static_cast<uint16_t>(v));
  }
  void trap(int n, uint16_t code) {
    w(static_cast<uint16_t>(0x4E40 | n));
    w(code);
  }
  void pea(uint32_t v) {  // pea v.l: push a 32-bit constant
    w(0x4879);
    l(v);
  }
  void pop(int n) {  // lea 4n(sp),sp
    w(0x4FEF);
    w(static_cast<uint16_t>(4 * n));
  }
  void bra_s(uint32_t target) {  // bra.s target
    w(static_cast<uint16_t>(0x6000 | ((target - (here() + 2)) & 0xFF)));
  }
  void bcc_s(uint16_t op, uint32_t target) {  // bne.s / bmi.s ... target
    w(static_cast<uint16_t>(op | ((target - (here() + 2)) & 0xFF)));
  }
  // tim_suspend_task(ms)
  void suspend(uint32_t ms) {
    pea(ms);
    trap(0, 0x13);
    pop(1);
  }
  khep::srec::Image image() const {
    khep::srec::Image img;
    img.Add(kOrg, b);
    img.entry = kOrg;
    return img;
  }
};

// Serial echo: every byte received goes back out plus one ('H' -> 'I');
// suspends 1 ms whenever nothing is waiting.
inline Asm EchoPlusOne() {
  Asm a;
  a.w(0x43F9);  // lea 0x120000,a1
  a.l(0x120000);
  const uint32_t loop = a.here();
  a.trap(0, 0x75);  // ser_receive_byte
  a.w(0x4A80);      // tst.l d0
  const size_t bmi_at = a.b.size();
  a.w(0x6B00);      // bmi.s idle (patched below)
  a.w(0x5280);      // addq.l #1,d0
  a.w(0x1280);      // move.b d0,(a1)
  a.pea(1);         // len
  a.w(0x2F09);      // move.l a1,-(sp): buf, the first argument
  a.trap(0, 0x71);  // ser_reserve_channel
  a.trap(0, 0x74);  // ser_send_buffer(buf, 1)
  a.trap(0, 0x72);  // ser_release_channel
  a.pop(2);
  a.bra_s(loop);
  const uint32_t idle = a.here();
  a.b[bmi_at + 1] = static_cast<uint8_t>(idle - (kOrg + bmi_at + 2));
  a.suspend(1);
  a.bra_s(loop);
  return a;
}

}  // namespace khep::pil::testing
