/*
 * Command dispatch: every host-to-robot message, its answer (ACK / NACK with
 * the reason / PONG / the requested frames), its effect, and malformed,
 * misdirected, unknown and out-of-range input.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fw_harness.h"
#include "fw_internal.h"

static struct fwh h;

/* Booted at 5 s; AMBIENT streaming off, so every AMBIENT is an answer. */
static int setup(void **state)
{
	(void)state;
	fwh_boot(&h, 5000);
	(void)fwh_set_stream(&h, 20, KHEP_STREAM_TELEMETRY, 0);
	fwh_step(&h);
	fwh_skip_all(&h);
	return 0;
}

/* Send, process at the same fake time, and decode the answer frames. */
static size_t exchange(uint8_t id, const uint8_t *payload, uint8_t len, uint8_t *seq,
                       struct khep_frame *out, size_t cap)
{
	size_t n = 0;
	struct khep_frame f;

	*seq = fwh_send(&h, id, payload, len);
	fwh_step(&h);
	while (fwh_next(&h, &f, NULL)) {
		/* The stream keeps running; answers are what is not stream. */
		if (f.id == KHEP_MSG_TELEMETRY) {
			continue;
		}
		if (n < cap) {
			out[n] = f;
		}
		n++;
	}
	return n;
}

static void assert_ack(const struct khep_frame *f, uint8_t id, uint8_t seq)
{
	struct khep_ack a = {0};

	assert_int_equal(f->id, KHEP_MSG_ACK);
	assert_int_equal(khep_ack_unpack(&a, f->payload, f->len), 0);
	assert_int_equal(a.id, id);
	assert_int_equal(a.seq, seq);
}

static void assert_nack(const struct khep_frame *f, uint8_t id, uint8_t seq, uint8_t reason)
{
	struct khep_nack n = {0};

	assert_int_equal(f->id, KHEP_MSG_NACK);
	assert_int_equal(khep_nack_unpack(&n, f->payload, f->len), 0);
	assert_int_equal(n.id, id);
	assert_int_equal(n.seq, seq);
	assert_int_equal(n.reason, reason);
}

/* Exactly one answer, an ACK for it. */
static void expect_ack(uint8_t id, const uint8_t *payload, uint8_t len)
{
	struct khep_frame out[4];
	uint8_t seq;

	assert_int_equal(exchange(id, payload, len, &seq, out, 4), 1);
	assert_ack(&out[0], id, seq);
}

static void expect_nack(uint8_t id, const uint8_t *payload, uint8_t len, uint8_t reason)
{
	struct khep_frame out[4];
	uint8_t seq;

	assert_int_equal(exchange(id, payload, len, &seq, out, 4), 1);
	assert_nack(&out[0], id, seq, reason);
}

static struct khep_info request_info(void)
{
	struct khep_frame out[4];
	struct khep_request r = {KHEP_REQUEST_INFO};
	struct khep_info info = {0};
	uint8_t buf[KHEP_REQUEST_LEN];
	uint8_t seq;

	assert_int_equal(
	        exchange(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), &seq, out, 4),
	        2);
	assert_int_equal(out[0].id, KHEP_MSG_INFO);
	assert_int_equal(khep_info_unpack(&info, out[0].payload, out[0].len), 0);
	assert_ack(&out[1], KHEP_MSG_REQUEST, seq);
	return info;
}

/* A frame with any length and a correct CRC for the id's seed. */
static size_t raw_frame(uint8_t *out, uint8_t id, uint8_t seq, const uint8_t *payload, uint8_t len,
                        uint8_t seed)
{
	uint16_t crc;

	out[0] = KHEP_SOF;
	out[1] = len;
	out[2] = seq;
	out[3] = id;
	memcpy(out + 4, payload, len);
	crc = khep_crc16(KHEP_CRC16_INIT, out + 1, (size_t)len + 3);
	crc = khep_crc16_byte(crc, seed);
	out[4 + len] = (uint8_t)crc;
	out[5 + len] = (uint8_t)(crc >> 8);
	return (size_t)len + KHEP_FRAME_OVERHEAD;
}

