/*
 * TX ring of whole frames and the encoders of every frame the core sends.
 */
#include "fw_internal.h"

#include "hal.h"

#define RING_MASK (FW_TX_RING_BYTES - 1u)

KHEP_STATIC_ASSERT((FW_TX_RING_BYTES & RING_MASK) == 0, fw_ring_pow2);
KHEP_STATIC_ASSERT(FW_TX_RING_BYTES <= 0x8000u, fw_ring_u16);

size_t fw_tx_free(const struct fw *fw)
{
	return FW_TX_RING_BYTES - fw->tx.used;
}

int fw_tx_frame(struct fw *fw, uint8_t id, const uint8_t *payload, uint8_t len)
{
	uint8_t frame[KHEP_MAX_FRAME];
	struct fw_tx_ring *r = &fw->tx;
	int n = khep_frame_encode(frame, sizeof(frame), id, fw->tx_seq, payload, len);
	int i;

	if (n < 0) {
		return n;
	}
	fw->tx_seq++;
	if ((size_t)n > fw_tx_free(fw)) {
		fw->stats.tx_drops++;
		fw->tx_dropped = true;
		return KHEP_EBUSY;
	}
	for (i = 0; i < n; i++) {
		r->buf[r->head] = frame[i];
		r->head = (uint16_t)((r->head + 1u) & RING_MASK);
	}
	r->used = (uint16_t)(r->used + n);
	fw->stats.tx_frames++;
	return 0;
}

void fw_tx_drain(struct fw *fw)
{
	struct fw_tx_ring *r = &fw->tx;

	while (r->used > 0) {
		/* The queued bytes up to the end of the buffer, then from its start. */
		size_t run = FW_TX_RING_BYTES - r->tail;
		size_t took;

		if (run > r->used) {
			run = r->used;
		}
		took = hal_serial_write(&r->buf[r->tail], run);
		if (took > run) {
			took = run; /* a board that claims more than offered */
		}
		r->tail = (uint16_t)((r->tail + took) & RING_MASK);
		r->used = (uint16_t)(r->used - took);
		if (took < run) {
			return;
		}
	}
}

static uint16_t sat_u16(uint32_t v)
{
	return v > 0xFFFFu ? 0xFFFFu : (uint16_t)v;
}

int fw_send_hello(struct fw *fw, uint8_t boot_reason)
{
	struct khep_hello m;
	uint8_t buf[KHEP_HELLO_LEN];

	m.proto_version = KHEP_PROTO_VERSION;
	m.fw_version = KHEP_FW_VERSION;
	m.schema_hash = KHEP_SCHEMA_HASH;
	m.board = hal_board();
	m.boot_reason = boot_reason;
	return fw_tx_frame(fw, KHEP_MSG_HELLO, buf, (uint8_t)khep_hello_pack(&m, buf));
}

int fw_send_info(struct fw *fw)
{
	const struct fw_config *c = &fw->cfg;
	struct khep_info m;
	uint8_t buf[KHEP_INFO_LEN];

	m.wheel_base_um = c->wheel_base_um;
	m.pulse_nm = c->pulse_nm;
	m.watchdog_ms = c->watchdog_ms == FW_WATCHDOG_OFF ? 0 : c->watchdog_ms;
	m.speed_max = c->speed_max;
	m.accel_max = c->accel_max;
	m.period_ms = c->period_ms;
	m.stream_flags = c->stream_flags;
	m.ambient_every = c->ambient_every;
	m.tick_ms = FW_TICK_MS;
	m.ir_count = KHEP_IR_COUNT;
	return fw_tx_frame(fw, KHEP_MSG_INFO, buf, (uint8_t)khep_info_pack(&m, buf));
}

int fw_send_stats(struct fw *fw)
{
	struct khep_stats m;
	uint8_t buf[KHEP_STATS_LEN];

	m.t_ms = fw->now_ms;
	m.rx_ok = fw->rx.rx_ok;
	m.rx_bad_crc = sat_u16(fw->rx.rx_bad_crc);
	m.rx_bad_len = sat_u16(fw->rx.rx_bad_len);
	m.rx_unknown_id = sat_u16(fw->rx.rx_unknown_id);
	m.rx_seq_gaps = sat_u16(fw->rx.rx_seq_gaps);
	m.rx_skipped = sat_u16(fw->rx.rx_skipped);
	m.tx_drops = sat_u16(fw->stats.tx_drops);
	m.watchdog_trips = sat_u16(fw->stats.watchdog_trips);
	return fw_tx_frame(fw, KHEP_MSG_STATS, buf, (uint8_t)khep_stats_pack(&m, buf));
}

