// BinarySession alone, against FakeSessionHost: the handshake greeting,
// HELLO + INFO ending it, a protocol mismatch, a reset robot, ACK matching
// and retries, heartbeats, SET_STREAM at session start, the frames it
// refuses to send, and parser counters that survive a new handshake. The
// received frames' records hold their wire bytes, CRC included.
#include <cstring>
#include <string>
#include <vector>

#include "fake_session_host.hpp"
#include "khep/link/binary_session.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::BinarySession;
using khep::link::EncodedFrame;
using khep::link::Message;
using khep::link::RecordKind;
using khep::link::SerialLinkOptions;
using khep::testing::FakeSessionHost;
using Phase = khep::link::SessionHost::Phase;

// The messages of the frames the session wrote, in order.
std::vector<Message> Sent(const FakeSessionHost& host) {
  std::vector<Message> out;
  for (const auto& w : host.writes) {
    khep::link::FrameDecoder dec;
    dec.Feed(w.wire.data(), w.wire.size(), [&](const khep_frame& f) {
      if (auto m = khep::link::Decode(f)) out.push_back(*m);
    });
  }
  return out;
}

void Feed(BinarySession* s, const Message& m, uint8_t seq, uint64_t now) {
  EncodedFrame f = khep::link::Encode(m, seq);
  s->OnBytes(f.data(), f.size, now);
}

khep_hello Hello(uint8_t boot_reason) {
  khep_hello h{};
  h.proto_version = KHEP_PROTO_VERSION;
  h.schema_hash = KHEP_SCHEMA_HASH;
  h.boot_reason = boot_reason;
  return h;
}

khep_info Info(uint16_t period_ms) {
  khep_info i{};
  i.period_ms = period_ms;
  i.stream_flags = KHEP_STREAM_TELEMETRY;
  i.ambient_every = 5;
  return i;
}

// A session whose handshake is done: HELLO and INFO (period 20 ms) seen.
void BringUp(BinarySession* s, FakeSessionHost* host) {
  s->SendHandshake(1, 0);
  Feed(s, Message(Hello(KHEP_BOOT_REQUEST)), 0, 1000);
  Feed(s, Message(Info(20)), 1, 2000);
  s->OnSessionUp(2000);
  host->writes.clear();
}

void test_handshake_greets_and_ends_on_hello_and_info(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  s.SendHandshake(1, 0);
  std::vector<Message> sent = Sent(host);
  assert_int_equal(sent.size(), 1);
  assert_int_equal(std::get<khep_request>(sent[0]).what, KHEP_REQUEST_HELLO);
  assert_true(host.writes[0].kind == RecordKind::kTxFrame);
  assert_true(host.writes[0].logged == host.writes[0].wire);

  Feed(&s, Message(Info(20)), 0, 500);  // INFO before HELLO: not yet
  assert_int_equal(host.handshakes, 0);
  Feed(&s, Message(Hello(KHEP_BOOT_REQUEST)), 1, 1000);
  assert_int_equal(host.handshakes, 0);
  Feed(&s, Message(Info(20)), 2, 2000);
  assert_int_equal(host.handshakes, 1);
  assert_ptr_equal(host.claimed, &s);
  assert_int_equal(host.heard_us, 2000);
  assert_int_equal(host.stats.rx_frames, 3);
  khep::link::SessionUp up;
  s.DescribeSession(&up);
  assert_int_equal(up.hello.proto_version, KHEP_PROTO_VERSION);
  assert_int_equal(up.info.period_ms, 20);
}

void test_received_records_are_the_wire_bytes(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  khep_telemetry t{};
  t.t_ms = 1234;
  t.left_pulses = -7;
  EncodedFrame f = khep::link::Encode(Message(t), 9);
  s.OnBytes(f.data(), f.size, 10);
  assert_int_equal(host.records.size(), 1);
  const khep::link::Record& r = host.records[0];
  assert_true(r.kind == RecordKind::kRxFrame);
  assert_int_equal(r.data.size(), f.size);
  assert_memory_equal(r.data.data(), f.data(), f.size);
  assert_true(r.has_robot_t);
  assert_int_equal(r.robot_t_ms, 1234);
  assert_true(host.clock.known);
  assert_int_equal(host.clock.t_ms, 1234);
  assert_int_equal(host.received.size(), 1);
  assert_int_equal(std::get<khep_telemetry>(host.received[0]).left_pulses, -7);
}