static struct khep_stats request_stats(void)
{
	struct khep_frame out[4];
	struct khep_request r = {KHEP_REQUEST_STATS};
	struct khep_stats st = {0};
	uint8_t buf[KHEP_REQUEST_LEN];
	uint8_t seq;

	assert_int_equal(
	        exchange(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), &seq, out, 4),
	        2);
	assert_int_equal(out[0].id, KHEP_MSG_STATS);
	assert_int_equal(khep_stats_unpack(&st, out[0].payload, out[0].len), 0);
	return st;
}

static void test_boot_sends_hello_then_info(void **state)
{
	struct khep_frame f[2];
	struct khep_hello hello = {0};
	struct khep_info info = {0};

	(void)state;
	fwh_boot(&h, 123);
	assert_true(fwh_collect(&h, 0, f, 2) >= 2);
	assert_int_equal(f[0].id, KHEP_MSG_HELLO);
	assert_int_equal(f[0].seq, 0);
	assert_int_equal(khep_hello_unpack(&hello, f[0].payload, f[0].len), 0);
	assert_int_equal(hello.proto_version, KHEP_PROTO_VERSION);
	assert_int_equal(hello.fw_version, KHEP_FW_VERSION);
	assert_int_equal(hello.schema_hash, KHEP_SCHEMA_HASH);
	assert_int_equal(hello.board, KHEP_BOARD_FAKE);
	assert_int_equal(hello.boot_reason, KHEP_BOOT_POWER_ON);
	assert_int_equal(f[1].id, KHEP_MSG_INFO);
	assert_int_equal(f[1].seq, 1);
	assert_int_equal(khep_info_unpack(&info, f[1].payload, f[1].len), 0);
	assert_int_equal(info.wheel_base_um, KHEP_WHEEL_BASE_UM);
	assert_int_equal(info.pulse_nm, KHEP_PULSE_NM);
	assert_int_equal(info.watchdog_ms, 500);
	assert_int_equal(info.speed_max, 127);
	assert_int_equal(info.accel_max, KHEP_ACCEL_MAX);
	assert_int_equal(info.period_ms, 20);
	assert_int_equal(info.stream_flags, KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT);
	assert_int_equal(info.ambient_every, 5);
	assert_int_equal(info.tick_ms, 10);
	assert_int_equal(info.ir_count, 8);
	/* The wheels were told to stand still at boot. */
	assert_int_equal(hal_fake_wheel_count(), 1);
	assert_int_equal(hal_fake_wheel_last().left, 0);
}

static void test_request_hello_info_ambient_stats(void **state)
{
	struct khep_frame out[4];
	struct khep_request r;
	struct khep_hello hello = {0};
	struct khep_ambient amb = {0};
	uint16_t light[KHEP_IR_COUNT] = {500, 480, 450, 400, 300, 250, 100, 75};
	uint8_t buf[KHEP_REQUEST_LEN];
	uint8_t seq;
	unsigned i;

	(void)state;
	r.what = KHEP_REQUEST_HELLO;
	assert_int_equal(
	        exchange(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), &seq, out, 4),
	        3);
	assert_int_equal(out[0].id, KHEP_MSG_HELLO);
	assert_int_equal(khep_hello_unpack(&hello, out[0].payload, out[0].len), 0);
	assert_int_equal(hello.boot_reason, KHEP_BOOT_REQUEST);
	assert_int_equal(out[1].id, KHEP_MSG_INFO);
	assert_ack(&out[2], KHEP_MSG_REQUEST, seq);

	(void)request_info();

	hal_fake_set_ambient(light);
	r.what = KHEP_REQUEST_AMBIENT;
	assert_int_equal(
	        exchange(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), &seq, out, 4),
	        2);
	assert_int_equal(out[0].id, KHEP_MSG_AMBIENT);
	assert_int_equal(khep_ambient_unpack(&amb, out[0].payload, out[0].len), 0);
	assert_int_equal(amb.t_ms, 5000);
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		assert_int_equal(amb.ambient[i], light[i]);
	}
	assert_ack(&out[1], KHEP_MSG_REQUEST, seq);

	(void)request_stats();

	r.what = 4;
	expect_nack(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), KHEP_NACK_RANGE);
	r.what = 0xFF;
	expect_nack(KHEP_MSG_REQUEST, buf, (uint8_t)khep_request_pack(&r, buf), KHEP_NACK_RANGE);
}

