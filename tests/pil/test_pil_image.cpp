// The real robot image (khep-firmware.s37, built for the m68k preset by this
// folder's CMake) on the emulated CPU and kernel, against the simulated
// robot: boot HELLO + INFO, REQUEST(HELLO), TELEMETRY at 50 Hz of sim time
// byte for byte as the firmware core in the simulator sends it, SET_SPEED
// moving the robot, the SELF_TEST lines, a download through the emulated
// ROM loader, and the figures (instructions per 10 ms tick, image size,
// download time).
//
// Argument: the path of khep-firmware.s37.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fw/fw.h"
#include "hal_sim.h"
#include "khep/pil/bios.hpp"
#include "khep/pil/pil_board.hpp"
#include "khep/pil/rom.hpp"
#include "khep/proto.h"
#include "khep/sim/robot.hpp"
#include "khep/sim/world.hpp"
#include "khep/srec.hpp"
#include "pil_world.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

using khep::pil::PilBoard;
using khep::pil::testing::TestWorld;
using khep::sim::Pose2;
using khep::sim::SimRobot;
using khep::sim::World;

const char* g_image_path = nullptr;

// ---- the robot's code: the image (PIL) or the core with hal/sim ----

class Board {
 public:
  virtual ~Board() = default;
  virtual void Push(uint8_t b) = 0;
  virtual bool Run(uint32_t t_ms, const SimRobot& r) = 0;
  virtual int16_t left() const = 0;
  virtual int16_t right() const = 0;
  virtual size_t Pop(uint8_t* buf, size_t cap) = 0;
};

khep::pil::PilInputs InputsFrom(const SimRobot& r) {
  khep::pil::PilInputs in;
  in.left_pulses = r.left_pulses();
  in.right_pulses = r.right_pulses();
  in.left_speed = r.left_speed_units();
  in.right_speed = r.right_speed_units();
  std::copy(r.ir().begin(), r.ir().end(), in.ir.begin());
  std::copy(r.ambient().begin(), r.ambient().end(), in.ambient.begin());
  return in;
}

class PilImpl : public Board {
 public:
  explicit PilImpl(khep::pil::PilConfig c = {}) : pil(c) {}
  void Push(uint8_t b) override { (void)pil.PushRx(&b, 1); }
  bool Run(uint32_t t_ms, const SimRobot& r) override {
    pil.SetInputs(InputsFrom(r));
    return pil.RunUntil(t_ms);
  }
  int16_t left() const override { return pil.cmd_left(); }
  int16_t right() const override { return pil.cmd_right(); }
  size_t Pop(uint8_t* buf, size_t cap) override { return pil.PopTx(buf, cap); }
  PilBoard pil;
};

// The firmware core with hal/sim, exactly as tools/sim/src/runner.cpp runs it.
hal_sim_board g_board;
struct fw g_fw;

class CoreImpl : public Board {
 public:
  CoreImpl() {
    hal_sim_attach(&g_board);
    fw_init(&g_fw);
  }
  void Push(uint8_t b) override { (void)hal_sim_rx_push(&g_board, &b, 1); }
  bool Run(uint32_t t_ms, const SimRobot& r) override {
    g_board.now_ms = t_ms;
    g_board.left_pulses = r.left_pulses();
    g_board.right_pulses = r.right_pulses();
    std::copy(r.ir().begin(), r.ir().end(), g_board.ir);
    std::copy(r.ambient().begin(), r.ambient().end(), g_board.ambient);
    fw_step(&g_fw);
    return true;
  }
  int16_t left() const override { return g_board.cmd_left; }
  int16_t right() const override { return g_board.cmd_right; }
  size_t Pop(uint8_t* buf, size_t cap) override { return hal_sim_tx_pop(&g_board, buf, cap); }
};

// UART pacing of one direction, as the runner does it (8N2: 11 bits a byte).
class LineRate {
 public:
  explicit LineRate(int baud) : baud_(static_cast<uint64_t>(baud)) {}
  size_t BytesThisMs() {
    acc_ += baud_;
    const uint64_t n = acc_ / 11000;
    acc_ -= n * 11000;
    return static_cast<size_t>(n);
  }

 private:
  uint64_t baud_;
  uint64_t acc_ = 0;
};

