// SerialLink against a misbehaving robot on a real pseudo-terminal, played
// by the test itself on the master side (one thread: the test writes, then
// polls the link): a frame that fails its CRC never becomes an event or a
// record, whatever bit is flipped; 200 ms of silence sends the wheels'
// stop, once per silence; a flood of random bytes leaves the log and the
// link's memory bounded, in either protocol.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "khep/io/pty.hpp"
#include "khep/io/serial_port.hpp"
#include "khep/link/record.hpp"
#include "khep/link/serial_link.hpp"
#include "khep/proto.h"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::LinkEvent;
using khep::link::Protocol;
using khep::link::Received;
using khep::link::Record;
using khep::link::RecordKind;
using khep::link::SerialLink;
using khep::link::SerialLinkOptions;

struct Tap : khep::link::RecordTap {
  std::vector<Record> records;
  uint64_t bytes = 0;  // as the klog would store them: data plus 20 bytes
  void OnRecord(const Record& r) override {
    bytes += r.data.size() + 20u;
    if (records.size() < 100000) records.push_back(r);
  }
};

// The robot's side of the pty: frames out, the host's frames in.
class Robot {
 public:
  Robot() {
    assert_true(pty_.Open(115200).ok());
    khep_parser_init(&parser_);
  }
  const std::string& path() const { return pty_.slave_path(); }
  khep::io::PtyMaster& pty() { return pty_; }

  std::vector<uint8_t> Frame(uint8_t id, const uint8_t* payload, size_t len) {
    uint8_t out[KHEP_MAX_FRAME];
    int n = khep_frame_encode(out, sizeof(out), id, seq_++, payload, static_cast<uint8_t>(len));
    assert_true(n > 0);
    return std::vector<uint8_t>(out, out + n);
  }
  std::vector<uint8_t> Telemetry(uint32_t t_ms) {
    struct khep_telemetry t;
    std::memset(&t, 0, sizeof(t));
    t.t_ms = t_ms;
    t.left_pulses = static_cast<int32_t>(t_ms / 10);
    t.right_pulses = static_cast<int32_t>(t_ms / 10);
    uint8_t p[KHEP_MAX_PAYLOAD];
    return Frame(KHEP_MSG_TELEMETRY, p, khep_telemetry_pack(&t, p));
  }
  void Write(const std::vector<uint8_t>& b) { assert_true(pty_.Write(b.data(), b.size())); }
  void Hello() {
    struct khep_hello h = {KHEP_PROTO_VERSION, 0x0203, KHEP_SCHEMA_HASH, KHEP_BOARD_FAKE,
                           KHEP_BOOT_REQUEST};
    uint8_t p[KHEP_MAX_PAYLOAD];
    Write(Frame(KHEP_MSG_HELLO, p, khep_hello_pack(&h, p)));
    struct khep_info i = {53000, 80000, 500, 127, 8, 20, KHEP_STREAM_TELEMETRY, 5, 10, 8};
    Write(Frame(KHEP_MSG_INFO, p, khep_info_pack(&i, p)));
  }
  // Reads what the host sent; ACKs its commands unless silent; returns
  // the frames.
  std::vector<khep_frame> Drain(bool silent = false) {
    std::vector<khep_frame> got;
    uint8_t buf[1024];
    for (size_t n; (n = pty_.Read(buf, sizeof(buf))) > 0;) {
      khep_parse_buffer(
          &parser_, buf, n,
          [](const khep_frame* f, void* v) {
            static_cast<std::vector<khep_frame>*>(v)->push_back(*f);
          },
          &got);
    }
    for (const khep_frame& f : got) {
      if (!silent && f.id != KHEP_MSG_PING && f.id != KHEP_MSG_REQUEST) {
        struct khep_ack a = {f.id, f.seq};
        uint8_t p[KHEP_MAX_PAYLOAD];
        Write(Frame(KHEP_MSG_ACK, p, khep_ack_pack(&a, p)));
      }
    }
    return got;
  }

 private:
  khep::io::PtyMaster pty_;
  khep_parser parser_;
  uint8_t seq_ = 0;
};

SerialLinkOptions Opts(const std::string& port, Protocol p) {
  SerialLinkOptions o;
  o.port = port;
  o.protocol = p;
  return o;
}

// Polls the link for ms of host time, the robot answering; events and
// the host's frames are appended.
void Run(SerialLink& link, Robot& robot, int ms, std::vector<LinkEvent>* ev,
         std::vector<khep_frame>* host = nullptr, bool silent = false) {
  const uint64_t end = khep::io::MonotonicUs() + static_cast<uint64_t>(ms) * 1000u;
  while (khep::io::MonotonicUs() < end) {
    if (std::optional<LinkEvent> e = link.Poll(2)) ev->push_back(*e);
    std::vector<khep_frame> got = robot.Drain(silent);
    if (host) host->insert(host->end(), got.begin(), got.end());
  }
}

