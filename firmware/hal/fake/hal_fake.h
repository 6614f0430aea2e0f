/*
 * hal/fake: a scripted board for unit tests and the conformance program.
 *
 * It implements every function of hal/hal.h from a single static state
 * (tests are single threaded; this is the only place with globals). Inputs
 * are scripted: time only moves when a test advances it, encoder counts,
 * proximity and ambient arrays are whatever was set last, serial input is
 * what was injected, and the serial output accepts at most a set number of
 * bytes per call (to exercise partial writes). Outputs are recorded: every
 * byte accepted by hal_serial_write(), every wheel command and every LED
 * call, each with the fake time it happened.
 *
 * Portable C99 (it also runs under qemu-m68k); no allocation.
 */
#ifndef KHEP_HAL_FAKE_H
#define KHEP_HAL_FAKE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Recording limits; what does not fit is counted, not stored. */
#define HAL_FAKE_RX_BYTES 4096u   /* injected serial input not yet read */
#define HAL_FAKE_TX_BYTES 524288u /* recorded serial output */
#define HAL_FAKE_WHEEL_CMDS 4096u /* recorded hal_wheels_set_speed calls */
#define HAL_FAKE_LED_CALLS 256u   /* recorded hal_led_set calls */
#define HAL_FAKE_TX_UNLIMITED ((size_t)-1)

/* One recorded hal_wheels_set_speed() call (also failed ones). */
struct hal_fake_wheel_cmd {
	uint32_t t_ms; /* fake time of the call */
	int16_t left;  /* pulses per 10 ms */
	int16_t right;
};

/* One recorded hal_led_set() call (also refused ones). */
struct hal_fake_led_call {
	uint32_t t_ms;
	uint8_t led;
	uint8_t action;
};

/*
 * Back to the power-on state: time 0, encoders 0, IR and ambient all 0,
 * no serial input, unlimited serial output, nothing recorded, no errors
 * scripted, 4 self-test lines.
 */
void hal_fake_reset(void);

/* ---- scripted inputs ---- */

/* Set / advance the value hal_millis() returns (wraps at 2^32). */
void hal_fake_set_millis(uint32_t t_ms);
void hal_fake_advance_ms(uint32_t dt_ms);

/* Set / add to the cumulative encoder counters (two's complement wrap). */
void hal_fake_set_encoders(int32_t left_pulses, int32_t right_pulses);
void hal_fake_add_encoders(int32_t d_left_pulses, int32_t d_right_pulses);

/* Set the 8 proximity / ambient values returned from now on. */
void hal_fake_set_ir(const uint16_t ir[KHEP_IR_COUNT]);
void hal_fake_set_ambient(const uint16_t ambient[KHEP_IR_COUNT]);

/*
 * Make the next reads fail: err (a negative KHEP_E*) is returned by the
 * next count calls of that function, then it succeeds again. count 0
 * clears the error.
 */
void hal_fake_fail_encoders(int err, unsigned count);
void hal_fake_fail_proximity(int err, unsigned count);
void hal_fake_fail_ambient(int err, unsigned count);
void hal_fake_fail_wheels(int err, unsigned count);

/*
 * Queue bytes for hal_serial_read(). Returns the bytes queued (less than
 * len only when HAL_FAKE_RX_BYTES would overflow).
 */
size_t hal_fake_rx_inject(const uint8_t *buf, size_t len);
/* Injected bytes not yet read by the core. */
size_t hal_fake_rx_pending(void);

/*
 * Accept at most cap bytes per hal_serial_write() call from now on
 * (0 = the link is stalled; HAL_FAKE_TX_UNLIMITED = no limit).
 */
void hal_fake_set_tx_capacity(size_t cap);

/* Number of lines hal_self_test() reports (at most 64). */
void hal_fake_set_self_test_lines(unsigned n);

/* ---- recorded outputs ---- */

/* Serial output accepted so far (at most HAL_FAKE_TX_BYTES kept). */
const uint8_t *hal_fake_tx_data(void);
size_t hal_fake_tx_len(void);
/* Bytes accepted beyond HAL_FAKE_TX_BYTES (accepted, not stored). */
size_t hal_fake_tx_lost(void);
/* Forget the recorded serial output (the capacity setting is kept). */
void hal_fake_tx_clear(void);
/* hal_serial_write() calls made, including those that took 0 bytes. */
unsigned hal_fake_tx_calls(void);

/* Wheel commands recorded; i counts from 0 (the oldest kept). */
unsigned hal_fake_wheel_count(void);
struct hal_fake_wheel_cmd hal_fake_wheel_get(unsigned i);
/* The last wheel command, or {0, 0, 0} when there was none. */
struct hal_fake_wheel_cmd hal_fake_wheel_last(void);

unsigned hal_fake_led_count(void);
struct hal_fake_led_call hal_fake_led_get(unsigned i);
/* LED state as the calls left it (toggle applied), led 0 or 1. */
bool hal_fake_led_state(uint8_t led);

/* How often each sensor read and hal_self_test() were called. */
unsigned hal_fake_encoder_reads(void);
unsigned hal_fake_proximity_reads(void);
unsigned hal_fake_ambient_reads(void);
unsigned hal_fake_self_test_calls(void);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_HAL_FAKE_H */