static void test_set_speed_acks_and_clamps(void **state)
{
	struct khep_set_speed m;
	uint8_t buf[KHEP_SET_SPEED_LEN];

	(void)state;
	m.left = 30;
	m.right = -30;
	expect_ack(KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf));
	assert_int_equal(h.fw.wheels.target_left, 30);
	assert_int_equal(h.fw.wheels.target_right, -30);
	assert_false(fw_status(&h.fw) & KHEP_STATUS_CLAMPED);
	assert_true(fw_status(&h.fw) & KHEP_STATUS_MOVING);

	m.left = 32767;
	m.right = -32768;
	expect_ack(KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf));
	assert_int_equal(h.fw.wheels.target_left, 127);
	assert_int_equal(h.fw.wheels.target_right, -127);
	assert_true(fw_status(&h.fw) & KHEP_STATUS_CLAMPED);

	m.left = 127;
	m.right = -128;
	expect_ack(KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf));
	assert_int_equal(h.fw.wheels.target_right, -127);
	assert_true(fw_status(&h.fw) & KHEP_STATUS_CLAMPED);

	/* The flag describes the last SET_SPEED only. */
	m.left = 127;
	m.right = -127;
	expect_ack(KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf));
	assert_false(fw_status(&h.fw) & KHEP_STATUS_CLAMPED);
}

static void test_stop_is_immediate(void **state)
{
	struct khep_stop s = {KHEP_STOP_EMERGENCY};
	uint8_t buf[KHEP_STOP_LEN];
	struct hal_fake_wheel_cmd w;
	uint32_t t;

	(void)state;
	(void)fwh_set_speed(&h, 100, 100);
	fwh_run(&h, 300, 1);
	assert_int_equal(hal_fake_wheel_last().left, 100);
	fwh_skip_all(&h);
	t = hal_millis() + 3; /* between two ticks */
	fwh_run(&h, 3, 1);
	expect_ack(KHEP_MSG_STOP, buf, (uint8_t)khep_stop_pack(&s, buf));
	w = hal_fake_wheel_last();
	assert_int_equal(w.t_ms, t);
	assert_int_equal(w.left, 0);
	assert_int_equal(w.right, 0);
	assert_false(fw_status(&h.fw) & (KHEP_STATUS_MOVING | KHEP_STATUS_RAMPING));
	/* Any reason code stops. */
	s.reason = 0xEE;
	expect_ack(KHEP_MSG_STOP, buf, (uint8_t)khep_stop_pack(&s, buf));
}

static void test_reset_odometry_sets_pose(void **state)
{
	struct khep_reset_odometry m = {-1234567, 7654321, 0xC000};
	uint8_t buf[KHEP_RESET_ODOMETRY_LEN];
	struct khep_frame f;
	struct khep_telemetry t = {0};

	(void)state;
	expect_ack(KHEP_MSG_RESET_ODOMETRY, buf, (uint8_t)khep_reset_odometry_pack(&m, buf));
	fwh_run(&h, 20, 10);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_TELEMETRY, &f, 1), 1);
	assert_int_equal(khep_telemetry_unpack(&t, f.payload, f.len), 0);
	assert_int_equal(t.x_um, -1234567);
	assert_int_equal(t.y_um, 7654321);
	assert_int_equal(t.heading, 0xC000);
}