void test_protocol_mismatch_is_fatal(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  khep_hello h = Hello(KHEP_BOOT_REQUEST);
  h.proto_version = KHEP_PROTO_VERSION + 1;
  Feed(&s, Message(h), 0, 0);
  assert_true(host.fatal.find("protocol mismatch") != std::string::npos);
  // Frames after the fatal error are not acted on.
  Feed(&s, Message(Info(20)), 1, 1);
  assert_int_equal(host.stats.rx_frames, 1);
}

void test_hello_at_boot_resets_the_session(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  BringUp(&s, &host);
  Feed(&s, Message(Hello(KHEP_BOOT_POWER_ON)), 2, 5000);
  assert_ptr_equal(host.reset_by, &s);
  assert_string_equal(host.reset_reason.c_str(), "robot reset (HELLO at boot)");
}

void test_acks_match_commands_and_stop_is_confirmed(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  BringUp(&s, &host);
  assert_true(s.Send(Message(khep_set_speed{5, 6}), 3000));
  assert_int_equal(s.pending(), 1);
  // A newer command of the same id replaces the older one.
  assert_true(s.Send(Message(khep_set_speed{7, 8}), 3100));
  assert_int_equal(s.pending(), 1);
  khep_frame sent;
  assert_int_equal(
      khep_frame_from_wire(&sent, host.writes[1].wire.data(), host.writes[1].wire.size()), 0);
  Feed(&s, Message(khep_ack{KHEP_MSG_SET_SPEED, static_cast<uint8_t>(sent.seq - 1)}), 3, 3200);
  assert_int_equal(s.pending(), 1);  // the replaced one's ACK is not ours
  Feed(&s, Message(khep_ack{KHEP_MSG_SET_SPEED, sent.seq}), 4, 3300);
  assert_int_equal(s.pending(), 0);
  assert_int_equal(host.stats.acks, 1);

  Message stop = s.StopMessage();
  assert_int_equal(std::get<khep_stop>(stop).reason, KHEP_STOP_SHUTDOWN);
  assert_true(s.Send(stop, 4000));
  assert_false(s.StopLost());
  assert_int_equal(
      khep_frame_from_wire(&sent, host.writes.back().wire.data(), host.writes.back().wire.size()),
      0);
  khep_nack nack{};
  nack.id = KHEP_MSG_STOP;
  nack.seq = sent.seq;
  nack.reason = KHEP_NACK_RANGE;
  Feed(&s, Message(nack), 5, 4100);
  assert_int_equal(host.stats.nacks, 1);
  assert_int_equal(host.notes.size(), 1);
  assert_true(s.StopLost());
  assert_true(s.Send(stop, 4200));
  assert_int_equal(
      khep_frame_from_wire(&sent, host.writes.back().wire.data(), host.writes.back().wire.size()),
      0);
  Feed(&s, Message(khep_ack{KHEP_MSG_STOP, sent.seq}), 6, 4300);
  assert_int_equal(host.stops_confirmed, 1);
}

void test_commands_are_retried_then_given_up(void** state) {
  (void)state;
  FakeSessionHost host;
  SerialLinkOptions o;
  o.max_retries = 2;
  BinarySession s(o, &host);
  BringUp(&s, &host);
  assert_true(s.Send(Message(khep_led{0, KHEP_LED_ON}), 0));
  uint64_t now = 0;
  for (int i = 0; i < 3; i++) {
    now += 1000000;  // far beyond ack_timeout_ms
    host.now_us = now;
    s.Tick(now);
  }
  assert_int_equal(host.stats.retries, 2);
  assert_int_equal(host.stats.cmd_failed, 1);
  assert_int_equal(s.pending(), 0);
  int leds = 0;
  for (const Message& m : Sent(host)) leds += std::holds_alternative<khep_led>(m);
  assert_int_equal(leds, 3);
  assert_true(host.notes.back().find("no ACK for LED after 3 tries") != std::string::npos);
}

