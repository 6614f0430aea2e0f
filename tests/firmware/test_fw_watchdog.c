/*
 * Link watchdog: timing to the tick, one FAULT per trip, what feeds it and
 * what does not, clearing, disabling, and the 32-bit time wrap.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "fw_harness.h"

static struct fwh h;

/* Time of the first wheel command 0/0 at or after from_ms, or 0xFFFFFFFF. */
static uint32_t first_stop_after(uint32_t from_ms)
{
	unsigned i;

	for (i = 0; i < hal_fake_wheel_count(); i++) {
		struct hal_fake_wheel_cmd w = hal_fake_wheel_get(i);

		if ((uint32_t)(w.t_ms - from_ms) < 0x80000000u && w.left == 0 && w.right == 0) {
			return w.t_ms;
		}
	}
	return 0xFFFFFFFFu;
}

static uint8_t ping(uint32_t token)
{
	struct khep_ping m;
	uint8_t buf[KHEP_PING_LEN];

	m.token = token;
	return fwh_send(&h, KHEP_MSG_PING, buf, (uint8_t)khep_ping_pack(&m, buf));
}

static void set_watchdog(uint16_t ms)
{
	struct khep_set_config m = {0, 0, ms, 0, 0};
	uint8_t buf[KHEP_SET_CONFIG_LEN];

	(void)fwh_send(&h, KHEP_MSG_SET_CONFIG, buf, (uint8_t)khep_set_config_pack(&m, buf));
	fwh_step(&h);
}

/* Last TELEMETRY status among the frames not yet decoded. */
static uint16_t last_status(void)
{
	struct khep_frame f[FWH_MAX_FRAMES];
	struct khep_telemetry t = {0};
	size_t n = fwh_collect(&h, KHEP_MSG_TELEMETRY, f, FWH_MAX_FRAMES);

	assert_true(n > 0 && n <= FWH_MAX_FRAMES);
	assert_int_equal(khep_telemetry_unpack(&t, f[n - 1].payload, f[n - 1].len), 0);
	return t.status;
}

static void test_watchdog_not_armed_before_first_host_frame(void **state)
{
	(void)state;
	fwh_boot(&h, 0);
	fwh_run(&h, 3000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0);
	assert_int_equal(h.fw.stats.watchdog_trips, 0);
}

/*
 * The frame arrives at every phase of the 10 ms tick; the wheels must stop
 * at the first tick at or after arrival + 500 ms: latency in [500, 510).
 */
static void test_watchdog_latency_every_phase(void **state)
{
	uint32_t phase;
	uint32_t worst = 0;
	uint32_t best = 0xFFFFFFFFu;

	(void)state;
	for (phase = 0; phase < 10; phase++) {
		uint32_t t_rx;
		uint32_t t_stop;
		struct khep_frame f;
		struct khep_fault fault = {0};

		fwh_boot(&h, 1000);
		fwh_run(&h, 100 + phase, 1);
		(void)fwh_set_speed(&h, 40, 40);
		t_rx = hal_millis();
		fwh_step(&h);
		fwh_run(&h, 1000, 1);
		t_stop = first_stop_after(t_rx + 1);
		assert_true(t_stop - t_rx >= 500 && t_stop - t_rx < 510);
		worst = t_stop - t_rx > worst ? t_stop - t_rx : worst;
		best = t_stop - t_rx < best ? t_stop - t_rx : best;
		/* Exactly one FAULT, stamped when the wheels stopped. */
		assert_int_equal(fwh_collect(&h, KHEP_MSG_FAULT, &f, 1), 1);
		assert_int_equal(khep_fault_unpack(&fault, f.payload, f.len), 0);
		assert_int_equal(fault.code, KHEP_FAULT_WATCHDOG);
		assert_int_equal(fault.t_ms, t_stop);
		assert_int_equal(fault.count, 1);
		assert_int_equal(h.fw.wheels.target_left, 0);
	}
	/* A frame that lands on a tick gets exactly the timeout. */
	assert_int_equal(best, 500);
	assert_int_equal(worst, 509);
	printf("watchdog latency: %u..%u ms after the last host frame "
	       "(500 ms + at most one 10 ms tick)\n",
	       (unsigned)best, (unsigned)worst);
}

static void test_watchdog_stops_without_ramp(void **state)
{
	uint32_t t_stop;
	struct hal_fake_wheel_cmd before;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 100, -100);
	fwh_step(&h);
	fwh_run(&h, 400, 1);
	before = hal_fake_wheel_last();
	assert_int_equal(before.left, 100);
	assert_int_equal(before.right, -100);
	fwh_run(&h, 200, 1);
	t_stop = first_stop_after(1);
	assert_int_equal(t_stop, 500);
	/* 100 -> 0 in one command, no intermediate ramp steps. */
	assert_int_equal(hal_fake_wheel_last().t_ms, 500);
}

