// SerialLink over real pseudo-terminals against FakeRobot (C codec or
// stock ASCII on the master side): handshake, version mismatch, heartbeats
// on robot time, ACK retries, NACK, reconnect after a hangup, the stock
// driver, auto detection, stopping the wheels, and the replay property
// (the tapped Records reassemble into the very events the link returned).
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "fake_robot.hpp"
#include "khep/link/record.hpp"
#include "khep/link/serial_link.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::LinkEvent;
using khep::link::Protocol;
using khep::link::Received;
using khep::link::SerialLink;
using khep::link::SerialLinkOptions;
using khep::link::SessionDown;
using khep::link::SessionUp;
using khep::testing::FakeRobot;

struct Tap : khep::link::RecordTap {
  std::vector<khep::link::Record> records;
  void OnRecord(const khep::link::Record& r) override { records.push_back(r); }
};

// Polls until pred(events) holds or timeout_ms of host time pass.
bool PollUntil(SerialLink& link, std::vector<LinkEvent>* events,
               const std::function<bool(const std::vector<LinkEvent>&)>& pred, int timeout_ms) {
  uint64_t end = khep::io::MonotonicUs() + static_cast<uint64_t>(timeout_ms) * 1000u;
  while (khep::io::MonotonicUs() < end) {
    if (pred(*events)) return true;
    if (std::optional<LinkEvent> e = link.Poll(10)) events->push_back(*e);
    if (link.AtEnd()) return pred(*events);
  }
  return pred(*events);
}

template <typename T>
int Count(const std::vector<LinkEvent>& ev) {
  return static_cast<int>(std::count_if(
      ev.begin(), ev.end(), [](const LinkEvent& e) { return std::holds_alternative<T>(e); }));
}

int CountTelemetry(const std::vector<LinkEvent>& ev) {
  int n = 0;
  for (const LinkEvent& e : ev) {
    if (const auto* r = std::get_if<Received>(&e)) {
      n += std::holds_alternative<khep_telemetry>(r->message);
    }
  }
  return n;
}

SerialLinkOptions Opts(const std::string& port, Protocol p) {
  SerialLinkOptions o;
  o.port = port;
  o.protocol = p;
  o.reopen_min_ms = 10;
  o.reopen_max_ms = 100;
  return o;
}

void test_binary_handshake(void** state) {
  (void)state;
  FakeRobot robot({});
  Tap tap;
  SerialLink link(Opts(robot.path(), Protocol::kBinary), &tap, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 2000));
  const SessionUp* up = nullptr;
  for (const LinkEvent& e : ev) {
    if ((up = std::get_if<SessionUp>(&e))) break;
  }
  assert_non_null(up);
  assert_int_equal(up->protocol, Protocol::kBinary);
  assert_int_equal(up->hello.fw_version, 0x0203);
  assert_int_equal(up->hello.board, KHEP_BOARD_FAKE);
  assert_int_equal(up->info.period_ms, 20);
  assert_true(link.session_up());
  assert_int_equal(robot.CountId(KHEP_MSG_REQUEST), 1);
}