void test_heartbeat_on_robot_time(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  BringUp(&s, &host);
  host.last_tx = 0;
  host.clock.known = true;
  host.clock.at_tx_ms = 100;
  host.clock.t_ms = 250;  // 150 ms of robot time: quiet enough? not yet
  s.Tick(1000);
  assert_int_equal(host.writes.size(), 0);
  host.clock.t_ms = 300;
  s.Tick(2000);
  std::vector<Message> sent = Sent(host);
  assert_int_equal(sent.size(), 1);
  assert_true(std::holds_alternative<khep_ping>(sent[0]));
  assert_int_equal(host.stats.pings, 1);
  khep_pong pong{};
  pong.token = std::get<khep_ping>(sent[0]).token;
  Feed(&s, Message(pong), 7, 2500);
  assert_int_equal(host.stats.pongs, 1);
  assert_int_equal(host.stats.rtt.last_us, 500);
}

void test_session_up_asks_for_a_stream_the_baud_can_carry(void** state) {
  (void)state;
  FakeSessionHost host;
  SerialLinkOptions o;
  o.baud = 9600;
  BinarySession s(o, &host);
  s.SendHandshake(1, 0);
  Feed(&s, Message(Hello(KHEP_BOOT_REQUEST)), 0, 1000);
  Feed(&s, Message(Info(20)), 1, 2000);
  host.writes.clear();
  s.OnSessionUp(2000);
  std::vector<Message> sent = Sent(host);
  assert_int_equal(sent.size(), 1);
  const khep_set_stream& st = std::get<khep_set_stream>(sent[0]);
  assert_true(st.period_ms > 20);
  assert_int_equal(st.period_ms % 10, 0);
  assert_int_equal(s.pending(), 1);
}

void test_refuses_robot_messages_and_counts_parser_errors(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  BringUp(&s, &host);
  assert_false(s.Send(Message(khep_telemetry{}), 0));
  assert_int_equal(host.writes.size(), 0);
  EncodedFrame f = khep::link::Encode(Message(khep_set_speed{1, 1}), 3);
  f.bytes[f.size - 1] ^= 0xff;
  s.OnBytes(f.data(), f.size, 0);
  khep::link::LinkStats st;
  s.ReportCounters(&st);
  assert_int_equal(st.rx_bad_crc, 1);
  s.Reset();  // a new handshake: the parser starts again, its counts stay
  s.ReportCounters(&st);
  assert_int_equal(st.rx_bad_crc, 1);
  s.OnBytes(f.data(), f.size, 0);
  s.ReportCounters(&st);
  assert_int_equal(st.rx_bad_crc, 2);
}

void test_final_report_is_the_firmware_stats(void** state) {
  (void)state;
  FakeSessionHost host;
  BinarySession s(SerialLinkOptions{}, &host);
  BringUp(&s, &host);
  assert_true(s.RequestFinalReport(0));
  assert_false(s.FinalReportIn());
  std::vector<Message> sent = Sent(host);
  assert_int_equal(std::get<khep_request>(sent.at(0)).what, KHEP_REQUEST_STATS);
  Feed(&s, Message(khep_stats{}), 8, 100);
  assert_true(s.FinalReportIn());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_handshake_greets_and_ends_on_hello_and_info),
      cmocka_unit_test(test_received_records_are_the_wire_bytes),
      cmocka_unit_test(test_protocol_mismatch_is_fatal),
      cmocka_unit_test(test_hello_at_boot_resets_the_session),
      cmocka_unit_test(test_acks_match_commands_and_stop_is_confirmed),
      cmocka_unit_test(test_commands_are_retried_then_given_up),
      cmocka_unit_test(test_heartbeat_on_robot_time),
      cmocka_unit_test(test_session_up_asks_for_a_stream_the_baud_can_carry),
      cmocka_unit_test(test_refuses_robot_messages_and_counts_parser_errors),
      cmocka_unit_test(test_final_report_is_the_firmware_stats),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
