/*
 * The portable firmware core: what runs on the Khepera II and, unchanged,
 * inside khep-sim. It talks to the hardware only through hal/hal.h.
 *
 * A board's main owns one struct fw (statically; the core has no heap and no
 * globals) and calls:
 *
 *   fw_init(&fw);            once at boot: defaults, HELLO + INFO queued
 *   for (;;) fw_step(&fw);   as often as it can (at least every 10 ms)
 *
 * fw_step reads hal_millis(), handles waiting serial input, runs every
 * 10 ms tick that has come due (odometry, IR sampling, ramps, watchdog,
 * telemetry) and moves queued frames to hal_serial_write(). All times are
 * firmware milliseconds.
 */
#ifndef KHEP_FW_H
#define KHEP_FW_H

#include <stdint.h>

#include "fw/fw_state.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reset *fw to defaults (khep/robot.h) and queue the boot HELLO and INFO. */
void fw_init(struct fw *fw);

/* Run everything that is due now. Never blocks. */
void fw_step(struct fw *fw);

/*
 * Queue a TEXT frame (debug line) with the first KHEP_TEXT_MAX bytes of the
 * NUL-terminated text; it goes out with the next fw_step(). Returns 0, or
 * KHEP_EBUSY when the TX ring is full (the line is dropped and counted).
 */
int fw_text(struct fw *fw, const char *text);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_H */