void test_version_mismatch_names_both(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.proto_version = 7;
  o.schema_hash = 0xdeadbeef;
  FakeRobot robot(o);
  SerialLink link(Opts(robot.path(), Protocol::kBinary), nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  PollUntil(
      link, &ev, [&](auto&) { return link.AtEnd(); }, 2000);
  assert_true(link.AtEnd());
  const std::string& e = link.error();
  char ours[32];
  std::snprintf(ours, sizeof(ours), "v%u (schema 0x%08x", KHEP_PROTO_VERSION, KHEP_SCHEMA_HASH);
  assert_true(e.find("protocol mismatch") != std::string::npos);
  assert_true(e.find("v7 (schema 0xdeadbeef") != std::string::npos);
  assert_true(e.find(ours) != std::string::npos);
  assert_int_equal(Count<SessionUp>(ev), 0);
}

void test_heartbeat_on_robot_time(void** state) {
  (void)state;
  // Telemetry every 4 ms of host time but 20 ms of robot time: the robot
  // runs 5 times faster than the wall clock, like khep-sim --fast. The
  // firmware's watchdog counts robot time, so the host must send something
  // every heartbeat_ms of robot time, not of host time (which would leave
  // gaps of 1000 ms robot time here).
  FakeRobot::Options o;
  o.stream_every_us = 4000;
  FakeRobot robot(o);
  SerialLink link(Opts(robot.path(), Protocol::kBinary), nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return CountTelemetry(e) >= 500; }, 5000));
  std::vector<khep::testing::HostFrame> frames = robot.frames();
  uint32_t worst = 0;
  uint32_t prev = 0;
  bool have = false;
  int pings = 0;
  for (const auto& f : frames) {
    if (f.frame.id == KHEP_MSG_PING) pings++;
    if (f.frame.id == KHEP_MSG_REQUEST) continue;
    if (have) worst = std::max(worst, f.robot_t_ms - prev);
    prev = f.robot_t_ms;
    have = true;
  }
  std::printf("heartbeat: %d PINGs over %u ms of robot time, largest robot-time gap %u ms\n", pings,
              robot.robot_t_ms() - 1000, worst);
  assert_true(pings >= 20);
  // 200 ms heartbeat plus latency. A heartbeat on host time would leave
  // gaps of 1000 ms robot time here; the bound keeps room for a loaded
  // machine under the sanitizers (1 ms of host delay is 5 ms of robot time
  // here, and this fake robot, unlike khep-sim --fast, never waits for the
  // host). The firmware watchdog (500 ms) is not what is tested: that the
  // real sim's lockstep keeps the gaps at the heartbeat is integration_*.
  assert_true(worst <= 700);
  assert_true(link.stats().pongs > 0);
  assert_true(link.stats().rtt.n > 0);
}

void test_ack_retries_then_ack(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.ignore_commands = 2;
  FakeRobot robot(o);
  SerialLink link(Opts(robot.path(), Protocol::kBinary), nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 2000));
  assert_true(link.Send(khep::link::Message(khep_set_speed{5, -5})));
  PollUntil(
      link, &ev, [&](auto&) { return link.stats().acks == 1; }, 2000);
  assert_int_equal(link.stats().acks, 1);
  assert_int_equal(link.stats().retries, 2);
  assert_int_equal(link.stats().cmd_failed, 0);
  assert_int_equal(robot.CountId(KHEP_MSG_SET_SPEED), 3);
  // Each resend carries a new sequence number.
  std::vector<uint8_t> seqs;
  for (const auto& f : robot.frames()) {
    if (f.frame.id == KHEP_MSG_SET_SPEED) seqs.push_back(f.frame.seq);
  }
  assert_true(seqs[0] != seqs[1] && seqs[1] != seqs[2]);
}

void test_command_given_up_after_retries(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.never_ack = true;
  FakeRobot robot(o);
  SerialLinkOptions lo = Opts(robot.path(), Protocol::kBinary);
  lo.max_retries = 3;
  SerialLink link(lo, nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 2000));
  link.Send(khep::link::Message(khep_led{1, KHEP_LED_ON}));
  PollUntil(
      link, &ev, [&](auto&) { return link.stats().cmd_failed == 1; }, 3000);
  assert_int_equal(link.stats().cmd_failed, 1);
  assert_int_equal(link.stats().retries, 3);
  assert_int_equal(robot.CountId(KHEP_MSG_LED), 4);  // first send + 3 retries
}

void test_nack_is_counted(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.nack = true;
  FakeRobot robot(o);
  SerialLink link(Opts(robot.path(), Protocol::kBinary), nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 2000));
  link.Send(khep::link::Message(khep_set_speed{500, 0}));
  PollUntil(
      link, &ev, [&](auto&) { return link.stats().nacks == 1; }, 2000);
  assert_int_equal(link.stats().nacks, 1);
  assert_int_equal(link.stats().retries, 0);
  assert_int_equal(robot.CountId(KHEP_MSG_SET_SPEED), 1);
}