struct RxFrame {
  uint32_t t_ms;  // sim time its last byte left the robot
  khep_frame f;
};

// A minimal runner: SimRobot + a board + the host side of the link.
struct Harness {
  explicit Harness(std::unique_ptr<Board> b, bool quiet = false)
      : world(TestWorld(quiet)), robot(world, world.seed), board(std::move(b)) {
    robot.RefreshSensors();
    khep_parser_init(&parser);
  }

  void Send(uint8_t id, const uint8_t* payload, uint8_t len) {
    uint8_t buf[KHEP_MAX_FRAME];
    const int n = khep_frame_encode(buf, sizeof(buf), id, seq++, payload, len);
    assert_true(n > 0);
    host_in.insert(host_in.end(), buf, buf + n);
  }
  void Request(uint8_t what) {
    khep_request m{what};
    uint8_t p[KHEP_REQUEST_LEN];
    Send(KHEP_MSG_REQUEST, p, static_cast<uint8_t>(khep_request_pack(&m, p)));
  }
  void SetSpeed(int16_t l, int16_t r) {
    khep_set_speed m{l, r};
    uint8_t p[KHEP_SET_SPEED_LEN];
    Send(KHEP_MSG_SET_SPEED, p, static_cast<uint8_t>(khep_set_speed_pack(&m, p)));
  }
  void SelfTest(uint8_t flags) {
    khep_self_test m{flags};
    uint8_t p[KHEP_SELF_TEST_LEN];
    Send(KHEP_MSG_SELF_TEST, p, static_cast<uint8_t>(khep_self_test_pack(&m, p)));
  }

  // One ms of sim time, in the runner's order.
  bool Step() {
    if (t % static_cast<uint32_t>(world.ir.refresh_ms) == 0) robot.RefreshSensors();
    for (size_t n = rx.BytesThisMs(); n > 0 && !host_in.empty(); --n) {
      board->Push(host_in.front());
      host_in.pop_front();
    }
    const bool ok = board->Run(t, robot);
    robot.SetWheelCommand(board->left(), board->right());
    uint8_t buf[64];
    const size_t n = board->Pop(buf, std::min(tx.BytesThisMs(), sizeof(buf)));
    for (size_t i = 0; i < n; ++i) {
      khep_frame f;
      enum khep_parse r = khep_parse_byte(&parser, buf[i], &f);
      while (r != KHEP_PARSE_MORE) {
        if (r == KHEP_PARSE_FRAME) frames.push_back({t, f});
        r = khep_parse_resume(&parser, &f);
      }
    }
    robot.Step(0.001);
    ++t;
    return ok;
  }
  // Run ms steps; each_ms (if any) runs before every step.
  bool RunFor(uint32_t ms, const std::function<void()>& each_ms = {}) {
    for (uint32_t k = 0; k < ms; ++k) {
      if (each_ms) each_ms();
      if (!Step()) return false;
    }
    return true;
  }
  std::vector<RxFrame> Take(uint8_t id) const {
    std::vector<RxFrame> v;
    for (const RxFrame& f : frames)
      if (f.f.id == id) v.push_back(f);
    return v;
  }

  World world;
  SimRobot robot;
  std::unique_ptr<Board> board;
  LineRate rx{115200}, tx{115200};
  std::deque<uint8_t> host_in;
  khep_parser parser;
  std::vector<RxFrame> frames;
  uint32_t t = 0;
  uint8_t seq = 0;
};

std::unique_ptr<PilImpl> LoadedPil(khep::pil::PilConfig c = {}) {
  auto p = std::make_unique<PilImpl>(c);
  std::string err;
  if (!p->pil.LoadFile(g_image_path, 0, &err)) {
    std::printf("load %s: %s\n", g_image_path, err.c_str());
    fail();
  }
  return p;
}

bool RunPil(Harness* h, uint32_t ms, const std::function<void()>& each_ms = {}) {
  const bool ok = h->RunFor(ms, each_ms);
  if (!ok) {
    const auto* p = static_cast<PilImpl*>(h->board.get());
    std::printf("  emulation stopped at %u ms: %s\n", h->t, p->pil.fault().c_str());
  }
  return ok;
}