void Handshake(SerialLink& link, Robot& robot, std::vector<LinkEvent>* ev) {
  assert_true(link.Open().ok());
  const uint64_t end = khep::io::MonotonicUs() + 3000000u;
  while (!link.session_up() && khep::io::MonotonicUs() < end) {
    if (std::optional<LinkEvent> e = link.Poll(5)) ev->push_back(*e);
    for (const khep_frame& f : robot.Drain()) {
      if (f.id == KHEP_MSG_REQUEST) robot.Hello();
    }
  }
  assert_true(link.session_up());
}

void test_corrupt_frames_are_never_acted_on(void** state) {
  (void)state;
  Robot robot;
  Tap tap;
  SerialLink link(Opts(robot.path(), Protocol::kBinary), &tap, khep::io::MonotonicUs());
  std::vector<LinkEvent> ev;
  Handshake(link, robot, &ev);
  const size_t records_before = tap.records.size();
  const uint64_t crc_before = link.stats().rx_bad_crc;
  // Every single-bit flip of the frame after its marker, each frame then
  // followed by a good one: only the good ones may come out.
  const std::vector<uint8_t> good = robot.Telemetry(1000);
  int flips = 0;
  uint32_t t_ms = 1000;
  for (size_t i = 1; i < good.size(); i++) {
    for (int bit = 0; bit < 8; bit++) {
      std::vector<uint8_t> bad = robot.Telemetry(t_ms);
      bad[i] = static_cast<uint8_t>(bad[i] ^ (1u << bit));
      robot.Write(bad);
      robot.Write(robot.Telemetry(t_ms + 1));
      t_ms += 2;
      flips++;
    }
    ev.clear();
    Run(link, robot, 3, &ev);
  }
  Run(link, robot, 50, &ev);
  int good_rx = 0;
  for (size_t i = records_before; i < tap.records.size(); i++) {
    const Record& r = tap.records[i];
    if (r.kind != RecordKind::kRxFrame) continue;
    std::optional<khep_frame> f = khep::link::FrameOf(r);
    assert_true(f.has_value());
    if (f->id != KHEP_MSG_TELEMETRY) continue;
    struct khep_telemetry t;
    assert_int_equal(khep_telemetry_unpack(&t, f->payload, f->len), 0);
    // The good frames carry odd times; a corrupt one would carry an even
    // time or a time no frame was sent with.
    assert_true(t.t_ms % 2 == 1);
    good_rx++;
  }
  assert_int_equal(good_rx, flips);
  const khep::link::LinkStats& s = link.stats();
  // A flipped length or id is rejected before its CRC is checked.
  assert_true(s.rx_bad_crc + s.rx_bad_len + s.rx_unknown_id - crc_before >=
              static_cast<uint64_t>(flips));
  assert_true(s.rx_bad_crc - crc_before > static_cast<uint64_t>(flips) / 2);
  assert_true(s.garbage_bytes() > 0);
}

void test_silence_stops_the_wheels_once(void** state) {
  (void)state;
  Robot robot;
  Tap tap;
  SerialLink link(Opts(robot.path(), Protocol::kBinary), &tap, khep::io::MonotonicUs());
  std::vector<LinkEvent> ev;
  Handshake(link, robot, &ev);
  std::vector<khep_frame> host;
  uint32_t t_ms = 0;
  for (int i = 0; i < 10; i++) {  // 200 ms of telemetry at 50 Hz
    robot.Write(robot.Telemetry(t_ms += 20));
    Run(link, robot, 20, &ev, &host);
  }
  assert_int_equal(link.stats().silences, 0);
  auto stops = [&]() {
    return std::count_if(host.begin(), host.end(),
                         [](const khep_frame& f) { return f.id == KHEP_MSG_STOP; });
  };
  assert_int_equal(stops(), 0);
  // Silent: PINGs still reach the robot (its own watchdog stays fed), so
  // the host must stop the wheels itself.
  const uint64_t silent_from = khep::io::MonotonicUs();
  uint64_t stop_at = 0;
  while (stop_at == 0 && khep::io::MonotonicUs() - silent_from < 600000u) {
    Run(link, robot, 2, &ev, &host, true);
    if (stops() > 0) stop_at = khep::io::MonotonicUs();
  }
  assert_true(stop_at != 0);
  const uint64_t after_ms = (stop_at - silent_from) / 1000u;
  assert_true(after_ms >= 170 && after_ms <= 400);
  const auto stop = std::find_if(host.begin(), host.end(),
                                 [](const khep_frame& f) { return f.id == KHEP_MSG_STOP; });
  assert_int_equal(stop->payload[0], KHEP_STOP_HOST);
  // Still silent: the stop is retried for want of an ACK, but it is one
  // stop for one silence.
  Run(link, robot, 300, &ev, &host, true);
  assert_int_equal(link.stats().silences, 1);
  assert_int_equal(link.stats().silence_stops, 1);
  assert_true(link.session_up());
  // Speaking again re-arms it; a second silence stops again.
  for (int i = 0; i < 5; i++) {
    robot.Write(robot.Telemetry(t_ms += 20));
    Run(link, robot, 20, &ev, &host);
  }
  const auto stops_before = stops();
  Run(link, robot, 350, &ev, &host, true);
  assert_true(stops() > stops_before);
  assert_int_equal(link.stats().silences, 2);
  assert_int_equal(link.stats().silence_stops, 2);
}