void test_reconnects_after_hangup(void** state) {
  (void)state;
  char dir[] = "/tmp/khep-link-XXXXXX";
  assert_non_null(mkdtemp(dir));
  std::string path = std::string(dir) + "/robot";
  FakeRobot::Options o;
  o.link_path = path;
  o.stream_every_us = 20000;
  Tap tap;
  std::vector<LinkEvent> ev;
  auto robot = std::make_unique<FakeRobot>(o);
  SerialLink link(Opts(path, Protocol::kBinary), &tap, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return CountTelemetry(e) >= 5; }, 2000));
  robot.reset();  // the robot's end goes away: hangup, path removed
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionDown>(e) == 1; }, 2000));
  // Down for 300 ms while the link keeps trying to reopen the path.
  PollUntil(
      link, &ev, [](auto&) { return false; }, 300);
  assert_true(link.stats().reopen_attempts >= 3);
  uint64_t back = khep::io::MonotonicUs();
  robot = std::make_unique<FakeRobot>(o);  // a new pty behind the same path
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 2; }, 3000));
  uint64_t reconnect_ms = (khep::io::MonotonicUs() - back) / 1000u;
  int after = CountTelemetry(ev);
  assert_true(PollUntil(
      link, &ev, [&](auto& e) { return CountTelemetry(e) >= after + 5; }, 2000));
  const SessionUp* second = nullptr;
  for (const LinkEvent& e : ev) {
    if (const auto* u = std::get_if<SessionUp>(&e)) second = u;
  }
  std::printf("reconnect: gap %u ms, new port to session up %llu ms, %llu reopen attempts\n",
              second->gap_ms, static_cast<unsigned long long>(reconnect_ms),
              static_cast<unsigned long long>(link.stats().reopen_attempts));
  assert_true(second->gap_ms >= 300);
  assert_true(reconnect_ms < 500);  // backoff capped at 100 ms here
  assert_int_equal(link.stats().disconnects, 1);
  assert_int_equal(link.stats().sessions, 2);
  rmdir(dir);
}

void test_records_reassemble_into_the_same_events(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.stream_every_us = 3000;
  FakeRobot robot(o);
  Tap tap;
  SerialLink link(Opts(robot.path(), Protocol::kBinary), &tap, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return CountTelemetry(e) >= 100; }, 3000));
  while (std::optional<LinkEvent> e = link.Poll(0)) ev.push_back(*e);  // drain
  khep::link::RecordAssembler assembler;
  std::vector<LinkEvent> again;
  for (const auto& r : tap.records) {
    if (std::optional<LinkEvent> e = assembler.Assemble(r)) again.push_back(*e);
  }
  assert_int_equal(again.size(), ev.size());
  for (size_t i = 0; i < ev.size(); i++) {
    assert_string_equal(khep::link::ToString(again[i]).c_str(),
                        khep::link::ToString(ev[i]).c_str());
  }
  // TX records hold exactly the frames the robot received.
  size_t tx = 0;
  for (const auto& r : tap.records) tx += r.kind == khep::link::RecordKind::kTxFrame;
  // The last frame written may still be in the pty: the link sends nothing
  // unless polled, so wait for the robot to read up to it.
  for (int i = 0; i < 200 && robot.frames().size() < tx; i++) usleep(10000);
  assert_int_equal(tx, robot.frames().size());
}

void test_stop_wheels_binary(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.ignore_commands = 1;  // the first STOP is lost: it must be sent again
  FakeRobot robot(o);
  SerialLink link(Opts(robot.path(), Protocol::kBinary), nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 2000));
  assert_true(link.StopWheels(1000));
  // The shutdown STOP twice (the first was lost). A robot slowed by a busy
  // machine may also have been silent for 200 ms, and then the link sent
  // its silence stop (reason HOST) as well: that one is not counted here.
  int shutdown_stops = 0;
  for (const auto& f : robot.frames()) {
    if (f.frame.id != KHEP_MSG_STOP) continue;
    if (f.frame.payload[0] == KHEP_STOP_SHUTDOWN) {
      shutdown_stops++;
    } else {
      assert_int_equal(f.frame.payload[0], KHEP_STOP_HOST);
    }
  }
  assert_int_equal(shutdown_stops, 2);
}