khep_hello Hello(const khep_frame& f) {
  khep_hello m{};
  assert_int_equal(khep_hello_unpack(&m, f.payload, f.len), 0);
  return m;
}

khep_telemetry Telemetry(const khep_frame& f) {
  khep_telemetry m{};
  assert_int_equal(khep_telemetry_unpack(&m, f.payload, f.len), 0);
  return m;
}

// ---- tests ----

void test_boot_hello_and_request_hello(void** state) {
  (void)state;
  Harness h(LoadedPil());
  assert_true(RunPil(&h, 100));
  assert_true(h.frames.size() >= 2);
  assert_int_equal(h.frames[0].f.id, KHEP_MSG_HELLO);
  assert_int_equal(h.frames[1].f.id, KHEP_MSG_INFO);
  khep_hello boot = Hello(h.frames[0].f);
  assert_int_equal(boot.board, KHEP_BOARD_KHEPERA2);
  assert_int_equal(boot.boot_reason, KHEP_BOOT_POWER_ON);
  assert_int_equal(boot.proto_version, KHEP_PROTO_VERSION);
  assert_int_equal(boot.schema_hash, KHEP_SCHEMA_HASH);
  std::printf("  boot HELLO at %u ms: proto %u fw 0x%04x board %u, then INFO\n", h.frames[0].t_ms,
              boot.proto_version, boot.fw_version, boot.board);

  const size_t before = h.frames.size();
  h.Request(KHEP_REQUEST_HELLO);
  assert_true(RunPil(&h, 50));
  std::vector<uint8_t> ids;
  for (size_t i = before; i < h.frames.size(); ++i)
    if (h.frames[i].f.id != KHEP_MSG_TELEMETRY && h.frames[i].f.id != KHEP_MSG_AMBIENT)
      ids.push_back(h.frames[i].f.id);
  assert_true(ids.size() >= 3);
  assert_int_equal(ids[0], KHEP_MSG_HELLO);
  assert_int_equal(ids[1], KHEP_MSG_INFO);
  assert_int_equal(ids[2], KHEP_MSG_ACK);
  for (size_t i = before; i < h.frames.size(); ++i) {
    if (h.frames[i].f.id == KHEP_MSG_HELLO) {
      assert_int_equal(Hello(h.frames[i].f).boot_reason, KHEP_BOOT_REQUEST);
      std::printf("  REQUEST(HELLO) answered at %u ms: HELLO, INFO, ACK\n", h.frames[i].t_ms);
      break;
    }
  }
}

void test_telemetry_50hz_of_sim_time(void** state) {
  (void)state;
  Harness h(LoadedPil());
  assert_true(RunPil(&h, 2000));
  const std::vector<RxFrame> tel = h.Take(KHEP_MSG_TELEMETRY);
  const std::vector<RxFrame> amb = h.Take(KHEP_MSG_AMBIENT);
  std::printf("  2 s of sim time: %zu TELEMETRY, %zu AMBIENT\n", tel.size(), amb.size());
  assert_true(tel.size() >= 99 && tel.size() <= 100);
  uint32_t prev = Telemetry(tel[0].f).t_ms;
  for (size_t i = 1; i < tel.size(); ++i) {
    const uint32_t t_ms = Telemetry(tel[i].f).t_ms;
    assert_int_equal(t_ms - prev, 20);  // firmware time
    prev = t_ms;
    // Firmware time is sim time: each frame leaves within a few ms of it.
    assert_true(tel[i].t_ms >= t_ms && tel[i].t_ms - t_ms < 10);
  }
  assert_true(amb.size() >= 19 && amb.size() <= 20);  // every 5th
}

