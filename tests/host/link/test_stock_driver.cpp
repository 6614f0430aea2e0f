// StockDriver alone, against FakeSessionHost: the B handshake, the poll
// round (H, N, O) within stock_in_flight, D ahead of the polls and D,0,0
// confirming a stop, replies matched in order with skipped ones counted as
// timeouts, expiry making the robot unresponsive, stray lines, and the
// messages the ROM has no command for.
#include <string>
#include <vector>

#include "fake_session_host.hpp"
#include "khep/link/stock_driver.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::Message;
using khep::link::RecordKind;
using khep::link::SerialLinkOptions;
using khep::link::StockDriver;
using khep::testing::FakeSessionHost;
using Phase = khep::link::SessionHost::Phase;

void Feed(StockDriver* d, const std::string& text, uint64_t now) {
  d->OnBytes(reinterpret_cast<const uint8_t*>(text.data()), text.size(), now);
}

// A driver whose B was answered, with nothing written yet.
void BringUp(StockDriver* d, FakeSessionHost* host) {
  d->SendHandshake(1, 0);
  Feed(d, "b,5.02,5.01\r\n", 1000);
  d->OnSessionUp(1000);
  host->writes.clear();
}

void test_handshake_is_b(void** state) {
  (void)state;
  FakeSessionHost host;
  StockDriver d(SerialLinkOptions{}, &host);
  d.SendHandshake(1, 0);
  assert_string_equal(host.WireText().c_str(), "\nB\n");
  assert_int_equal(host.writes.size(), 2);
  assert_true(host.writes[1].kind == RecordKind::kTxLine);
  const std::vector<uint8_t>& logged = host.writes[1].logged;
  assert_string_equal(std::string(logged.begin(), logged.end()).c_str(), "B");
  d.SendHandshake(2, 300000);  // a retry: no bare LF again
  assert_string_equal(host.WireText().c_str(), "\nB\nB\n");

  Feed(&d, "b,5.02,", 400000);
  assert_int_equal(host.handshakes, 0);
  Feed(&d, "5.01\r\n", 400000);
  assert_int_equal(host.handshakes, 1);
  assert_int_equal(host.heard_us, 400000);
  khep::link::SessionUp up;
  d.DescribeSession(&up);
  assert_string_equal(up.version.c_str(), "b,5.02,5.01");
  // The reply line is logged with its synthesised robot time.
  assert_true(host.records.back().kind == RecordKind::kRxLine);
  assert_int_equal(host.records.back().robot_t_ms, 400);
  assert_int_equal(host.clock.t_ms, 400);
}

void test_polls_within_in_flight_and_matches_replies(void** state) {
  (void)state;
  FakeSessionHost host;
  SerialLinkOptions o;
  o.stock_in_flight = 2;
  StockDriver d(o, &host);
  BringUp(&d, &host);
  d.Tick(2000);
  assert_string_equal(host.WireText().c_str(), "H\nN\n");
  assert_int_equal(d.in_flight(), 2);
  Feed(&d, "h,10,-20\r\n", 3000);
  assert_int_equal(d.in_flight(), 1);
  assert_int_equal(host.stats.rx_frames, 2);  // b and h
  assert_int_equal(host.stats.rtt.last_us, 1000);
  d.Tick(3000);
  assert_string_equal(host.WireText().c_str(), "H\nN\nO\n");
  // The n reply never comes: the o reply counts it as a timeout.
  Feed(&d, "o,1,2,3,4,5,6,7,8\r\n", 4000);
  assert_int_equal(host.stats.stock_timeouts, 1);
  assert_int_equal(d.in_flight(), 0);
}

void test_drive_goes_first_and_stop_is_confirmed(void** state) {
  (void)state;
  FakeSessionHost host;
  StockDriver d(SerialLinkOptions{}, &host);
  BringUp(&d, &host);
  assert_true(d.Send(Message(khep_set_speed{5, -5}), 2000));
  assert_string_equal(host.WireText().c_str(), "D,5,-5\nH\n");
  assert_true(d.Send(Message(khep_led{1, KHEP_LED_ON}), 2000));
  assert_true(d.Send(d.StopMessage(), 2000));  // queued: two are in flight
  Feed(&d, "d\r\n", 3000);
  assert_int_equal(host.stops_confirmed, 0);
  d.Tick(3000);
  assert_string_equal(host.WireText().c_str(), "D,5,-5\nH\nD,0,0\n");
  Feed(&d, "h,0,0\r\nd\r\n", 4000);
  assert_int_equal(host.stops_confirmed, 1);
  d.Tick(4000);
  assert_string_equal(host.WireText().c_str(), "D,5,-5\nH\nD,0,0\nL,1,1\nN\n");
}

void test_unanswered_commands_make_the_robot_unresponsive(void** state) {
  (void)state;
  FakeSessionHost host;
  StockDriver d(SerialLinkOptions{}, &host);
  BringUp(&d, &host);
  uint64_t now = 2000;
  for (int i = 0; i < 5; i++) {
    d.Tick(now);
    now += 1000000;  // far beyond the reply timeout
  }
  d.Tick(now);
  assert_int_equal(host.stats.stock_timeouts, 10);
  assert_true(d.Unresponsive());
  d.OnSessionUp(now);
  assert_false(d.Unresponsive());
}

void test_stray_lines_and_untranslatable_messages(void** state) {
  (void)state;
  FakeSessionHost host;
  StockDriver d(SerialLinkOptions{}, &host);
  BringUp(&d, &host);
  Feed(&d, "Command not found\r\n", 2000);
  Feed(&d, "k,1,2,3,4,5,6\r\n", 2000);  // valid, but nothing asked for it
  assert_int_equal(host.stats.stock_stray, 2);
  assert_false(d.Send(Message(khep_ping{}), 2000));
  assert_false(d.Send(Message(khep_reset_odometry{}), 2000));
  assert_int_equal(host.writes.size(), 0);
  // A line longer than any reply is dropped and counted at 256 bytes; the
  // rest of it ends as one more stray line.
  Feed(&d, std::string(300, 'x') + "\r\n", 2000);
  assert_int_equal(host.stats.stock_stray, 4);
}

void test_session_down_forgets_the_drive(void** state) {
  (void)state;
  FakeSessionHost host;
  StockDriver d(SerialLinkOptions{}, &host);
  BringUp(&d, &host);
  d.Tick(2000);
  host.writes.clear();
  assert_true(d.Send(Message(khep_set_speed{9, 9}), 2000));  // queued behind H, N
  assert_int_equal(host.writes.size(), 0);
  d.OnSessionDown();
  assert_int_equal(d.in_flight(), 0);
  d.Tick(3000);
  assert_string_equal(host.WireText().c_str(), "O\nH\n");
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_handshake_is_b),
      cmocka_unit_test(test_polls_within_in_flight_and_matches_replies),
      cmocka_unit_test(test_drive_goes_first_and_stop_is_confirmed),
      cmocka_unit_test(test_unanswered_commands_make_the_robot_unresponsive),
      cmocka_unit_test(test_stray_lines_and_untranslatable_messages),
      cmocka_unit_test(test_session_down_forgets_the_drive),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
