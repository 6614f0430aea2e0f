/*
 * Host command dispatch. Every host-to-robot frame gets exactly one answer:
 * ACK when it was carried out, NACK (with a reason) when nothing of it was,
 * PONG for PING. Answers to REQUEST and SELF_TEST come before their ACK.
 */
#include "fw_internal.h"

#include "hal.h"

/* Handler result: 0 = ACK, > 0 = NACK with this reason, FW_ANSWERED = neither. */
#define FW_ANSWERED (-1)

static int cmd_request(struct fw *fw, const struct khep_frame *f)
{
	struct khep_request m;

	if (khep_request_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	switch (m.what) {
	case KHEP_REQUEST_HELLO:
		(void)fw_send_hello(fw, KHEP_BOOT_REQUEST);
		(void)fw_send_info(fw);
		return 0;
	case KHEP_REQUEST_INFO:
		(void)fw_send_info(fw);
		return 0;
	case KHEP_REQUEST_AMBIENT:
		(void)fw_send_ambient(fw);
		return 0;
	case KHEP_REQUEST_STATS:
		(void)fw_send_stats(fw);
		return 0;
	default:
		return KHEP_NACK_RANGE;
	}
}

static int cmd_set_speed(struct fw *fw, const struct khep_frame *f)
{
	struct khep_set_speed m;
	bool clamped = false;

	if (khep_set_speed_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	fw->wheels.target_left = fw_clamp_speed(fw, m.left, &clamped);
	fw->wheels.target_right = fw_clamp_speed(fw, m.right, &clamped);
	fw->clamped = clamped;
	return 0;
}

static int cmd_stop(struct fw *fw, const struct khep_frame *f)
{
	struct khep_stop m;

	if (khep_stop_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	/* Any reason stops: the field is only for the log. */
	fw_wheels_stop(fw);
	return 0;
}

static int cmd_reset_odometry(struct fw *fw, const struct khep_frame *f)
{
	struct khep_reset_odometry m;
	struct fw_pose pose;

	if (khep_reset_odometry_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	pose.x_um = m.x_um;
	pose.y_um = m.y_um;
	pose.heading = m.heading;
	fw_odom_set_pose(&fw->odom, &pose);
	return 0;
}

static int cmd_set_stream(struct fw *fw, const struct khep_frame *f)
{
	struct khep_set_stream m;
	const uint8_t known = KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT;

	if (khep_set_stream_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	if (m.period_ms != 0 &&
	    (m.period_ms < 10 || m.period_ms > 1000 || m.period_ms % FW_TICK_MS != 0)) {
		return KHEP_NACK_RANGE;
	}
	if ((m.flags & ~known) != 0) {
		return KHEP_NACK_RANGE;
	}
	fw->cfg.period_ms = m.period_ms;
	fw->cfg.stream_flags = m.flags;
	fw->cfg.ambient_every = m.ambient_every;
	/* The new stream starts with the next tick. */
	fw->telemetry_wait = 0;
	fw->ambient_count = 0;
	return 0;
}

static int cmd_ping(struct fw *fw, const struct khep_frame *f)
{
	struct khep_ping m;

	if (khep_ping_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	(void)fw_send_pong(fw, m.token);
	return FW_ANSWERED;
}

static int cmd_led(const struct khep_frame *f)
{
	struct khep_led m;
	int err;

	if (khep_led_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	if (m.led > 1 || m.action > KHEP_LED_TOGGLE) {
		return KHEP_NACK_RANGE;
	}
	err = hal_led_set(m.led, m.action);
	if (err == KHEP_EINVAL) {
		return KHEP_NACK_RANGE;
	}
	return err == 0 ? 0 : KHEP_NACK_UNSUPPORTED;
}

/* A SET_CONFIG field is valid when it is 0 (keep) or inside [lo, hi]. */
static bool keep_or_in(uint32_t v, uint32_t lo, uint32_t hi)
{
	return v == 0 || (v >= lo && v <= hi);
}

static int cmd_set_config(struct fw *fw, const struct khep_frame *f)
{
	struct khep_set_config m;
	struct fw_config *c = &fw->cfg;
	bool clamped = false;

	if (khep_set_config_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	if (!keep_or_in(m.wheel_base_um, 40000u, 70000u) ||
	    !keep_or_in(m.pulse_nm, 50000u, 120000u) ||
	    !(keep_or_in(m.watchdog_ms, 50u, 10000u) || m.watchdog_ms == FW_WATCHDOG_OFF) ||
	    !keep_or_in(m.speed_max, 1u, 127u) || !keep_or_in(m.accel_max, 1u, 255u)) {
		return KHEP_NACK_RANGE;
	}
	if (m.wheel_base_um != 0) {
		c->wheel_base_um = m.wheel_base_um;
	}
	if (m.pulse_nm != 0) {
		c->pulse_nm = m.pulse_nm;
	}
	if (m.watchdog_ms != 0) {
		c->watchdog_ms = m.watchdog_ms;
	}
	if (m.speed_max != 0) {
		c->speed_max = m.speed_max;
	}
	if (m.accel_max != 0) {
		c->accel_max = m.accel_max;
	}
	fw_odom_configure(&fw->odom, c->wheel_base_um, c->pulse_nm);
	/* A lower limit applies to the running set points too. */
	fw->wheels.target_left = fw_clamp_speed(fw, fw->wheels.target_left, &clamped);
	fw->wheels.target_right = fw_clamp_speed(fw, fw->wheels.target_right, &clamped);
	if (clamped) {
		fw->clamped = true;
	}
	return 0;
}

/* Self-test lines go out as KTEST frames; the ring is drained before each. */
static void ktest_report(void *ctx, uint16_t fn_code, uint8_t trap, uint8_t status, int32_t result)
{
	struct fw *fw = ctx;
	struct khep_ktest m;
	uint8_t buf[KHEP_KTEST_LEN];

	m.fn_code = fn_code;
	m.trap = trap;
	m.status = status;
	m.result = result;
	fw_tx_drain(fw);
	(void)fw_tx_frame(fw, KHEP_MSG_KTEST, buf, (uint8_t)khep_ktest_pack(&m, buf));
}

static int cmd_self_test(struct fw *fw, const struct khep_frame *f)
{
	struct khep_self_test m;
	int lines;

	if (khep_self_test_unpack(&m, f->payload, f->len) != 0) {
		return KHEP_NACK_BAD_LEN;
	}
	if ((m.flags & ~(unsigned)KHEP_SELF_TEST_ALL) != 0) {
		return KHEP_NACK_RANGE;
	}
	lines = hal_self_test(m.flags, ktest_report, fw);
	ktest_report(fw, 0, 0xFF, KHEP_KTEST_DONE, lines);
	/* Motor calls may have moved the wheels: command them again. */
	fw->wheels.dirty = true;
	return 0;
}

void fw_dispatch(struct fw *fw, const struct khep_frame *f)
{
	int r;

	if (khep_msg_dir(f->id) != KHEP_DIR_H2R) {
		/* Not a command (perhaps our own frames echoed): no watchdog credit. */
		(void)fw_send_nack(fw, f->id, f->seq, KHEP_NACK_UNSUPPORTED);
		return;
	}
	fw->last_rx_ms = fw->now_ms;
	fw->link_seen = true;
	fw->watchdog_tripped = false;

	switch (f->id) {
	case KHEP_MSG_REQUEST:
		r = cmd_request(fw, f);
		break;
	case KHEP_MSG_SET_SPEED:
		r = cmd_set_speed(fw, f);
		break;
	case KHEP_MSG_STOP:
		r = cmd_stop(fw, f);
		break;
	case KHEP_MSG_RESET_ODOMETRY:
		r = cmd_reset_odometry(fw, f);
		break;
	case KHEP_MSG_SET_STREAM:
		r = cmd_set_stream(fw, f);
		break;
	case KHEP_MSG_PING:
		r = cmd_ping(fw, f);
		break;
	case KHEP_MSG_LED:
		r = cmd_led(f);
		break;
	case KHEP_MSG_SET_CONFIG:
		r = cmd_set_config(fw, f);
		break;
	case KHEP_MSG_SELF_TEST:
		r = cmd_self_test(fw, f);
		break;
	default:
		r = KHEP_NACK_UNSUPPORTED;
		break;
	}
	if (r == 0) {
		(void)fw_send_ack(fw, f->id, f->seq);
	} else if (r > 0) {
		(void)fw_send_nack(fw, f->id, f->seq, (uint8_t)r);
	}
}
