/*
 * Firmware core: boot, the 10 ms scheduler and the periodic jobs.
 *
 * fw_step() order: read the clock, handle waiting host bytes (commands act
 * at once), run every due tick, then hand queued frames to the board. A
 * tick runs, in this order: link watchdog, odometry, proximity sampling
 * (every FW_IR_PERIOD_MS), wheel ramp, TELEMETRY / AMBIENT slot.
 */
#include "fw_internal.h"

#include "hal.h"

static uint16_t sat_u16(uint32_t v)
{
	return v > 0xFFFFu ? 0xFFFFu : (uint16_t)v;
}

static void tick_watchdog(struct fw *fw, uint32_t tick_ms)
{
	uint16_t timeout_ms = fw->cfg.watchdog_ms;

	if (!fw->link_seen || fw->watchdog_tripped || timeout_ms == FW_WATCHDOG_OFF) {
		return;
	}
	if (!fw_time_due(tick_ms, fw->last_rx_ms + timeout_ms)) {
		return;
	}
	fw->watchdog_tripped = true;
	fw->stats.watchdog_trips++;
	fw_wheels_stop(fw);
	(void)fw_send_fault(fw, KHEP_FAULT_WATCHDOG, 0, sat_u16(fw->stats.watchdog_trips));
}

static void tick_odometry(struct fw *fw)
{
	int32_t left;
	int32_t right;

	if (hal_encoders_read(&left, &right) != 0) {
		fw->sensor_failed = true;
		fw->stats.sensor_faults++;
		return;
	}
	if (fw_odom_update(&fw->odom, left, right) != 0) {
		/* Which wheel jumped: its difference from the last reading. */
		uint32_t dl = (uint32_t)left - (uint32_t)fw->left_pulses;
		bool left_jumped = dl + KHEP_ODOM_MAX_STEP_PULSES > 2u * KHEP_ODOM_MAX_STEP_PULSES;

		fw->odom_jump = true;
		fw->stats.odom_jumps++;
		(void)fw_send_fault(fw, KHEP_FAULT_ODOM_JUMP, left_jumped ? 0 : 1,
		                    sat_u16(fw->stats.odom_jumps));
	}
	fw->left_pulses = left;
	fw->right_pulses = right;
}

static void tick_proximity(struct fw *fw)
{
	uint16_t fresh[KHEP_IR_COUNT];
	unsigned i;

	if (fw->ir_wait > 0) {
		fw->ir_wait--;
		return;
	}
	fw->ir_wait = (uint8_t)(FW_IR_PERIOD_MS / FW_TICK_MS - 1u);
	if (hal_proximity_read(fresh) != 0) {
		fw->sensor_failed = true;
		fw->stats.sensor_faults++;
		return;
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		fw->ir[i] = fresh[i];
	}
}

static void tick_stream(struct fw *fw)
{
	const struct fw_config *c = &fw->cfg;

	if (c->period_ms == 0) {
		return;
	}
	if (fw->telemetry_wait > 0) {
		fw->telemetry_wait--;
		return;
	}
	fw->telemetry_wait = (uint16_t)(c->period_ms / FW_TICK_MS - 1u);
	if (c->stream_flags & KHEP_STREAM_TELEMETRY) {
		(void)fw_send_telemetry(fw);
	}
	if ((c->stream_flags & KHEP_STREAM_AMBIENT) && c->ambient_every != 0) {
		fw->ambient_count++;
		if (fw->ambient_count >= c->ambient_every) {
			fw->ambient_count = 0;
			(void)fw_send_ambient(fw);
		}
	}
}

static void tick(struct fw *fw, uint32_t tick_ms)
{
	fw->stats.ticks++;
	tick_watchdog(fw, tick_ms);
	tick_odometry(fw);
	tick_proximity(fw);
	fw_wheels_tick(fw);
	tick_stream(fw);
}

static void run_due_ticks(struct fw *fw)
{
	unsigned n = 0;

	while (fw_time_due(fw->now_ms, fw->next_tick_ms)) {
		if (n == FW_TICK_CATCHUP_MAX) {
			/* Skip whole ticks, keeping the phase of the schedule. */
			uint32_t behind = (fw->now_ms - fw->next_tick_ms) / FW_TICK_MS + 1u;

			fw->stats.ticks_skipped += behind;
			fw->next_tick_ms += behind * FW_TICK_MS;
			return;
		}
		tick(fw, fw->next_tick_ms);
		fw->next_tick_ms += FW_TICK_MS;
		n++;
	}
}

static void dispatch_frame(const struct khep_frame *f, void *ctx)
{
	fw_dispatch((struct fw *)ctx, f);
}

static void handle_rx(struct fw *fw)
{
	uint8_t chunk[FW_RX_CHUNK_BYTES];
	size_t total = 0;

	while (total < FW_RX_MAX_PER_STEP) {
		size_t n = hal_serial_read(chunk, sizeof(chunk));

		if (n > sizeof(chunk)) {
			n = sizeof(chunk);
		}
		/* Every frame in order, rescanned ones included. */
		khep_parse_buffer(&fw->rx, chunk, n, dispatch_frame, fw);
		total += n;
		if (n < sizeof(chunk)) {
			return;
		}
	}
}

void fw_init(struct fw *fw)
{
	struct fw_config *c = &fw->cfg;
	bool have_ref;
	size_t i;

	for (i = 0; i < sizeof(*fw); i++) {
		((uint8_t *)fw)[i] = 0;
	}
	c->wheel_base_um = KHEP_WHEEL_BASE_UM;
	c->pulse_nm = KHEP_PULSE_NM;
	c->watchdog_ms = KHEP_WATCHDOG_MS;
	c->speed_max = KHEP_SPEED_MAX;
	c->accel_max = KHEP_ACCEL_MAX;
	c->period_ms = KHEP_TELEMETRY_PERIOD_MS;
	c->stream_flags = KHEP_STREAM_TELEMETRY | KHEP_STREAM_AMBIENT;
	c->ambient_every = KHEP_AMBIENT_EVERY;
	khep_parser_init(&fw->rx);

	fw->now_ms = hal_millis();
	fw->next_tick_ms = fw->now_ms;
	fw->last_rx_ms = fw->now_ms;
	/* Start from whatever the counters hold: the pose begins at the origin. */
	have_ref = hal_encoders_read(&fw->left_pulses, &fw->right_pulses) == 0;
	if (!have_ref) {
		fw->sensor_failed = true;
		fw->stats.sensor_faults++;
	}
	fw_odom_init(&fw->odom, c->wheel_base_um, c->pulse_nm, have_ref, fw->left_pulses,
	             fw->right_pulses);
	fw_wheels_stop(fw);
	(void)fw_send_hello(fw, KHEP_BOOT_POWER_ON);
	(void)fw_send_info(fw);
}

void fw_step(struct fw *fw)
{
	fw->now_ms = hal_millis();
	handle_rx(fw);
	run_due_ticks(fw);
	fw_tx_drain(fw);
}

int fw_text(struct fw *fw, const char *text)
{
	uint8_t buf[KHEP_TEXT_MAX];
	uint8_t n = 0;

	while (n < KHEP_TEXT_MAX && text[n] != '\0') {
		buf[n] = (uint8_t)text[n];
		n++;
	}
	return fw_tx_frame(fw, KHEP_MSG_TEXT, buf, n);
}