// The same world, seed and host bytes on both boards: every TELEMETRY and
// AMBIENT payload must be identical, and HELLO differs only in its board.
void test_same_stream_as_core_in_sim(void** state) {
  (void)state;
  auto host = [](Harness* h) {
    return [h]() {
      if (h->t == 300) h->Request(KHEP_REQUEST_HELLO);
      if (h->t >= 500 && h->t < 2500 && h->t % 100 == 0) {
        h->SetSpeed(static_cast<int16_t>(h->t < 1500 ? 30 : -12),
                    static_cast<int16_t>(h->t < 1500 ? 30 : 12));
      }
    };
  };
  Harness core(std::make_unique<CoreImpl>());
  assert_true(core.RunFor(3000, host(&core)));
  Harness pil(LoadedPil());
  assert_true(RunPil(&pil, 3000, host(&pil)));

  size_t compared = 0;
  for (uint8_t id : {KHEP_MSG_TELEMETRY, KHEP_MSG_AMBIENT, KHEP_MSG_INFO, KHEP_MSG_ACK}) {
    const std::vector<RxFrame> a = core.Take(id), b = pil.Take(id);
    assert_int_equal(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      assert_int_equal(a[i].f.len, b[i].f.len);
      assert_memory_equal(a[i].f.payload, b[i].f.payload, a[i].f.len);
      compared++;
    }
  }
  const std::vector<RxFrame> ha = core.Take(KHEP_MSG_HELLO), hb = pil.Take(KHEP_MSG_HELLO);
  assert_int_equal(ha.size(), 2);
  assert_int_equal(hb.size(), 2);
  for (size_t i = 0; i < 2; ++i) {
    khep_hello x = Hello(ha[i].f), y = Hello(hb[i].f);
    assert_int_equal(x.board, KHEP_BOARD_SIM);
    assert_int_equal(y.board, KHEP_BOARD_KHEPERA2);
    x.board = y.board;
    assert_int_equal(x.proto_version, y.proto_version);
    assert_int_equal(x.fw_version, y.fw_version);
    assert_int_equal(x.schema_hash, y.schema_hash);
    assert_int_equal(x.boot_reason, y.boot_reason);
  }
  // And the two robots ended where each other did.
  assert_true(std::fabs(core.robot.pose().x_m - pil.robot.pose().x_m) < 1e-9);
  assert_true(std::fabs(core.robot.pose().theta_rad - pil.robot.pose().theta_rad) < 1e-9);
  const khep_telemetry last = Telemetry(pil.Take(KHEP_MSG_TELEMETRY).back().f);
  std::printf(
      "  %zu frames identical; last TELEMETRY t %u ms enc %d/%d pose (%d, %d) um hdg %u "
      "status 0x%x\n",
      compared, last.t_ms, last.left_pulses, last.right_pulses, last.x_um, last.y_um, last.heading,
      last.status);
}

void test_set_speed_moves_the_robot(void** state) {
  (void)state;
  Harness h(LoadedPil());
  assert_true(RunPil(&h, 200));
  const Pose2 p0 = h.robot.pose();
  // Straight ahead, refreshed every 100 ms (the watchdog is 500 ms).
  assert_true(RunPil(&h, 2000, [&h]() {
    if (h.t % 100 == 0) h.SetSpeed(20, 20);
  }));
  const Pose2 p1 = h.robot.pose();
  const double dx = p1.x_m - p0.x_m;
  std::printf("  SET_SPEED(20, 20) for 2 s: robot moved %.3f m in x, %.4f rad\n", dx,
              p1.theta_rad - p0.theta_rad);
  // 20 pulses/10 ms = 0.16 m/s nominal: about 0.3 m after the ramp.
  assert_true(dx > 0.25 && dx < 0.36);
  assert_true(std::fabs(p1.theta_rad - p0.theta_rad) < 0.2);  // slip noise
  const khep_telemetry t1 = Telemetry(h.Take(KHEP_MSG_TELEMETRY).back().f);
  assert_true(t1.left_pulses > 3000 && t1.right_pulses > 3000);
  assert_true(t1.status & KHEP_STATUS_MOVING);
  // Turning left (right wheel faster): heading grows (CCW).
  assert_true(RunPil(&h, 1000, [&h]() {
    if (h.t % 100 == 0) h.SetSpeed(-10, 10);
  }));
  const double dtheta = h.robot.pose().theta_rad - p1.theta_rad;
  std::printf("  SET_SPEED(-10, 10) for 1 s: heading %+.3f rad\n", dtheta);
  assert_true(dtheta > 1.0);
  // No more commands: the watchdog stops the wheels.
  assert_true(RunPil(&h, 800));
  assert_int_equal(h.board->left(), 0);
  assert_int_equal(h.board->right(), 0);
}

