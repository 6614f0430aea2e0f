/*
 * Telemetry stream: period, content flags, ambient cadence, IR sampling
 * rate, status bits, and the TX ring: whole-frame drops counted, never a
 * torn frame, partial serial writes.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "fw_harness.h"

static struct fwh h;
static struct khep_frame frames[FWH_MAX_FRAMES];

static struct khep_telemetry telem(const struct khep_frame *f)
{
	struct khep_telemetry t = {0};

	assert_int_equal(f->id, KHEP_MSG_TELEMETRY);
	assert_int_equal(khep_telemetry_unpack(&t, f->payload, f->len), 0);
	return t;
}

/* Decode everything; no byte of the stream may be rejected. */
static size_t all_frames(void)
{
	size_t n = 0;
	unsigned bad = 0;

	while (n < FWH_MAX_FRAMES && fwh_next(&h, &frames[n], &bad)) {
		n++;
	}
	assert_int_equal(bad, 0);
	return n;
}

static size_t only(uint8_t id, size_t n, struct khep_frame *out)
{
	size_t i;
	size_t k = 0;

	for (i = 0; i < n; i++) {
		if (frames[i].id == id) {
			out[k++] = frames[i];
		}
	}
	return k;
}

static void test_default_period_is_20_ms(void **state)
{
	static struct khep_frame t[FWH_MAX_FRAMES];
	size_t n;
	size_t i;

	(void)state;
	fwh_boot(&h, 1000);
	fwh_run(&h, 1000, 1);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_int_equal(n, 51); /* 1000, 1020, ..., 2000 */
	for (i = 0; i < n; i++) {
		assert_int_equal(telem(&t[i]).t_ms, 1000 + 20 * i);
	}
}

static void check_period(uint16_t period_ms, uint32_t run_ms, size_t want)
{
	static struct khep_frame t[FWH_MAX_FRAMES];
	uint32_t t0;
	size_t n;
	size_t i;

	fwh_boot(&h, 0);
	fwh_run(&h, 5, 1);
	fwh_skip_all(&h);
	(void)fwh_set_stream(&h, period_ms, KHEP_STREAM_TELEMETRY, 0);
	fwh_step(&h);
	fwh_run(&h, run_ms, 1);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_int_equal(n, want);
	/* The new stream starts at the next tick (10 ms), then every period. */
	t0 = 10;
	for (i = 0; i < n; i++) {
		assert_int_equal(telem(&t[i]).t_ms, t0 + period_ms * i);
	}
}

static void test_period_settable(void **state)
{
	(void)state;
	check_period(10, 1000, 100); /* 10 .. 1000 */
	check_period(50, 1000, 20);  /* 10 .. 960 */
	check_period(1000, 3000, 3); /* 10, 1010, 2010 */
	check_period(990, 2000, 3);  /* 10, 1000, 1990 */
}

static void test_stream_off(void **state)
{
	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_stream(&h, 0, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 1);
	fwh_step(&h);
	fwh_skip_all(&h);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_TELEMETRY), 0);
	assert_int_equal(fwh_count(&h, KHEP_MSG_AMBIENT), 0);

	(void)fwh_set_stream(&h, 20, 0, 5);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_TELEMETRY), 0);
	assert_int_equal(fwh_count(&h, KHEP_MSG_AMBIENT), 0);
}

/* Default: AMBIENT right after every 5th TELEMETRY, sampled then. */
static void test_ambient_every_fifth_frame(void **state)
{
	uint16_t light[KHEP_IR_COUNT] = {1, 2, 3, 4, 5, 6, 7, 8};
	size_t n;
	size_t i;
	unsigned since = 0;
	unsigned ambients = 0;
	uint32_t last_t = 0;

	(void)state;
	fwh_boot(&h, 0);
	hal_fake_set_ambient(light);
	fwh_run(&h, 2000, 1);
	n = all_frames();
	for (i = 0; i < n; i++) {
		if (frames[i].id == KHEP_MSG_TELEMETRY) {
			last_t = telem(&frames[i]).t_ms;
			since++;
		} else if (frames[i].id == KHEP_MSG_AMBIENT) {
			struct khep_ambient a = {0};

			assert_int_equal(khep_ambient_unpack(&a, frames[i].payload, frames[i].len),
			                 0);
			assert_int_equal(since, 5);
			assert_int_equal(frames[i - 1].id, KHEP_MSG_TELEMETRY);
			assert_int_equal(a.t_ms, last_t);
			assert_int_equal(a.ambient[7], 8);
			since = 0;
			ambients++;
		}
	}
	assert_int_equal(ambients, 101 / 5);
	/* The sensors are read only for these frames (10 Hz). */
	assert_int_equal(hal_fake_ambient_reads(), ambients);
}

