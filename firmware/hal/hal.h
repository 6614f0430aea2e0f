/*
 * hal.h: the only seam between the portable firmware core and a board.
 * Exactly one board is linked into a build (hal/khepera2 on the robot,
 * hal/sim inside khep-sim, hal/fake in unit tests), so these are plain
 * functions, not a vtable. None of them may block; none allocates.
 * Unless said otherwise, they are called from the core's main loop only
 * (never from an interrupt).
 */
#ifndef KHEP_HAL_H
#define KHEP_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "khep/proto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Milliseconds since boot. Monotonic; wraps after 2^32 ms (49.7 days). */
uint32_t hal_millis(void);

/*
 * Read both cumulative encoder counters (pulses, signed 32-bit, wrapping;
 * forward motion counts up). Returns 0, or a negative KHEP_E* on failure
 * (the outputs are then unchanged).
 */
KHEP_MUST_CHECK int hal_encoders_read(int32_t *left_pulses, int32_t *right_pulses);

/*
 * Read the 8 proximity values (0..1023, larger = nearer), in the robot's
 * sensor order (0 left side ... 5 right side, 6 rear right, 7 rear left).
 * The board refreshes them every 20 ms in the background. Returns 0 or a
 * negative KHEP_E*.
 */
KHEP_MUST_CHECK int hal_proximity_read(uint16_t ir[KHEP_IR_COUNT]);

/* Read the 8 ambient light values (0..1023, smaller = more light). As above. */
KHEP_MUST_CHECK int hal_ambient_read(uint16_t ambient[KHEP_IR_COUNT]);

/*
 * Command both wheel speed controllers, in pulses per 10 ms. The core has
 * already clamped and ramped the values. Returns 0 or a negative KHEP_E*.
 */
KHEP_MUST_CHECK int hal_wheels_set_speed(int16_t left, int16_t right);

/* Switch user LED led (0 or 1): enum khep_led_action. Returns 0 or KHEP_EINVAL. */
KHEP_MUST_CHECK int hal_led_set(uint8_t led, uint8_t action);

/*
 * Non-blocking serial input from the host: copy up to cap waiting bytes to
 * buf. Returns the number of bytes copied (0 when none are waiting).
 */
size_t hal_serial_read(uint8_t *buf, size_t cap);

/*
 * Non-blocking serial output to the host. Returns the number of bytes
 * accepted, which may be less than len (the core keeps the rest queued).
 */
size_t hal_serial_write(const uint8_t *buf, size_t len);

/* Which board this is: enum khep_board. */
uint8_t hal_board(void);

/*
 * One line of a kernel self-test: the function code called, the trap
 * vector (0 or 6; 0xFF when no kernel is involved), a khep_ktest_status
 * and the raw result.
 */
typedef void (*hal_ktest_report_fn)(void *ctx, uint16_t fn_code, uint8_t trap, uint8_t status,
                                    int32_t result);

/*
 * Exercise every kernel call the board uses once and report each through
 * report (SELF_TEST on the wire). flags bit 0 allows calls that move the
 * wheels. Returns the number of lines reported.
 */
int hal_self_test(uint8_t flags, hal_ktest_report_fn report, void *ctx);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_HAL_H */
