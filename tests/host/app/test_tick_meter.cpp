// TickMeter: the command latency, late and missed ticks khepd reports in
// summary.json (host/app/include/khep/app/tick_meter.hpp), from hand-made
// read and write times.
#include <cstdint>

#include "khep/app/tick_meter.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::TickFigures;
using khep::app::TickMeter;

// n ticks answered after 1, 2, ..., n us.
void AnswerEach(TickMeter* m, uint64_t n) {
  uint64_t t = 1000000;
  for (uint64_t k = 1; k <= n; k++) {
    m->OnTick(t);
    m->OnCommandWritten(t + k);
    t += 20000;
  }
}

void test_percentiles_exact_below_a_millisecond(void** state) {
  (void)state;
  TickMeter m;
  AnswerEach(&m, 100);
  m.Finish();
  const TickFigures f = m.figures();
  assert_int_equal(f.ticks, 100);
  assert_int_equal(f.commanded, 100);
  assert_int_equal(f.missed, 0);
  assert_int_equal(f.late, 0);
  // Nearest rank: 50 of 100 samples are <= 50 us, 99 are <= 99 us.
  assert_int_equal(*f.p50_us, 50);
  assert_int_equal(*f.p99_us, 99);
  assert_int_equal(*f.max_us, 100);
}

void test_long_latencies_within_one_part_in_512(void** state) {
  (void)state;
  TickMeter m;
  const uint64_t lat[] = {1234567, 1234567, 1234567, 3000000};
  uint64_t t = 0;
  for (uint64_t us : lat) {
    m.OnTick(t);
    m.OnCommandWritten(t + us);
    t += 5000000;
  }
  const TickFigures f = m.figures();
  assert_true(*f.p50_us <= 1234567u && *f.p50_us >= 1234567u - 1234567u / 512);
  assert_int_equal(*f.max_us, 3000000);
  assert_true(*f.p99_us <= 3000000u && *f.p99_us >= 3000000u - 3000000u / 512);
  assert_int_equal(f.late, 4);  // all above 20 ms
}

void test_late_means_above_the_telemetry_period(void** state) {
  (void)state;
  TickMeter m;
  assert_int_equal(m.figures().late_threshold_us, 20000);
  m.OnTick(0);
  m.OnCommandWritten(20000);  // exactly one period: in time
  m.OnTick(30000);
  m.OnCommandWritten(50001);  // 20001 us: late
  m.SetPeriodMs(50);
  m.OnTick(100000);
  m.OnCommandWritten(130000);  // 30 ms of a 50 ms period: in time
  m.SetPeriodMs(0);            // no period known: keep 50 ms
  const TickFigures f = m.figures();
  assert_int_equal(f.late_threshold_us, 50000);
  assert_int_equal(f.commanded, 3);
  assert_int_equal(f.late, 1);
  assert_int_equal(*f.max_us, 30000);
}

void test_a_tick_without_a_command_is_missed(void** state) {
  (void)state;
  TickMeter m;
  m.OnTick(0);
  m.OnTick(20000);  // the first got no command
  m.OnCommandWritten(20300);
  m.OnCommandWritten(20400);  // a second write answers no tick
  m.OnTick(40000);            // open when the run ends
  m.Finish();
  const TickFigures f = m.figures();
  assert_int_equal(f.ticks, 3);
  assert_int_equal(f.commanded, 1);
  assert_int_equal(f.missed, 2);
  assert_int_equal(*f.p50_us, 300);
  assert_int_equal(*f.max_us, 300);
}

void test_no_commanded_tick_has_no_latency(void** state) {
  (void)state;
  TickMeter m;
  m.OnCommandWritten(5);  // a write before any tick
  m.OnTick(10);
  m.Finish();
  const TickFigures f = m.figures();
  assert_int_equal(f.ticks, 1);
  assert_int_equal(f.missed, 1);
  assert_false(f.p50_us.has_value());
  assert_false(f.p99_us.has_value());
  assert_false(f.max_us.has_value());
}

void test_a_write_stamped_before_its_read_counts_zero(void** state) {
  (void)state;
  TickMeter m;
  m.OnTick(1000);
  m.OnCommandWritten(999);
  assert_int_equal(*m.figures().max_us, 0);
}

// Eight hours at 50 Hz: the histogram holds every sample in fixed memory,
// and an absurd latency lands in the last bucket with its maximum exact.
void test_eight_hours_of_ticks(void** state) {
  (void)state;
  TickMeter m;
  const uint64_t n = 8ull * 3600 * 50;
  uint64_t t = 0;
  for (uint64_t k = 0; k < n; k++) {
    m.OnTick(t);
    m.OnCommandWritten(t + 200 + k % 400);  // 200 .. 599 us
    t += 20000;
  }
  m.OnTick(t);
  m.OnCommandWritten(t + (1ull << 50));
  const TickFigures f = m.figures();
  assert_int_equal(f.commanded, n + 1);
  assert_int_equal(*f.p50_us, 400);
  assert_int_equal(*f.p99_us, 596);
  assert_int_equal(*f.max_us, 1ull << 50);
  assert_int_equal(f.late, 1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_percentiles_exact_below_a_millisecond),
      cmocka_unit_test(test_long_latencies_within_one_part_in_512),
      cmocka_unit_test(test_late_means_above_the_telemetry_period),
      cmocka_unit_test(test_a_tick_without_a_command_is_missed),
      cmocka_unit_test(test_no_commanded_tick_has_no_latency),
      cmocka_unit_test(test_a_write_stamped_before_its_read_counts_zero),
      cmocka_unit_test(test_eight_hours_of_ticks),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