const char* StatusName(uint8_t s) {
  switch (s) {
    case KHEP_KTEST_OK:
      return "OK";
    case KHEP_KTEST_SKIPPED:
      return "SKIPPED";
    case KHEP_KTEST_FAILED:
      return "FAILED";
    case KHEP_KTEST_DONE:
      return "DONE";
    default:
      return "?";
  }
}

std::vector<khep_ktest> SelfTest(Harness* h, uint8_t flags, uint32_t ms) {
  const size_t before = h->frames.size();
  h->SelfTest(flags);
  assert_true(RunPil(h, ms));
  std::vector<khep_ktest> lines;
  bool acked = false;
  for (size_t i = before; i < h->frames.size(); ++i) {
    const khep_frame& f = h->frames[i].f;
    if (f.id == KHEP_MSG_KTEST) {
      khep_ktest m{};
      assert_int_equal(khep_ktest_unpack(&m, f.payload, f.len), 0);
      lines.push_back(m);
    }
    if (f.id == KHEP_MSG_ACK) acked = true;
  }
  assert_true(acked);
  std::printf("  SELF_TEST flags %u: %zu KTEST lines\n", flags, lines.size());
  for (const khep_ktest& m : lines) {
    const khep::pil::BiosCallInfo* c =
        m.trap == 0xFF ? nullptr : khep::pil::FindBiosCall(m.trap, m.fn_code);
    const char* name = m.status == KHEP_KTEST_DONE ? "(done)"
                       : c != nullptr              ? c->name
                       : m.trap == 0xFF            ? "(IR block word)"
                                                   : "(not in the table)";
    std::printf("    KTEST trap %3u fn 0x%04x %-24s %-8s result %d (0x%x)%s%s\n", m.trap, m.fn_code,
                name, StatusName(m.status), m.result, static_cast<unsigned>(m.result),
                c != nullptr ? " " : "",
                c != nullptr ? khep::pil::BiosConfidenceName(c->confidence) : "");
  }
  assert_true(!lines.empty());
  assert_int_equal(lines.back().status, KHEP_KTEST_DONE);
  assert_int_equal(lines.back().result, static_cast<int32_t>(lines.size() - 1));
  return lines;
}

const khep_ktest* Line(const std::vector<khep_ktest>& v, const char* name, int nth = 0) {
  const khep::pil::BiosCallInfo* c = khep::pil::FindBiosCall(name);
  assert_non_null(c);
  for (const khep_ktest& m : v)
    if (m.trap == c->trap && m.fn_code == c->code && m.status != KHEP_KTEST_DONE && nth-- == 0)
      return &m;
  std::printf("  no KTEST line for %s\n", name);
  fail();
  return nullptr;
}