int fw_send_ack(struct fw *fw, uint8_t id, uint8_t seq)
{
	struct khep_ack m;
	uint8_t buf[KHEP_ACK_LEN];

	m.id = id;
	m.seq = seq;
	return fw_tx_frame(fw, KHEP_MSG_ACK, buf, (uint8_t)khep_ack_pack(&m, buf));
}

int fw_send_nack(struct fw *fw, uint8_t id, uint8_t seq, uint8_t reason)
{
	struct khep_nack m;
	uint8_t buf[KHEP_NACK_LEN];

	m.id = id;
	m.seq = seq;
	m.reason = reason;
	return fw_tx_frame(fw, KHEP_MSG_NACK, buf, (uint8_t)khep_nack_pack(&m, buf));
}

int fw_send_fault(struct fw *fw, uint8_t code, uint8_t detail, uint16_t count)
{
	struct khep_fault m;
	uint8_t buf[KHEP_FAULT_LEN];

	m.t_ms = fw->now_ms;
	m.code = code;
	m.detail = detail;
	m.count = count;
	return fw_tx_frame(fw, KHEP_MSG_FAULT, buf, (uint8_t)khep_fault_pack(&m, buf));
}

int fw_send_pong(struct fw *fw, uint32_t token)
{
	struct khep_pong m;
	uint8_t buf[KHEP_PONG_LEN];

	m.token = token;
	m.t_ms = fw->now_ms;
	return fw_tx_frame(fw, KHEP_MSG_PONG, buf, (uint8_t)khep_pong_pack(&m, buf));
}

uint16_t fw_status(const struct fw *fw)
{
	const struct fw_wheels *w = &fw->wheels;
	uint16_t s = 0;

	if (fw->watchdog_tripped) {
		s |= KHEP_STATUS_WATCHDOG;
	}
	if (fw->tx_dropped) {
		s |= KHEP_STATUS_TX_DROP;
	}
	if (w->target_left != 0 || w->target_right != 0) {
		s |= KHEP_STATUS_MOVING;
	}
	if (w->cmd_left != w->target_left || w->cmd_right != w->target_right) {
		s |= KHEP_STATUS_RAMPING;
	}
	if (fw->clamped) {
		s |= KHEP_STATUS_CLAMPED;
	}
	if (fw->sensor_failed) {
		s |= KHEP_STATUS_SENSOR;
	}
	if (fw->odom_jump) {
		s |= KHEP_STATUS_ODOM_JUMP;
	}
	return s;
}

int fw_send_telemetry(struct fw *fw)
{
	struct khep_telemetry m;
	uint8_t buf[KHEP_TELEMETRY_LEN];
	struct fw_pose pose;
	unsigned i;
	int err;

	fw_odom_pose(&fw->odom, &pose);
	m.t_ms = fw->now_ms;
	m.left_pulses = fw->left_pulses;
	m.right_pulses = fw->right_pulses;
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		m.ir[i] = fw->ir[i];
	}
	m.x_um = pose.x_um;
	m.y_um = pose.y_um;
	m.heading = pose.heading;
	m.status = fw_status(fw);
	err = fw_tx_frame(fw, KHEP_MSG_TELEMETRY, buf, (uint8_t)khep_telemetry_pack(&m, buf));
	if (err == 0) {
		/* The latched bits reached the host; a dropped frame keeps them. */
		fw->tx_dropped = false;
		fw->sensor_failed = false;
		fw->odom_jump = false;
	}
	return err;
}

int fw_send_ambient(struct fw *fw)
{
	struct khep_ambient m;
	uint8_t buf[KHEP_AMBIENT_LEN];
	uint16_t fresh[KHEP_IR_COUNT];
	unsigned i;

	if (hal_ambient_read(fresh) == 0) {
		for (i = 0; i < KHEP_IR_COUNT; i++) {
			fw->ambient[i] = fresh[i];
		}
	} else {
		fw->sensor_failed = true;
		fw->stats.sensor_faults++;
	}
	m.t_ms = fw->now_ms;
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		m.ambient[i] = fw->ambient[i];
	}
	return fw_tx_frame(fw, KHEP_MSG_AMBIENT, buf, (uint8_t)khep_ambient_pack(&m, buf));
}
