/*
 * The 10 ms scheduler inside fw_step(): ticks on a fixed grid from boot,
 * late steps catch up, long stalls skip whole ticks, repeated calls in one
 * millisecond do nothing, and hal_millis() may wrap.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fw_harness.h"

static struct fwh h;
static uint8_t stream_a[HAL_FAKE_TX_BYTES];

static struct khep_telemetry telem(const struct khep_frame *f)
{
	struct khep_telemetry t = {0};

	assert_int_equal(khep_telemetry_unpack(&t, f->payload, f->len), 0);
	return t;
}

/* A fixed drive, stepped every step_ms; returns the TX byte count. */
static size_t scripted(uint32_t step_ms)
{
	fwh_boot(&h, 100);
	h.plant = true;
	fwh_run(&h, 100, step_ms);
	(void)fwh_set_speed(&h, 40, 20);
	fwh_run(&h, 300, step_ms);
	(void)fwh_set_speed(&h, -10, 30);
	fwh_run(&h, 300, step_ms);
	return hal_fake_tx_len();
}

/* Stepping every 1, 2, 5 or 10 ms gives the same bytes: ticks are on a grid. */
static void test_same_stream_for_any_step_that_divides_the_tick(void **state)
{
	static const uint32_t steps[] = {2, 5, 10};
	size_t n_a = scripted(1);
	unsigned i;

	(void)state;
	memcpy(stream_a, hal_fake_tx_data(), n_a);
	assert_true(n_a > 1000);
	for (i = 0; i < sizeof(steps) / sizeof(steps[0]); i++) {
		size_t n = scripted(steps[i]);

		assert_int_equal(n, n_a);
		assert_memory_equal(hal_fake_tx_data(), stream_a, n_a);
	}
}

/* Late steps (every 35 ms) run every missed tick, so none is lost. */
static void test_late_steps_catch_up(void **state)
{
	struct khep_frame f[FWH_MAX_FRAMES];
	size_t n;
	size_t i;

	(void)state;
	fwh_boot(&h, 0);
	fwh_run(&h, 1050, 35);
	assert_int_equal(h.fw.stats.ticks, 1 + 105);
	assert_int_equal(h.fw.stats.ticks_skipped, 0);
	assert_int_equal(h.fw.next_tick_ms, 1060);
	n = fwh_collect(&h, KHEP_MSG_TELEMETRY, f, FWH_MAX_FRAMES);
	assert_int_equal(n, 1 + 52);
	/* Stamped with the time they were sampled: the late step's clock. */
	for (i = 0; i < n; i++) {
		uint32_t t = telem(&f[i]).t_ms;

		assert_int_equal(t % 35, 0);
	}
}

/* A stall longer than FW_TICK_CATCHUP_MAX ticks skips the rest, keeping the phase. */
static void test_long_stall_skips_whole_ticks(void **state)
{
	uint32_t before;

	(void)state;
	fwh_boot(&h, 3);
	fwh_run(&h, 100, 10); /* ticks at 3, 13, ..., 103 */
	before = h.fw.stats.ticks;
	assert_int_equal(before, 11);
	hal_fake_advance_ms(10000);
	fwh_step(&h); /* at 10103: 1000 ticks are due */
	assert_int_equal(h.fw.stats.ticks - before, FW_TICK_CATCHUP_MAX);
	assert_int_equal(h.fw.stats.ticks_skipped, 1000 - FW_TICK_CATCHUP_MAX);
	assert_int_equal(h.fw.next_tick_ms, 10113);
	fwh_run(&h, 10, 10);
	assert_int_equal(h.fw.stats.ticks - before, FW_TICK_CATCHUP_MAX + 1);
}

static void test_repeated_steps_in_one_ms_do_nothing(void **state)
{
	size_t len;
	int i;

	(void)state;
	fwh_boot(&h, 0);
	fwh_run(&h, 15, 1);
	len = hal_fake_tx_len();
	for (i = 0; i < 1000; i++) {
		fwh_step(&h);
	}
	assert_int_equal(h.fw.stats.ticks, 2);
	assert_int_equal(hal_fake_tx_len(), len);
}

static void test_clock_wrap(void **state)
{
	struct khep_frame f[64];
	size_t n;
	size_t i;

	(void)state;
	fwh_boot(&h, 0xFFFFFFF0u);
	fwh_run(&h, 100, 1);
	assert_int_equal(h.fw.stats.ticks, 11);
	assert_int_equal(h.fw.stats.ticks_skipped, 0);
	n = fwh_collect(&h, KHEP_MSG_TELEMETRY, f, 64);
	assert_int_equal(n, 6);
	for (i = 0; i < n; i++) {
		assert_int_equal(telem(&f[i]).t_ms, (uint32_t)(0xFFFFFFF0u + 20u * i));
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_same_stream_for_any_step_that_divides_the_tick),
	        cmocka_unit_test(test_late_steps_catch_up),
	        cmocka_unit_test(test_long_stall_skips_whole_ticks),
	        cmocka_unit_test(test_repeated_steps_in_one_ms_do_nothing),
	        cmocka_unit_test(test_clock_wrap),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
