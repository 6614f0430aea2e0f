/*
 * Internal interfaces between the core's translation units. Not installed;
 * only firmware/core/src includes this. The calls run one way:
 *   fw.c (boot, scheduler, ticks) -> fw_cmd.c (host commands)
 *   fw.c, fw_cmd.c -> fw_wheels.c (set points, ramp), fw_tx.c (frames out),
 *                     fw_odom.c (pose)
 * and nothing below calls back into fw.c.
 */
#ifndef KHEP_FW_INTERNAL_H
#define KHEP_FW_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw/fw.h"

/* Wrap-safe "t is at or before now" for times less than 2^31 ms apart. */
static inline bool fw_time_due(uint32_t now_ms, uint32_t t_ms)
{
	return (uint32_t)(now_ms - t_ms) < 0x80000000u;
}

/* ---- fw_tx.c: TX ring and the frames the core sends ---- */

/*
 * Encode a frame and queue it whole. The frame takes the next sequence
 * number even when it is dropped (so the host sees drops as seq gaps).
 * Returns 0, or KHEP_EBUSY when the ring had no room (counted in
 * stats.tx_drops, TX_DROP latched), or KHEP_EINVAL for a bad id/len.
 */
int fw_tx_frame(struct fw *fw, uint8_t id, const uint8_t *payload, uint8_t len);
/* Move queued bytes to hal_serial_write() until it takes no more. */
void fw_tx_drain(struct fw *fw);
/* Free bytes in the ring. */
size_t fw_tx_free(const struct fw *fw);

int fw_send_hello(struct fw *fw, uint8_t boot_reason);
int fw_send_info(struct fw *fw);
int fw_send_stats(struct fw *fw);
int fw_send_ack(struct fw *fw, uint8_t id, uint8_t seq);
int fw_send_nack(struct fw *fw, uint8_t id, uint8_t seq, uint8_t reason);
int fw_send_fault(struct fw *fw, uint8_t code, uint8_t detail, uint16_t count);
int fw_send_pong(struct fw *fw, uint32_t token);
int fw_send_telemetry(struct fw *fw);
/* Read the ambient sensors now and send AMBIENT (the last values on failure). */
int fw_send_ambient(struct fw *fw);

/* The status word of TELEMETRY (enum khep_status bits). */
uint16_t fw_status(const struct fw *fw);

/* ---- fw_cmd.c: host command dispatch ---- */

/* Handle one valid frame from the parser: act, then ACK / NACK / answer. */
void fw_dispatch(struct fw *fw, const struct khep_frame *f);

/* ---- fw_wheels.c: set points, ramp and board updates ---- */

/* Stop both wheels now: set points and commands 0, board told at once. */
void fw_wheels_stop(struct fw *fw);
/* Clamp a set point to +-speed_max; *clamped is set when it was changed. */
int16_t fw_clamp_speed(const struct fw *fw, int16_t v, bool *clamped);
/*
 * One tick of the wheels: move the commands toward the set points by at
 * most accel_max, and tell the board when they changed or its last update
 * was refused.
 */
void fw_wheels_tick(struct fw *fw);

#endif /* KHEP_FW_INTERNAL_H */