void test_stock_driver(void** state) {
  (void)state;
  FakeRobot::Options o;
  o.stock = true;
  FakeRobot robot(o);
  SerialLinkOptions lo = Opts(robot.path(), Protocol::kStock);
  SerialLink link(lo, nullptr, khep::io::MonotonicUs());
  assert_true(link.Open().ok());
  std::vector<LinkEvent> ev;
  assert_true(PollUntil(
      link, &ev, [](auto& e) { return CountTelemetry(e) >= 20; }, 3000));
  const SessionUp* up = nullptr;
  for (const LinkEvent& e : ev) {
    if (!up) up = std::get_if<SessionUp>(&e);
  }
  assert_non_null(up);
  assert_int_equal(up->protocol, Protocol::kStock);
  assert_string_equal(up->version.c_str(), "b,6.01,6.01");
  // H replies became TELEMETRY with the counters and the last N values.
  int last_left = 0;
  bool saw_ir = false;
  for (const LinkEvent& e : ev) {
    const auto* r = std::get_if<Received>(&e);
    if (!r) continue;
    if (const auto* t = std::get_if<khep_telemetry>(&r->message)) {
      assert_true(r->stock);
      assert_true(t->left_pulses > last_left);
      assert_int_equal(t->right_pulses, -t->left_pulses);
      last_left = t->left_pulses;
      saw_ir = saw_ir || (t->ir[0] == 1 && t->ir[7] == 1023);
    }
  }
  assert_true(saw_ir);
  assert_true(link.stats().stock_stray >= 1);  // banner, "Command not found"
  link.Send(khep::link::Message(khep_set_speed{10, -12}));
  PollUntil(
      link, &ev,
      [&](auto&) {
        auto l = robot.lines();
        return std::find(l.begin(), l.end(), "D,10,-12") != l.end() &&
               std::count(l.begin(), l.end(), "N") >= 5 && std::count(l.begin(), l.end(), "O") >= 5;
      },
      3000);
  auto lines = robot.lines();
  assert_true(std::find(lines.begin(), lines.end(), "D,10,-12") != lines.end());
  assert_true(std::count(lines.begin(), lines.end(), "N") >= 5);
  assert_true(std::count(lines.begin(), lines.end(), "O") >= 5);
  assert_true(link.StopWheels(1000));
  lines = robot.lines();
  assert_true(std::find(lines.begin(), lines.end(), "D,0,0") != lines.end());
  assert_int_equal(link.stats().stock_timeouts, 0);
}

void test_auto_finds_stock_then_binary(void** state) {
  (void)state;
  {
    FakeRobot::Options o;
    o.stock = true;
    FakeRobot robot(o);
    SerialLink link(Opts(robot.path(), Protocol::kAuto), nullptr, khep::io::MonotonicUs());
    assert_true(link.Open().ok());
    std::vector<LinkEvent> ev;
    assert_true(PollUntil(
        link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 4000));
    assert_int_equal(link.protocol(), Protocol::kStock);
  }
  {
    FakeRobot robot({});
    SerialLink link(Opts(robot.path(), Protocol::kAuto), nullptr, khep::io::MonotonicUs());
    assert_true(link.Open().ok());
    std::vector<LinkEvent> ev;
    assert_true(PollUntil(
        link, &ev, [](auto& e) { return Count<SessionUp>(e) == 1; }, 4000));
    assert_int_equal(link.protocol(), Protocol::kBinary);
  }
}

void test_stock_reply_parser(void** state) {
  (void)state;
  using khep::link::ParseStockReply;
  auto h = ParseStockReply("h,123,-45");
  assert_true(h.has_value());
  assert_int_equal(h->letter, 'h');
  assert_int_equal(h->values.size(), 2);
  assert_int_equal(h->values[1], -45);
  assert_true(ParseStockReply(" n,1,2,3,4,5,6,7,8\r").has_value());
  assert_true(ParseStockReply("d").has_value());
  assert_true(ParseStockReply("b,5.02,5.01").has_value());
  assert_false(ParseStockReply("n,1,2,3").has_value());  // too few values
  assert_false(ParseStockReply("h,12x,4").has_value());  // not a number
  assert_false(ParseStockReply("Command not found").has_value());
  assert_false(ParseStockReply("ROM of minirobot KHEPERA").has_value());
  assert_false(ParseStockReply("").has_value());
  assert_false(ParseStockReply("h,,").has_value());
  assert_false(ParseStockReply("h,1,99999999999999").has_value());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stock_reply_parser),
      cmocka_unit_test(test_binary_handshake),
      cmocka_unit_test(test_version_mismatch_names_both),
      cmocka_unit_test(test_heartbeat_on_robot_time),
      cmocka_unit_test(test_ack_retries_then_ack),
      cmocka_unit_test(test_command_given_up_after_retries),
      cmocka_unit_test(test_nack_is_counted),
      cmocka_unit_test(test_reconnects_after_hangup),
      cmocka_unit_test(test_records_reassemble_into_the_same_events),
      cmocka_unit_test(test_stop_wheels_binary),
      cmocka_unit_test(test_stock_driver),
      cmocka_unit_test(test_auto_finds_stock_then_binary),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