static void test_ambient_every_settable(void **state)
{
	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_stream(&h, 20, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 1);
	fwh_step(&h);
	fwh_skip_all(&h);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_AMBIENT), 50);
	(void)fwh_set_stream(&h, 20, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT, 0);
	fwh_step(&h);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_AMBIENT), 0);
	/* AMBIENT alone: the slot clock still runs without TELEMETRY. */
	(void)fwh_set_stream(&h, 100, KHEP_STREAM_AMBIENT, 2);
	fwh_step(&h);
	fwh_run(&h, 1000, 1);
	assert_int_equal(fwh_count(&h, KHEP_MSG_AMBIENT), 5);
}

/* With TELEMETRY every 10 ms, the IR values are refreshed every 20 ms only. */
static void test_ir_sampled_every_20_ms(void **state)
{
	static struct khep_frame t[FWH_MAX_FRAMES];
	uint16_t ir[KHEP_IR_COUNT] = {0};
	unsigned reads0;
	size_t n;
	size_t i;
	uint32_t ms;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_stream(&h, 10, KHEP_STREAM_TELEMETRY, 0);
	fwh_step(&h);
	fwh_skip_all(&h);
	reads0 = hal_fake_proximity_reads();
	for (ms = 1; ms <= 400; ms++) {
		/* The fake value is the time it was set: it tells when it was read. */
		ir[0] = (uint16_t)ms;
		hal_fake_set_ir(ir);
		fwh_run(&h, 1, 1);
	}
	assert_int_equal(hal_fake_proximity_reads() - reads0, 20);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_int_equal(n, 40);
	for (i = 0; i < n; i++) {
		struct khep_telemetry x = telem(&t[i]);

		/* Sampled at the even ticks 20, 40, ...; odd ticks repeat them. */
		assert_int_equal(x.ir[0], x.t_ms - x.t_ms % 20);
	}
}

static void test_status_bits(void **state)
{
	static struct khep_frame t[FWH_MAX_FRAMES];
	size_t n;

	(void)state;
	fwh_boot(&h, 0);
	(void)fwh_set_speed(&h, 100, 100);
	fwh_step(&h);
	fwh_run(&h, 20, 10);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_true(n > 0);
	assert_int_equal(telem(&t[n - 1]).status, KHEP_STATUS_MOVING | KHEP_STATUS_RAMPING);
	fwh_run(&h, 200, 10);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_int_equal(telem(&t[n - 1]).status, KHEP_STATUS_MOVING);
	/* A failed proximity read: flagged once, the old values kept. */
	hal_fake_fail_proximity(KHEP_ETIMEOUT, 1);
	fwh_run(&h, 20, 10);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_true(telem(&t[n - 1]).status & KHEP_STATUS_SENSOR);
	fwh_run(&h, 20, 10);
	n = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_false(telem(&t[n - 1]).status & KHEP_STATUS_SENSOR);
	assert_int_equal(h.fw.stats.sensor_faults, 1);
}

/*
 * Gaps in the robot's seq numbers between consecutive decoded frames and
 * after the last one (up to the seq the core will use next).
 */
static unsigned seq_gaps(size_t n)
{
	unsigned gaps = 0;
	size_t i;

	for (i = 1; i < n; i++) {
		gaps += (uint8_t)(frames[i].seq - frames[i - 1].seq - 1u);
	}
	if (n > 0) {
		gaps += (uint8_t)(h.fw.tx_seq - frames[n - 1].seq - 1u);
	}
	return gaps;
}

/*
 * The link stalls for a second: the ring fills with whole frames, the rest
 * are dropped whole and counted; when the link returns, every byte decodes.
 */
static void test_ring_overflow_drops_whole_frames(void **state)
{
	static struct khep_frame t[FWH_MAX_FRAMES];
	struct khep_frame st_f;
	struct khep_stats st = {0};
	uint32_t drops;
	uint32_t queued;
	size_t n;
	size_t nt;

	(void)state;
	fwh_boot(&h, 0);
	fwh_skip_all(&h);
	hal_fake_set_tx_capacity(0);
	fwh_run(&h, 1000, 1);
	drops = h.fw.stats.tx_drops;
	queued = h.fw.stats.tx_frames;
	/* 2 boot frames + 51 TELEMETRY (0..1000 ms) + 10 AMBIENT; the ring holds 512 B. */
	assert_int_equal(drops + queued, 2 + 51 + 10);
	assert_true(h.fw.tx.used <= FW_TX_RING_BYTES);
	assert_true(FW_TX_RING_BYTES - h.fw.tx.used < KHEP_TELEMETRY_LEN + KHEP_FRAME_OVERHEAD);
	printf("stalled 1 s: %u frames queued (%u B of %u), %u dropped whole\n", (unsigned)queued,
	       (unsigned)h.fw.tx.used, FW_TX_RING_BYTES, (unsigned)drops);

	hal_fake_set_tx_capacity(HAL_FAKE_TX_UNLIMITED);
	fwh_run(&h, 20, 10); /* ticks 1010 and 1020 (a TELEMETRY slot) */
	n = all_frames();
	/* All queued arrived intact (HELLO, INFO, TELEMETRY(0) went out at boot). */
	assert_int_equal(n, queued - 3 + 1);
	assert_int_equal(seq_gaps(n), drops);
	nt = only(KHEP_MSG_TELEMETRY, n, t);
	/* The first TELEMETRY queued after the drops says so; the earlier ones did not. */
	assert_true(telem(&t[nt - 1]).status & KHEP_STATUS_TX_DROP);
	assert_false(telem(&t[0]).status & KHEP_STATUS_TX_DROP);
	fwh_run(&h, 20, 10);
	nt = only(KHEP_MSG_TELEMETRY, all_frames(), t);
	assert_false(telem(&t[nt - 1]).status & KHEP_STATUS_TX_DROP);

	(void)fwh_request(&h, KHEP_REQUEST_STATS);
	fwh_step(&h);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_STATS, &st_f, 1), 1);
	assert_int_equal(khep_stats_unpack(&st, st_f.payload, st_f.len), 0);
	assert_int_equal(st.tx_drops, drops);
}