static void test_set_stream_ranges(void **state)
{
	static const uint16_t bad_periods[] = {5, 9, 15, 1001, 1010, 0xFFFF};
	struct khep_set_stream m = {50, KHEP_STREAM_TELEMETRY, 0};
	uint8_t buf[KHEP_SET_STREAM_LEN];
	struct khep_info info;
	unsigned i;

	(void)state;
	for (i = 0; i < sizeof(bad_periods) / sizeof(bad_periods[0]); i++) {
		m.period_ms = bad_periods[i];
		expect_nack(KHEP_MSG_SET_STREAM, buf, (uint8_t)khep_set_stream_pack(&m, buf),
		            KHEP_NACK_RANGE);
	}
	m.period_ms = 50;
	m.flags = 0x04;
	expect_nack(KHEP_MSG_SET_STREAM, buf, (uint8_t)khep_set_stream_pack(&m, buf),
	            KHEP_NACK_RANGE);
	/* Nothing of a refused command was applied. */
	info = request_info();
	assert_int_equal(info.period_ms, 20);
	assert_int_equal(info.stream_flags, KHEP_STREAM_TELEMETRY);
	assert_int_equal(info.ambient_every, 0);

	static const uint16_t good_periods[] = {0, 10, 20, 990, 1000};
	for (i = 0; i < sizeof(good_periods) / sizeof(good_periods[0]); i++) {
		m.period_ms = good_periods[i];
		m.flags = KHEP_STREAM_TELEMETRY;
		m.ambient_every = (uint8_t)i;
		expect_ack(KHEP_MSG_SET_STREAM, buf, (uint8_t)khep_set_stream_pack(&m, buf));
		info = request_info();
		assert_int_equal(info.period_ms, good_periods[i]);
		assert_int_equal(info.stream_flags, KHEP_STREAM_TELEMETRY);
		assert_int_equal(info.ambient_every, i);
	}
}

static void test_ping_answers_pong_without_ack(void **state)
{
	struct khep_ping p = {0xDEADBEEFu};
	struct khep_pong pong = {0};
	uint8_t buf[KHEP_PING_LEN];
	struct khep_frame out[4];
	uint8_t seq;

	(void)state;
	fwh_run(&h, 7, 1);
	assert_int_equal(
	        exchange(KHEP_MSG_PING, buf, (uint8_t)khep_ping_pack(&p, buf), &seq, out, 4), 1);
	assert_int_equal(out[0].id, KHEP_MSG_PONG);
	assert_int_equal(khep_pong_unpack(&pong, out[0].payload, out[0].len), 0);
	assert_int_equal(pong.token, 0xDEADBEEFu);
	assert_int_equal(pong.t_ms, 5007);
}

static void test_led_actions_and_ranges(void **state)
{
	struct khep_led m;
	uint8_t buf[KHEP_LED_LEN];

	(void)state;
	m.led = 1;
	m.action = KHEP_LED_ON;
	expect_ack(KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf));
	assert_true(hal_fake_led_state(1));
	assert_false(hal_fake_led_state(0));
	m.led = 0;
	m.action = KHEP_LED_TOGGLE;
	expect_ack(KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf));
	assert_true(hal_fake_led_state(0));
	m.led = 1;
	m.action = KHEP_LED_OFF;
	expect_ack(KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf));
	assert_false(hal_fake_led_state(1));
	assert_int_equal(hal_fake_led_count(), 3);

	m.led = 2;
	m.action = KHEP_LED_ON;
	expect_nack(KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf), KHEP_NACK_RANGE);
	m.led = 0;
	m.action = 3;
	expect_nack(KHEP_MSG_LED, buf, (uint8_t)khep_led_pack(&m, buf), KHEP_NACK_RANGE);
	/* Refused before reaching the board. */
	assert_int_equal(hal_fake_led_count(), 3);
}

static void set_config(struct khep_set_config m, uint8_t want_nack)
{
	uint8_t buf[KHEP_SET_CONFIG_LEN];
	uint8_t len = (uint8_t)khep_set_config_pack(&m, buf);

	if (want_nack) {
		expect_nack(KHEP_MSG_SET_CONFIG, buf, len, want_nack);
	} else {
		expect_ack(KHEP_MSG_SET_CONFIG, buf, len);
	}
}