void test_self_test_on_the_image(void** state) {
  (void)state;
  Harness h(LoadedPil(), true);
  assert_true(RunPil(&h, 100));
  // Roll forward a little so the encoder lines have something to show.
  assert_true(RunPil(&h, 500, [&h]() {
    if (h.t % 100 == 0) h.SetSpeed(10, 10);
  }));
  const std::vector<khep_ktest> plain = SelfTest(&h, 0, 100);
  for (const khep_ktest& m : plain) {
    if (m.status == KHEP_KTEST_DONE) continue;
    if (m.trap != 0xFF) assert_non_null(khep::pil::FindBiosCall(m.trap, m.fn_code));
    assert_true(m.status == KHEP_KTEST_OK || m.status == KHEP_KTEST_SKIPPED);
  }
  assert_int_equal(Line(plain, "sens_get_pointer")->result,
                   static_cast<int32_t>(khep::pil::kIrBlockAddr));
  assert_int_equal(Line(plain, "com_reset")->trap, 6);
  assert_int_equal(Line(plain, "ser_send_buffer")->result, 0);
  assert_int_equal(Line(plain, "tim_get_ticcount")->status, KHEP_KTEST_SKIPPED);
  const int32_t left = Line(plain, "mot_get_position", 0)->result;
  const int32_t right = Line(plain, "mot_get_position", 1)->result;
  assert_true(left > 200 && right > 200);  // it rolled forward

  // Flag bit 0: the twitch drives the FIRST argument of mot_new_speed_2m;
  // the emulated kernel takes it as the right wheel (the board's choice).
  h.SetSpeed(0, 0);
  assert_true(RunPil(&h, 300));
  const std::vector<khep_ktest> motors = SelfTest(&h, KHEP_SELF_TEST_MOTORS, 400);
  const int32_t v_left = Line(motors, "mot_get_speed", 0)->result;
  const int32_t v_right = Line(motors, "mot_get_speed", 1)->result;
  assert_int_equal(v_left, 0);
  assert_int_equal(v_right, 3);  // KHEP_K2_TWITCH_SPEED

  // Flag bit 1: the GUESSED tim_get_ticcount, 100 ms apart.
  const std::vector<khep_ktest> guessed = SelfTest(&h, KHEP_SELF_TEST_GUESSED, 300);
  assert_int_equal(
      Line(guessed, "tim_get_ticcount", 1)->result - Line(guessed, "tim_get_ticcount", 0)->result,
      100);

  // Flag bit 2: the IR block words are the simulator's readings.
  const std::vector<khep_ktest> dump = SelfTest(&h, KHEP_SELF_TEST_IR_DUMP, 100);
  int words = 0;
  for (const khep_ktest& m : dump) {
    if (m.trap != 0xFF || m.status == KHEP_KTEST_DONE) continue;
    const unsigned k = m.fn_code - 0x4300u;
    if (k < 8) assert_int_equal(m.result, h.robot.ir()[k]);
    if (k >= 8 && k < 16) assert_int_equal(m.result, h.robot.ambient()[k - 8]);
    words++;
  }
  assert_int_equal(words, 16);
}