/* The board takes a few bytes per call: frames are split, never torn. */
static void test_partial_writes_keep_the_rest_queued(void **state)
{
	size_t n;

	(void)state;
	fwh_boot(&h, 0);
	hal_fake_set_tx_capacity(3); /* 3000 B/s at one fw_step a ms: enough */
	fwh_run(&h, 2000, 1);
	hal_fake_set_tx_capacity(HAL_FAKE_TX_UNLIMITED);
	fwh_step(&h);
	n = all_frames();
	assert_int_equal(h.fw.stats.tx_drops, 0);
	assert_int_equal(n, 2 + 101 + 20);
	assert_int_equal(seq_gaps(n), 0);

	/* 1 B per call is 1000 B/s, under the 2560 B/s stream: drops, still whole. */
	fwh_boot(&h, 0);
	hal_fake_set_tx_capacity(1);
	fwh_run(&h, 2000, 1);
	hal_fake_set_tx_capacity(HAL_FAKE_TX_UNLIMITED);
	fwh_step(&h);
	n = all_frames();
	assert_true(h.fw.stats.tx_drops > 0);
	assert_int_equal(seq_gaps(n), h.fw.stats.tx_drops);
	assert_int_equal(n + h.fw.stats.tx_drops, 2 + 101 + 20);
	printf("1 B per write for 2 s: %zu frames delivered whole, %u dropped whole\n", n,
	       (unsigned)h.fw.stats.tx_drops);
}

/* A frame that does not fit is dropped even when a smaller one would. */
static void test_small_frame_after_drop_still_fits(void **state)
{
	size_t free_b;

	(void)state;
	fwh_boot(&h, 0);
	hal_fake_set_tx_capacity(0);
	fwh_run(&h, 1000, 1);
	free_b = FW_TX_RING_BYTES - h.fw.tx.used;
	if (free_b >= KHEP_ACK_LEN + KHEP_FRAME_OVERHEAD) {
		uint32_t drops = h.fw.stats.tx_drops;

		assert_int_equal(fw_text(&h.fw, ""), 0); /* TEXT of 0 bytes: 6 B */
		assert_int_equal(h.fw.stats.tx_drops, drops);
	}
	assert_int_equal(fw_text(&h.fw, "this line is longer than the space that is left"),
	                 KHEP_EBUSY);
}

static void test_text_helper(void **state)
{
	struct khep_frame f;
	struct khep_text t;

	(void)state;
	fwh_boot(&h, 0);
	fwh_skip_all(&h);
	assert_int_equal(fw_text(&h.fw, "hello from the core"), 0);
	assert_int_equal(fw_text(&h.fw, "0123456789012345678901234567890123456789012345678901"), 0);
	fwh_step(&h);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_TEXT, &f, 1), 2);
	assert_int_equal(khep_text_unpack(&t, f.payload, f.len), 0);
	assert_string_equal(t.text, "hello from the core");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_default_period_is_20_ms),
	        cmocka_unit_test(test_period_settable),
	        cmocka_unit_test(test_stream_off),
	        cmocka_unit_test(test_ambient_every_fifth_frame),
	        cmocka_unit_test(test_ambient_every_settable),
	        cmocka_unit_test(test_ir_sampled_every_20_ms),
	        cmocka_unit_test(test_status_bits),
	        cmocka_unit_test(test_ring_overflow_drops_whole_frames),
	        cmocka_unit_test(test_partial_writes_keep_the_rest_queued),
	        cmocka_unit_test(test_small_frame_after_drop_still_fits),
	        cmocka_unit_test(test_text_helper),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