static void test_watchdog_fault_once_and_status(void **state)
{
	struct khep_frame f;
	struct khep_stats st = {0};

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 10, 10);
	fwh_step(&h);
	fwh_run(&h, 5000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0 + 1);
	fwh_run(&h, 40, 10);
	assert_true(last_status() & KHEP_STATUS_WATCHDOG);
	(void)fwh_request(&h, KHEP_REQUEST_STATS);
	fwh_step(&h);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_STATS, &f, 1), 1);
	assert_int_equal(khep_stats_unpack(&st, f.payload, f.len), 0);
	assert_int_equal(st.watchdog_trips, 1);
}

static void test_watchdog_cleared_by_next_frame_and_rearmed(void **state)
{
	struct khep_frame f;
	struct khep_fault fault = {0};
	uint32_t t_ping;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 10, 10);
	fwh_run(&h, 600, 1);
	assert_true(h.fw.watchdog_tripped);
	fwh_skip_all(&h);
	(void)ping(7);
	t_ping = hal_millis();
	fwh_step(&h);
	fwh_run(&h, 40, 1);
	assert_false(last_status() & KHEP_STATUS_WATCHDOG);
	/* Cleared, but the wheels stay stopped until a new SET_SPEED. */
	assert_int_equal(hal_fake_wheel_last().left, 0);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_FAULT, &f, 1), 1);
	assert_int_equal(khep_fault_unpack(&fault, f.payload, f.len), 0);
	assert_int_equal(fault.count, 2);
	assert_true(fault.t_ms - t_ping >= 500 && fault.t_ms - t_ping < 510);
	/* A SET_SPEED after a trip clears it and drives again. */
	(void)fwh_set_speed(&h, 16, 16);
	fwh_run(&h, 30, 1);
	assert_false(h.fw.watchdog_tripped);
	assert_int_equal(hal_fake_wheel_last().left, 16);
}

static void test_watchdog_fed_by_regular_frames(void **state)
{
	int i;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 20, 20);
	for (i = 0; i < 20; i++) {
		fwh_run(&h, 490, 7);
		(void)ping((uint32_t)i);
	}
	fwh_step(&h);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0);
	assert_int_equal(hal_fake_wheel_last().left, 20);
}

/* Frames with a robot-to-host id (an echo of our own) and bad CRCs do not feed it. */
static void test_watchdog_not_fed_by_echo_or_garbage(void **state)
{
	uint8_t frame[KHEP_MAX_FRAME];
	uint8_t payload[KHEP_TELEMETRY_LEN] = {0};
	int n;
	int i;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 20, 20);
	fwh_step(&h);
	for (i = 0; i < 10; i++) {
		fwh_run(&h, 100, 1);
		n = khep_frame_encode(frame, sizeof(frame), KHEP_MSG_TELEMETRY, (uint8_t)i, payload,
		                      KHEP_TELEMETRY_LEN);
		assert_true(n > 0);
		fwh_send_raw(frame, (size_t)n);
		frame[5] ^= 0x40; /* and a corrupted copy */
		fwh_send_raw(frame, (size_t)n);
	}
	fwh_step(&h);
	assert_int_equal(first_stop_after(1), 500);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 1);
}

static void test_watchdog_settable_and_disabled(void **state)
{
	uint32_t t_rx;

	(void)state;
	fwh_boot(&h, 0);
	set_watchdog(100);
	(void)fwh_set_speed(&h, 20, 20);
	t_rx = hal_millis();
	fwh_step(&h);
	fwh_run(&h, 300, 1);
	assert_int_equal(first_stop_after(t_rx + 1) - t_rx, 100);

	fwh_boot(&h, 0);
	set_watchdog(0xFFFF);
	(void)fwh_set_speed(&h, 20, 20);
	fwh_run(&h, 20000, 10);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0);
	assert_int_equal(hal_fake_wheel_last().left, 20);
}

/* hal_millis() wraps from 0xFFFFFFFF to 0 between the frame and the trip. */
static void test_watchdog_across_time_wrap(void **state)
{
	uint32_t t_rx;

	(void)state;
	fwh_boot(&h, 0xFFFFFF00u);
	(void)fwh_set_speed(&h, 30, 30);
	t_rx = hal_millis();
	fwh_step(&h);
	fwh_run(&h, 1000, 1);
	assert_int_equal((uint32_t)(first_stop_after(t_rx + 1) - t_rx), 500);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 1);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_watchdog_not_armed_before_first_host_frame),
	        cmocka_unit_test(test_watchdog_latency_every_phase),
	        cmocka_unit_test(test_watchdog_stops_without_ramp),
	        cmocka_unit_test(test_watchdog_fault_once_and_status),
	        cmocka_unit_test(test_watchdog_cleared_by_next_frame_and_rearmed),
	        cmocka_unit_test(test_watchdog_fed_by_regular_frames),
	        cmocka_unit_test(test_watchdog_not_fed_by_echo_or_garbage),
	        cmocka_unit_test(test_watchdog_settable_and_disabled),
	        cmocka_unit_test(test_watchdog_across_time_wrap),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