static void test_set_config_ranges_and_keep(void **state)
{
	static const struct khep_set_config bad[] = {
	        {39999, 0, 0, 0, 0},
	        {70001, 0, 0, 0, 0},
	        {0, 49999, 0, 0, 0},
	        {0, 120001, 0, 0, 0},
	        {0, 0, 49, 0, 0},
	        {0, 0, 10001, 0, 0},
	        {0, 0, 0xFFFE, 0, 0},
	        {0, 0, 0, 128, 0},
	        {0, 0, 0, 0, 256},
	        /* one good field does not carry a bad one */
	        {53000, 80000, 500, 100, 1000},
	};
	struct khep_set_config all = {40000, 120000, 50, 1, 255};
	struct khep_set_config keep = {0, 0, 0, 0, 0};
	struct khep_info info;
	unsigned i;

	(void)state;
	for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		set_config(bad[i], KHEP_NACK_RANGE);
	}
	info = request_info();
	assert_int_equal(info.wheel_base_um, KHEP_WHEEL_BASE_UM);
	assert_int_equal(info.pulse_nm, KHEP_PULSE_NM);
	assert_int_equal(info.watchdog_ms, 500);
	assert_int_equal(info.speed_max, 127);
	assert_int_equal(info.accel_max, KHEP_ACCEL_MAX);

	set_config(all, 0);
	info = request_info();
	assert_int_equal(info.wheel_base_um, 40000);
	assert_int_equal(info.pulse_nm, 120000);
	assert_int_equal(info.watchdog_ms, 50);
	assert_int_equal(info.speed_max, 1);
	assert_int_equal(info.accel_max, 255);

	set_config(keep, 0);
	info = request_info();
	assert_int_equal(info.wheel_base_um, 40000);
	assert_int_equal(info.speed_max, 1);

	all.wheel_base_um = 70000;
	all.pulse_nm = 50000;
	all.watchdog_ms = 0xFFFF;
	all.speed_max = 127;
	all.accel_max = 1;
	set_config(all, 0);
	info = request_info();
	assert_int_equal(info.wheel_base_um, 70000);
	assert_int_equal(info.pulse_nm, 50000);
	assert_int_equal(info.watchdog_ms, 0); /* INFO: 0 = disabled */
	assert_int_equal(info.accel_max, 1);
	keep.watchdog_ms = 10000;
	set_config(keep, 0);
	assert_int_equal(request_info().watchdog_ms, 10000);
}

static void test_set_config_lower_speed_max_reclamps(void **state)
{
	struct khep_set_config c = {0, 0, 0, 40, 0};

	(void)state;
	(void)fwh_set_speed(&h, 100, -90);
	fwh_run(&h, 300, 1);
	fwh_skip_all(&h);
	set_config(c, 0);
	assert_int_equal(h.fw.wheels.target_left, 40);
	assert_int_equal(h.fw.wheels.target_right, -40);
	assert_true(fw_status(&h.fw) & KHEP_STATUS_CLAMPED);
	fwh_run(&h, 200, 1);
	assert_int_equal(hal_fake_wheel_last().left, 40);
	assert_int_equal(hal_fake_wheel_last().right, -40);
}

