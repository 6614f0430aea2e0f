/*
 * hal/sim: the board inside khep-sim. It implements hal/hal.h against a
 * simulated Khepera II that the simulator (tools/sim, C++) owns.
 *
 * The board is a mailbox of plain integers plus two byte FIFOs, the way
 * the real board is registers plus a UART:
 *
 *   simulator -> board   now_ms, encoder counters, proximity, ambient,
 *                        serial bytes received (hal_sim_rx_push)
 *   board -> simulator   wheel speed commands, LED states,
 *                        serial bytes to transmit (hal_sim_tx_pop)
 *
 * The simulator attaches one struct hal_sim_board (hal_sim_attach), writes
 * the inputs before each fw_step() and reads the outputs after it. The UART
 * timing (baud rate) is the simulator's job: it pushes received bytes and
 * pops bytes to send at the line rate, so the FIFOs behave like a UART
 * driver's buffers. Exactly one board per process (the hal_* functions are
 * plain functions, as on the robot). Integer only, no allocation.
 */
#ifndef KHEP_HAL_SIM_H
#define KHEP_HAL_SIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/* UART driver buffers (bytes). The core keeps its own TX ring on top. */
#define HAL_SIM_RX_BYTES 256u
#define HAL_SIM_TX_BYTES 64u

/* Number of lines hal_self_test() reports (one per simulated "kernel call"). */
#define HAL_SIM_SELF_TEST_LINES 6u

struct hal_sim_fifo {
	uint8_t buf[HAL_SIM_RX_BYTES]; /* sized for the larger of the two */
	uint16_t cap;                  /* usable bytes: HAL_SIM_RX/TX_BYTES */
	uint16_t head;                 /* next byte to pop */
	uint16_t count;                /* bytes held */
};

/* The simulated board. Fields marked "in" are written by the simulator. */
struct hal_sim_board {
	uint32_t now_ms;     /* in: sim time, hal_millis() */
	int32_t left_pulses; /* in: cumulative encoder counters */
	int32_t right_pulses;
	uint16_t ir[KHEP_IR_COUNT];      /* in: proximity 0..1023 */
	uint16_t ambient[KHEP_IR_COUNT]; /* in: ambient 0..1023 */
	bool sensors_fail;               /* in: make the sensor reads fail */

	int16_t cmd_left;    /* out: last accepted wheel command, */
	int16_t cmd_right;   /*      pulses per 10 ms */
	uint32_t wheel_cmds; /* out: hal_wheels_set_speed calls */
	bool led[2];         /* out: user LED states */

	struct hal_sim_fifo rx; /* host -> robot, filled by the sim */
	struct hal_sim_fifo tx; /* robot -> host, drained by the sim */
	uint32_t rx_overruns;   /* bytes pushed into a full rx FIFO */
};

/* Zero *b, size its FIFOs and make it the board the hal_* functions use. */
void hal_sim_attach(struct hal_sim_board *b);

/*
 * UART receive side: queue up to len bytes from the host for
 * hal_serial_read(). Returns the bytes queued; the rest are counted in
 * rx_overruns (a full FIFO drops them, as a UART overrun does).
 */
size_t hal_sim_rx_push(struct hal_sim_board *b, const uint8_t *buf, size_t len);

/* UART transmit side: take up to cap queued bytes. Returns the bytes taken. */
size_t hal_sim_tx_pop(struct hal_sim_board *b, uint8_t *buf, size_t cap);

/* Bytes waiting in the transmit FIFO. */
size_t hal_sim_tx_pending(const struct hal_sim_board *b);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_HAL_SIM_H */