// Random bytes as fast as the pty takes them for flood_ms, the link polled
// in between: returns the bytes written.
uint64_t Flood(SerialLink& link, Robot& robot, int flood_ms, std::vector<LinkEvent>* ev) {
  uint64_t x = 0x9e3779b97f4a7c15ull, written = 0;
  uint8_t buf[4096];
  const uint64_t end = khep::io::MonotonicUs() + static_cast<uint64_t>(flood_ms) * 1000u;
  while (khep::io::MonotonicUs() < end) {
    for (uint8_t& b : buf) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      b = static_cast<uint8_t>(x >> 32);
    }
    const ssize_t n = ::write(robot.pty().fd(), buf, sizeof(buf));
    if (n > 0) written += static_cast<uint64_t>(n);
    for (int i = 0; i < 4; i++) {
      if (std::optional<LinkEvent> e = link.Poll(1)) {
        if (ev->size() < 1000) ev->push_back(*e);
      }
    }
    robot.Drain();
  }
  return written;
}

void FloodIsBounded(Protocol p) {
  Robot robot;
  Tap tap;
  SerialLink link(Opts(robot.path(), p), &tap, khep::io::MonotonicUs());
  std::vector<LinkEvent> ev;
  assert_true(link.Open().ok());
  struct rusage before;
  getrusage(RUSAGE_SELF, &before);
  const int flood_ms = 2000;
  const uint64_t written = Flood(link, robot, flood_ms, &ev);
  struct rusage after;
  getrusage(RUSAGE_SELF, &after);
  const uint64_t rx = link.stats().rx_bytes;
  print_message("%s: flood %llu B written, %llu B read, %llu B logged, peak RSS +%ld kB\n",
                khep::link::ProtocolName(p), static_cast<unsigned long long>(written),
                static_cast<unsigned long long>(rx), static_cast<unsigned long long>(tap.bytes),
                after.ru_maxrss - before.ru_maxrss);
  // The flood was real: more than the line could carry in the time.
  assert_true(written > 2u * 10473u * flood_ms / 1000u);
  assert_true(rx > 2u * 10473u * flood_ms / 1000u);
  // The log grows by a bounded overhead a second, not with what arrives:
  // a quarter of the line rate here (115200 baud 8N2: 10473 B/s; it
  // measures about 1.3 kB/s).
  assert_true(tap.bytes < 1024u + 10473u / 4u * flood_ms / 1000u);
  assert_true(link.stats().garbage_bytes() + 4096u >= rx);
  // No buffer grows with the flood (peak RSS moved by less than 8 MB).
  // Not under AddressSanitizer: its quarantine holds freed memory by design.
#if !defined(__SANITIZE_ADDRESS__)
  assert_true(after.ru_maxrss - before.ru_maxrss < 8 * 1024);
#endif
}

void test_flood_bounded_binary(void** state) {
  (void)state;
  FloodIsBounded(Protocol::kBinary);
}

void test_flood_bounded_auto(void** state) {
  (void)state;
  FloodIsBounded(Protocol::kAuto);  // the stock attempts read it as lines
}

void test_flood_bounded_stock(void** state) {
  (void)state;
  FloodIsBounded(Protocol::kStock);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_corrupt_frames_are_never_acted_on),
      cmocka_unit_test(test_silence_stops_the_wheels_once),
      cmocka_unit_test(test_flood_bounded_binary),
      cmocka_unit_test(test_flood_bounded_auto),
      cmocka_unit_test(test_flood_bounded_stock),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