static void test_self_test_reports_lines_then_done_then_ack(void **state)
{
	struct khep_self_test m = {0};
	uint8_t buf[KHEP_SELF_TEST_LEN];
	struct khep_frame out[16];
	struct khep_ktest k = {0};
	uint8_t seq;
	unsigned i;

	(void)state;
	hal_fake_set_self_test_lines(5);
	assert_int_equal(exchange(KHEP_MSG_SELF_TEST, buf, (uint8_t)khep_self_test_pack(&m, buf),
	                          &seq, out, 16),
	                 7);
	for (i = 0; i < 5; i++) {
		assert_int_equal(out[i].id, KHEP_MSG_KTEST);
		assert_int_equal(khep_ktest_unpack(&k, out[i].payload, out[i].len), 0);
		assert_int_equal(k.fn_code, 0x10 + i);
		assert_int_equal(k.trap, i % 2 ? 6 : 0);
		assert_int_equal(k.status, i == 4 ? KHEP_KTEST_SKIPPED : KHEP_KTEST_OK);
	}
	assert_int_equal(khep_ktest_unpack(&k, out[5].payload, out[5].len), 0);
	assert_int_equal(k.status, KHEP_KTEST_DONE);
	assert_int_equal(k.trap, 0xFF);
	assert_int_equal(k.result, 5);
	assert_ack(&out[6], KHEP_MSG_SELF_TEST, seq);

	m.flags = 1;
	assert_int_equal(exchange(KHEP_MSG_SELF_TEST, buf, (uint8_t)khep_self_test_pack(&m, buf),
	                          &seq, out, 16),
	                 7);
	assert_int_equal(khep_ktest_unpack(&k, out[4].payload, out[4].len), 0);
	assert_int_equal(k.status, KHEP_KTEST_OK);

	m.flags = 0x08; /* bits above KHEP_SELF_TEST_ALL are reserved */
	expect_nack(KHEP_MSG_SELF_TEST, buf, (uint8_t)khep_self_test_pack(&m, buf),
	            KHEP_NACK_RANGE);
	assert_int_equal(hal_fake_self_test_calls(), 2);
}

/* A long self-test over a slow link still delivers every line. */
static void test_self_test_drains_ring_between_lines(void **state)
{
	struct khep_self_test m = {0};
	uint8_t buf[KHEP_SELF_TEST_LEN];
	struct khep_frame out[80];
	uint8_t seq;

	(void)state;
	hal_fake_set_self_test_lines(64);
	assert_int_equal(exchange(KHEP_MSG_SELF_TEST, buf, (uint8_t)khep_self_test_pack(&m, buf),
	                          &seq, out, 80),
	                 66);
	assert_int_equal(h.fw.stats.tx_drops, 0);
	assert_ack(&out[65], KHEP_MSG_SELF_TEST, seq);
}

static void test_robot_to_host_ids_are_unsupported(void **state)
{
	static const uint8_t ids[] = {KHEP_MSG_HELLO,     KHEP_MSG_INFO,   KHEP_MSG_PONG,
	                              KHEP_MSG_ACK,       KHEP_MSG_NACK,   KHEP_MSG_FAULT,
	                              KHEP_MSG_TEXT,      KHEP_MSG_KTEST,  KHEP_MSG_STATS,
	                              KHEP_MSG_TELEMETRY, KHEP_MSG_AMBIENT};
	uint8_t payload[KHEP_MAX_PAYLOAD] = {0};
	unsigned i;

	(void)state;
	for (i = 0; i < sizeof(ids) / sizeof(ids[0]); i++) {
		uint8_t len = (uint8_t)(ids[i] == KHEP_MSG_TEXT ? 5 : 0);

		switch (ids[i]) {
		case KHEP_MSG_HELLO:
			len = KHEP_HELLO_LEN;
			break;
		case KHEP_MSG_INFO:
			len = KHEP_INFO_LEN;
			break;
		case KHEP_MSG_PONG:
			len = KHEP_PONG_LEN;
			break;
		case KHEP_MSG_ACK:
			len = KHEP_ACK_LEN;
			break;
		case KHEP_MSG_NACK:
			len = KHEP_NACK_LEN;
			break;
		case KHEP_MSG_FAULT:
			len = KHEP_FAULT_LEN;
			break;
		case KHEP_MSG_KTEST:
			len = KHEP_KTEST_LEN;
			break;
		case KHEP_MSG_STATS:
			len = KHEP_STATS_LEN;
			break;
		case KHEP_MSG_TELEMETRY:
			len = KHEP_TELEMETRY_LEN;
			break;
		case KHEP_MSG_AMBIENT:
			len = KHEP_AMBIENT_LEN;
			break;
		default:
			break;
		}
		expect_nack(ids[i], payload, len, KHEP_NACK_UNSUPPORTED);
	}
}