// The image downloaded through the emulated ROM: "run sloader", the file,
// then bytes the loader leaves for the program (the firmware's boot drain
// discards them, sheet 8.2), then the program answers REQUEST(HELLO).
void test_download_through_the_rom_loader(void** state) {
  (void)state;
  std::ifstream f(g_image_path, std::ios::binary);
  assert_true(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string file = ss.str();
  std::string stock_lines;
  khep::pil::Rom rom(khep::pil::LoaderConfig{}, [&](uint8_t b) {
    stock_lines.push_back(static_cast<char>(b));
    return std::string();
  });
  const std::string junk = "S3 leftover junk\n";
  const std::string stream = "run sloader\n" + file + junk;
  size_t i = 0;
  bool started = false;
  for (; i < stream.size() && !started; ++i)
    started = rom.Feed(static_cast<uint8_t>(stream[i])) == khep::pil::RomEvent::kStart;
  assert_true(started);
  std::string out(rom.TxPending(), '\0');
  rom.PopTx(reinterpret_cast<uint8_t*>(out.data()), out.size());
  assert_string_equal(out.c_str(), "S format Motorola loader mode\r\nS: download terminated\r\n");
  const khep::srec::Image img = rom.TakeProgram();
  std::printf("  loader: %zu records, %zu bytes, entry 0x%06x; %zu bytes left for the program\n",
              rom.loader().records(), rom.loader().data_bytes(), *img.entry, stream.size() - i);

  auto board = std::make_unique<PilImpl>();
  std::string err;
  assert_true(board->pil.Load(img, 0, &err));
  // Left over: the S7 line's end, then the junk.
  const std::string tail = stream.substr(i);
  assert_true(tail.size() >= junk.size() + 1 && tail.size() <= junk.size() + 2);
  assert_true(tail.substr(tail.size() - junk.size()) == junk);
  assert_true(tail[0] == '\r' || tail[0] == '\n');
  PilImpl* p = board.get();
  Harness h(std::move(board));
  for (char c : tail) h.host_in.push_back(static_cast<uint8_t>(c));
  assert_true(RunPil(&h, 100));
  assert_int_equal(p->pil.bios()->RxPending(), 0);  // drained at boot
  h.Request(KHEP_REQUEST_HELLO);
  assert_true(RunPil(&h, 50));
  int hellos = 0;
  for (const RxFrame& fr : h.frames) hellos += fr.f.id == KHEP_MSG_HELLO;
  assert_int_equal(hellos, 2);
}

// Figures: instructions per 10 ms firmware tick at 50 Hz telemetry, with a
// host answering every TELEMETRY with SET_SPEED (what khepd does).
void test_figures(void** state) {
  (void)state;
  Harness h(LoadedPil());
  auto* p = static_cast<PilImpl*>(h.board.get());
  assert_true(RunPil(&h, 1000));
  const uint64_t boot = p->pil.instructions();
  p->pil.ResetTickStats();
  assert_true(RunPil(&h, 10000, [&h]() {
    if (h.t % 20 == 5) h.SetSpeed(static_cast<int16_t>((h.t / 1000) % 2 ? 15 : 25), 20);
  }));
  const khep::pil::TickStats& s = p->pil.tick_stats();
  std::vector<RxFrame> tel = h.Take(KHEP_MSG_TELEMETRY);
  tel.erase(std::remove_if(tel.begin(), tel.end(), [](const RxFrame& f) { return f.t_ms < 1000; }),
            tel.end());
  std::printf("  image: %s\n", g_image_path);
  const khep::srec::FileReport rep = khep::srec::ValidateFile(g_image_path);
  assert_true(rep.ok());
  std::printf(
      "  image: %zu bytes loaded in %zu data records; download %zu characters: "
      "%.1f s at 38400, %.1f s at 57600, %.1f s at 115200 (8N2)\n",
      rep.image.size_bytes(), rep.data_records, rep.download_bytes,
      khep::srec::DownloadSeconds(rep.download_bytes, 38400),
      khep::srec::DownloadSeconds(rep.download_bytes, 57600),
      khep::srec::DownloadSeconds(rep.download_bytes, 115200));
  std::printf("  first second (boot, HELLO, INFO, idle streaming): %llu instructions\n",
              static_cast<unsigned long long>(boot));
  std::printf("  %zu TELEMETRY in 10 s of sim time (50 Hz), SET_SPEED every 20 ms\n", tel.size());
  std::printf(
      "  instructions per 10 ms tick (%llu windows): mean %.0f, median %llu, p99 %llu, "
      "min %llu, max %llu\n",
      static_cast<unsigned long long>(s.windows), s.mean(),
      static_cast<unsigned long long>(p->pil.TickPercentile(50)),
      static_cast<unsigned long long>(p->pil.TickPercentile(99)),
      static_cast<unsigned long long>(s.min), static_cast<unsigned long long>(s.max));
  // A 25 MHz CPU32 (clock UNCERTAIN, sheet 6) has 250000 clocks per 10 ms;
  // CPU32 instructions average roughly 4-6 clocks with 16-bit RAM (assumed).
  for (int cpi : {4, 6}) {
    std::printf("  at %d clocks/instruction on 25 MHz: mean load %.1f %%, worst tick %.1f %%\n",
                cpi, 100.0 * s.mean() * cpi / 250000.0,
                100.0 * static_cast<double>(s.max) * cpi / 250000.0);
  }
  std::printf("  BIOS calls: %llu in total;",
              static_cast<unsigned long long>(p->pil.bios()->total_calls()));
  const auto& counts = p->pil.bios()->call_counts();
  for (size_t i = 0; i < counts.size(); ++i)
    if (counts[i] > 0)
      std::printf(" %s %llu", khep::pil::BiosCalls()[i].name,
                  static_cast<unsigned long long>(counts[i]));
  std::printf("\n");
  assert_true(tel.size() >= 499 && tel.size() <= 501);
  assert_int_equal(s.windows, 999);  // [1000, 1010) .. [10980, 10990)
  // The firmware must fit the robot: worst tick under half the CPU even at
  // 6 clocks per instruction.
  assert_true(static_cast<double>(s.max) * 6 < 0.5 * 250000.0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s khep-firmware.s37\n", argv[0]);
    return 2;
  }
  g_image_path = argv[1];
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_boot_hello_and_request_hello),
      cmocka_unit_test(test_telemetry_50hz_of_sim_time),
      cmocka_unit_test(test_same_stream_as_core_in_sim),
      cmocka_unit_test(test_set_speed_moves_the_robot),
      cmocka_unit_test(test_self_test_on_the_image),
      cmocka_unit_test(test_download_through_the_rom_loader),
      cmocka_unit_test(test_figures),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
