/*
 * fw_state.h: struct fw, all state of the firmware core.
 *
 * The core has no globals and no heap: a board's main owns exactly one
 * struct fw (statically, in .bss) and passes it to fw_init() and fw_step()
 * (fw/fw.h). Nothing here is touched from an interrupt; a board that
 * receives serial bytes in an ISR buffers them itself and hands them over
 * through hal_serial_read().
 *
 * The members are visible so that a board or a test can size and inspect
 * the state, but only the core writes them. Every buffer has a named size;
 * firmware/README.md states the resulting sizes (sizeof(struct fw)).
 */
#ifndef KHEP_FW_STATE_H
#define KHEP_FW_STATE_H

#include <stdbool.h>
#include <stdint.h>

#include "khep/proto.h"
#include "khep/robot.h"

#include "fw/fw_odom.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Scheduler tick: every periodic job runs on a multiple of it. */
#define FW_TICK_MS KHEP_TICK_MS

/*
 * A fw_step() that finds more than this many ticks due (the board was held
 * up, or hal_millis() jumped) runs this many and skips the rest, counting
 * them in fw->ticks_skipped, so a stall never turns into a burst of stale
 * frames and time compares stay far from the 2^31 ms wrap limit.
 */
#define FW_TICK_CATCHUP_MAX 8u

/* Proximity sampling period (the BIOS refreshes the values at this rate). */
#define FW_IR_PERIOD_MS KHEP_IR_REFRESH_MS

/*
 * TX ring: whole frames only. 512 bytes hold the boot HELLO + INFO, a full
 * SELF_TEST report of 30 KTEST lines, or 11 TELEMETRY frames, i.e. 220 ms of
 * default telemetry when the link stalls. Must be a power of two.
 */
#define FW_TX_RING_BYTES 512u

/* Serial bytes read per hal_serial_read() call, and at most per fw_step(). */
#define FW_RX_CHUNK_BYTES 32u
#define FW_RX_MAX_PER_STEP 256u

/* watchdog_ms value that disables the link watchdog (as in SET_CONFIG). */
#define FW_WATCHDOG_OFF 0xFFFFu

/* Run-time configuration: INFO reports it; SET_CONFIG / SET_STREAM change it. */
struct fw_config {
	uint32_t wheel_base_um; /* wheel centre to centre, micrometres */
	uint32_t pulse_nm;      /* wheel travel per encoder pulse, nanometres */
	uint16_t watchdog_ms;   /* link watchdog timeout, FW_WATCHDOG_OFF = off */
	uint16_t speed_max;     /* |wheel speed| limit, pulses per 10 ms */
	uint16_t accel_max;     /* speed change per tick, pulses per 10 ms */
	uint16_t period_ms;     /* TELEMETRY period, 0 = stream off */
	uint8_t stream_flags;   /* enum khep_stream bits */
	uint8_t ambient_every;  /* AMBIENT after every Nth period, 0 = off */
};

/*
 * Byte ring of complete encoded frames. A frame is either copied in whole
 * or dropped whole (tx_drops); hal_serial_write() may take any prefix of
 * what is queued, so a frame can be half sent, but never half queued.
 */
struct fw_tx_ring {
	uint8_t buf[FW_TX_RING_BYTES];
	uint16_t head; /* index of the next byte to queue */
	uint16_t tail; /* index of the next byte to send */
	uint16_t used; /* bytes queued, 0..FW_TX_RING_BYTES */
};

/* Wheel set points and the ramped values actually commanded. */
struct fw_wheels {
	int16_t target_left; /* set point after clamping, pulses per 10 ms */
	int16_t target_right;
	int16_t cmd_left; /* ramped value, what the board was told */
	int16_t cmd_right;
	bool dirty; /* cmd not yet accepted by hal_wheels_set_speed */
};

/* Counters reported in STATS that the parser does not keep itself. */
struct fw_counters {
	uint32_t tx_drops;       /* frames dropped whole: ring full */
	uint32_t tx_frames;      /* frames queued */
	uint32_t watchdog_trips; /* link watchdog firings since boot */
	uint32_t sensor_faults;  /* failed hal_*_read calls */
	uint32_t odom_jumps;     /* encoder steps refused by the odometry */
	uint32_t ticks;          /* ticks run since boot */
	uint32_t ticks_skipped;  /* ticks dropped by FW_TICK_CATCHUP_MAX */
};

struct fw {
	struct fw_config cfg;

	/* Time, all firmware milliseconds from hal_millis(). */
	uint32_t now_ms;       /* hal_millis() at the start of this fw_step */
	uint32_t next_tick_ms; /* scheduled time of the next tick */
	uint32_t last_rx_ms;   /* arrival of the last valid host frame */

	/* Periodic jobs, counted in ticks. */
	uint16_t telemetry_wait; /* ticks until the next TELEMETRY slot */
	uint8_t ir_wait;         /* ticks until the next proximity sample */
	uint8_t ambient_count;   /* TELEMETRY slots since the last AMBIENT */

	/* Link. */
	struct khep_parser rx; /* host frame parser and its counters */
	struct fw_tx_ring tx;
	uint8_t tx_seq;        /* seq of the next frame sent; dropped frames use one too */
	bool link_seen;        /* a valid host frame arrived (arms the watchdog) */
	bool watchdog_tripped; /* wheels held stopped until the next host frame */

	/* Motion and sensing. */
	struct fw_wheels wheels;
	struct fw_odom odom; /* pose from the encoder counters */
	int32_t left_pulses; /* last encoder readings */
	int32_t right_pulses;
	uint16_t ir[KHEP_IR_COUNT];      /* last proximity sample */
	uint16_t ambient[KHEP_IR_COUNT]; /* last ambient sample */

	/* Status bits (enum khep_status) that are latched until reported. */
	bool clamped;       /* the last SET_SPEED was clamped */
	bool tx_dropped;    /* a frame was dropped since the last TELEMETRY */
	bool sensor_failed; /* a sensor read failed since the last TELEMETRY */
	bool odom_jump;     /* an encoder step was implausible since then */

	struct fw_counters stats;
};

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_STATE_H */