/* Bytes the parser rejects get no answer and are counted in STATS. */
static void test_malformed_frames_are_counted_not_answered(void **state)
{
	uint8_t frame[KHEP_MAX_FRAME + 8];
	uint8_t payload[KHEP_MAX_PAYLOAD] = {1, 2, 3, 4, 5};
	struct khep_frame f;
	struct khep_stats st;
	size_t n;

	(void)state;
	/* SET_SPEED with 3 payload bytes, CRC right for its seed. */
	n = raw_frame(frame, KHEP_MSG_SET_SPEED, 40, payload, 3, KHEP_SET_SPEED_SEED);
	fwh_send_raw(frame, n);
	/* An id not in the table. */
	n = raw_frame(frame, 0x3F, 41, payload, 1, 0x00);
	fwh_send_raw(frame, n);
	/* A length above KHEP_MAX_PAYLOAD. */
	frame[0] = KHEP_SOF;
	frame[1] = 65;
	fwh_send_raw(frame, 2);
	/* A valid SET_SPEED with one bit flipped. */
	n = raw_frame(frame, KHEP_MSG_SET_SPEED, 42, payload, 4, KHEP_SET_SPEED_SEED);
	frame[5] ^= 0x01;
	fwh_send_raw(frame, n);
	/* Noise. */
	fwh_send_raw((const uint8_t *)"\x00\x55\x13garbage", 10);
	fwh_step(&h);
	while (fwh_next(&h, &f, NULL)) {
		assert_int_equal(f.id, KHEP_MSG_TELEMETRY);
	}
	assert_int_equal(h.fw.wheels.target_left, 0);
	st = request_stats();
	assert_int_equal(st.rx_bad_len, 2);
	assert_int_equal(st.rx_unknown_id, 1);
	assert_int_equal(st.rx_bad_crc, 1);
	assert_true(st.rx_skipped >= 10);
	assert_int_equal(st.rx_ok, 2); /* SET_STREAM of setup() and the REQUEST */
	/* Garbage does not feed the watchdog: it was never armed. */
	assert_false(h.fw.watchdog_tripped);
}

/* A valid frame right after a truncated one is still found (rescan). */
static void test_frame_after_truncated_frame_is_answered(void **state)
{
	uint8_t frame[KHEP_MAX_FRAME];
	struct khep_frame out[4];
	struct khep_set_speed m = {12, 13};
	uint8_t buf[KHEP_SET_SPEED_LEN];
	uint8_t seq;
	size_t n;

	(void)state;
	n = raw_frame(frame, KHEP_MSG_PING, 9, (const uint8_t *)"abcd", 4, KHEP_PING_SEED);
	fwh_send_raw(frame, n - 3);
	assert_int_equal(exchange(KHEP_MSG_SET_SPEED, buf, (uint8_t)khep_set_speed_pack(&m, buf),
	                          &seq, out, 4),
	                 1);
	assert_ack(&out[0], KHEP_MSG_SET_SPEED, seq);
	assert_int_equal(h.fw.wheels.target_left, 12);
}

/* Input split across steps and a flood longer than one step's budget. */
static void test_rx_split_and_flood(void **state)
{
	uint8_t frame[KHEP_MAX_FRAME];
	struct khep_ping p = {77};
	uint8_t buf[KHEP_PING_LEN];
	int n;
	int i;
	size_t pongs;

	(void)state;
	(void)khep_ping_pack(&p, buf);
	n = khep_frame_encode(frame, sizeof(frame), KHEP_MSG_PING, 1, buf, KHEP_PING_LEN);
	assert_true(n > 0);
	for (i = 0; i < n; i++) {
		fwh_send_raw(&frame[i], 1);
		fwh_run(&h, 1, 1);
	}
	assert_int_equal(fwh_count(&h, KHEP_MSG_PONG), 1);
	for (i = 0; i < 100; i++) {
		(void)fwh_send(&h, KHEP_MSG_PING, buf, KHEP_PING_LEN);
	}
	fwh_step(&h);
	pongs = fwh_count(&h, KHEP_MSG_PONG);
	assert_true(pongs > 0 && pongs < 100); /* FW_RX_MAX_PER_STEP bounds a step */
	fwh_run(&h, 10, 1);
	assert_int_equal(pongs + fwh_count(&h, KHEP_MSG_PONG), 100);
	assert_int_equal(hal_fake_rx_pending(), 0);
}

