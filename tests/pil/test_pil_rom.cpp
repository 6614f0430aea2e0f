// The ROM in front of the simulator's real stock-protocol emulator, driven
// the way the runner would (tools/sim/pil/README.md): letter commands
// answered, word commands, a download into RAM and one through the flash
// route, each starting a hand-made echo program on the emulated CPU, and a
// corrupted download reported by the loader. The bytes sent after the end
// record reach the started program.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>

#include "khep/pil/pil_board.hpp"
#include "khep/pil/rom.hpp"
#include "khep/sim/robot.hpp"
#include "khep/sim/stock.hpp"
#include "khep/srec.hpp"
#include "pil_asm.hpp"
#include "pil_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

using khep::pil::RomEvent;

// The S-record text of a hand-made image, one record per line (NRS style).
std::string Records(const khep::srec::Image& img) {
  std::string s;
  for (const std::string& r : khep::srec::WriteImage(img)) s += r + "\n";
  return s;
}

struct StockSim {
  StockSim()
      : world(khep::pil::testing::TestWorld(true)),
        robot(world, world.seed),
        stock(&robot, khep::sim::StockConfig{}),
        rom(khep::pil::LoaderConfig{}, [this](uint8_t b) {
          stock.Feed(b);
          std::string s;
          uint8_t x[64];
          size_t k;
          while ((k = stock.PopTx(x, sizeof(x))) > 0) s.append(reinterpret_cast<char*>(x), k);
          return s;
        }) {
    robot.RefreshSensors();
    stock.Boot();
  }

  void Send(const std::string& s) { host_in.insert(host_in.end(), s.begin(), s.end()); }

  void Step() {
    if (t % 20 == 0) robot.RefreshSensors();
    for (size_t n = 11; n > 0 && !host_in.empty(); --n) {  // about 115200 baud
      const uint8_t b = host_in.front();
      host_in.pop_front();
      if (pil) {
        pil->PushRx(&b, 1);
        continue;
      }
      const RomEvent e = rom.Feed(b);
      if (e == RomEvent::kStart) {
        pil = std::make_unique<khep::pil::PilBoard>();
        std::string err;
        if (!pil->Load(rom.TakeProgram(), t, &err)) {
          std::printf("  load: %s\n", err.c_str());
          fail();
        }
        starts++;
      } else if (e == RomEvent::kRestart) {
        stock.Boot();
      }
    }
    if (pil) {
      khep::pil::PilInputs in;
      in.left_pulses = robot.left_pulses();
      in.right_pulses = robot.right_pulses();
      assert_true(pil->RunUntil(t));
      robot.SetWheelCommand(pil->cmd_left(), pil->cmd_right());
    } else {
      stock.Tick(t);
    }
    uint8_t buf[64];
    size_t n = rom.PopTx(buf, sizeof(buf));
    if (n == 0) n = stock.PopTx(buf, sizeof(buf));
    if (n == 0 && pil) n = pil->PopTx(buf, sizeof(buf));
    out.append(reinterpret_cast<char*>(buf), n);
    robot.Step(0.001);
    ++t;
  }
  void RunFor(uint32_t ms) {
    for (uint32_t k = 0; k < ms; ++k) Step();
  }
  // Output since the last call.
  std::string Take() {
    std::string s = out.substr(taken);
    taken = out.size();
    return s;
  }

  khep::sim::World world;
  khep::sim::SimRobot robot;
  khep::sim::StockProtocol stock;
  khep::pil::Rom rom;
  std::unique_ptr<khep::pil::PilBoard> pil;
  std::deque<uint8_t> host_in;
  std::string out;
  size_t taken = 0;
  uint32_t t = 0;
  int starts = 0;
};

void test_letter_and_word_commands(void** state) {
  (void)state;
  StockSim s;
  s.RunFor(50);
  const std::string banner = s.Take();
  assert_true(banner.find("Serial Communication Protocol\r\n") != std::string::npos);
  s.Send("B\nD,5,5\r\n");
  s.RunFor(50);
  const std::string r = s.Take();
  std::printf("  B, D,5,5 -> %s", r.c_str());
  assert_true(r.rfind("b,", 0) == 0);
  assert_true(r.find("\r\nd\r\n") != std::string::npos);
  s.Send("list\n");
  s.RunFor(50);
  assert_true(s.Take().find("run sloader\r\n") != std::string::npos);
  s.Send("restart\n");
  s.RunFor(50);
  assert_true(s.Take().find("Serial Communication Protocol\r\n") != std::string::npos);
}

void test_download_to_ram_starts_the_program(void** state) {
  (void)state;
  StockSim s;
  s.RunFor(20);
  (void)s.Take();
  const khep::srec::Image img = khep::pil::testing::EchoPlusOne().image();
  s.Send("run sloader\n" + Records(img) + "HAL");
  s.RunFor(200);
  const std::string r = s.Take();
  std::printf("  run sloader + %zu bytes of records + \"HAL\" -> %s\n", Records(img).size(),
              r.c_str());
  assert_int_equal(s.starts, 1);
  // The S7 line's LF reached the program too: echoed as LF + 1 = VT.
  assert_string_equal(r.c_str(),
                      "S format Motorola loader mode\r\nS: download terminated\r\n\x0bIBM");
}

void test_corrupted_download_is_reported(void** state) {
  (void)state;
  StockSim s;
  s.RunFor(20);
  (void)s.Take();
  std::string rec = Records(khep::pil::testing::EchoPlusOne().image());
  const size_t second = rec.find('\n') + 1;
  rec[second + 10] = rec[second + 10] == 'F' ? 'E' : 'F';  // a data digit
  s.Send("run sloader\n" + rec + "B\n");
  s.RunFor(300);
  const std::string r = s.Take();
  assert_int_equal(s.starts, 0);
  assert_true(r.find("S: wrong checksum\r\n") != std::string::npos);
  assert_true(r.find("S: download terminated") == std::string::npos);
  // Back in protocol mode: the B after the records is answered.
  assert_true(r.find("b,") != std::string::npos);
}

void test_flash_route(void** state) {
  (void)state;
  StockSim s;
  s.RunFor(20);
  (void)s.Take();
  const khep::srec::Image img = khep::pil::testing::EchoPlusOne().image();
  // NRS --flash: sfill, the records, flash E, flash W, run user-flash.
  s.Send("sfill\n" + Records(img) + "flash E\nflash W\nrun user-flash\nHAL");
  s.RunFor(300);
  const std::string r = s.Take();
  std::printf("  sfill route -> %s\n", r.c_str());
  assert_int_equal(s.starts, 1);
  assert_true(r.find("S: download terminated\r\n") != std::string::npos);
  assert_true(r.size() >= 3 && r.substr(r.size() - 3) == "IBM");
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_letter_and_word_commands),
      cmocka_unit_test(test_download_to_ram_starts_the_program),
      cmocka_unit_test(test_corrupted_download_is_reported),
      cmocka_unit_test(test_flash_route),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