/* The parser cannot deliver a wrong length, but the dispatcher checks anyway. */
static void test_dispatch_wrong_length_is_bad_len(void **state)
{
	static const uint8_t ids[] = {
	        KHEP_MSG_REQUEST,    KHEP_MSG_SET_SPEED, KHEP_MSG_STOP, KHEP_MSG_RESET_ODOMETRY,
	        KHEP_MSG_SET_STREAM, KHEP_MSG_PING,      KHEP_MSG_LED,  KHEP_MSG_SET_CONFIG,
	        KHEP_MSG_SELF_TEST};
	struct khep_frame f;
	struct khep_frame ans;
	unsigned i;

	(void)state;
	memset(&f, 0, sizeof(f));
	for (i = 0; i < sizeof(ids) / sizeof(ids[0]); i++) {
		f.id = ids[i];
		f.seq = (uint8_t)(100 + i);
		f.len = 15; /* no host-to-robot message has 15 bytes */
		fw_dispatch(&h.fw, &f);
		fw_tx_drain(&h.fw);
		assert_true(fwh_next(&h, &ans, NULL));
		assert_nack(&ans, ids[i], f.seq, KHEP_NACK_BAD_LEN);
	}
	assert_int_equal(hal_fake_self_test_calls(), 0);
}

/* Answers carry consecutive robot seqs; host seqs are echoed. */
static void test_robot_seq_is_consecutive(void **state)
{
	struct khep_frame f;
	uint8_t expect;
	bool first = true;
	int i;

	(void)state;
	for (i = 0; i < 300; i++) {
		(void)fwh_set_speed(&h, 1, 1);
		fwh_run(&h, 3, 1);
	}
	while (fwh_next(&h, &f, NULL)) {
		if (!first) {
			assert_int_equal(f.seq, expect);
		}
		first = false;
		expect = (uint8_t)(f.seq + 1);
	}
	assert_false(first);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_boot_sends_hello_then_info),
	        cmocka_unit_test_setup(test_request_hello_info_ambient_stats, setup),
	        cmocka_unit_test_setup(test_set_speed_acks_and_clamps, setup),
	        cmocka_unit_test_setup(test_stop_is_immediate, setup),
	        cmocka_unit_test_setup(test_reset_odometry_sets_pose, setup),
	        cmocka_unit_test_setup(test_set_stream_ranges, setup),
	        cmocka_unit_test_setup(test_ping_answers_pong_without_ack, setup),
	        cmocka_unit_test_setup(test_led_actions_and_ranges, setup),
	        cmocka_unit_test_setup(test_set_config_ranges_and_keep, setup),
	        cmocka_unit_test_setup(test_set_config_lower_speed_max_reclamps, setup),
	        cmocka_unit_test_setup(test_self_test_reports_lines_then_done_then_ack, setup),
	        cmocka_unit_test_setup(test_self_test_drains_ring_between_lines, setup),
	        cmocka_unit_test_setup(test_robot_to_host_ids_are_unsupported, setup),
	        cmocka_unit_test_setup(test_malformed_frames_are_counted_not_answered, setup),
	        cmocka_unit_test_setup(test_frame_after_truncated_frame_is_answered, setup),
	        cmocka_unit_test_setup(test_rx_split_and_flood, setup),
	        cmocka_unit_test_setup(test_dispatch_wrong_length_is_bad_len, setup),
	        cmocka_unit_test_setup(test_robot_seq_is_consecutive, setup),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
