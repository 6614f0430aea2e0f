/*
 * hal/sim: hal.h on a mailbox board owned by khep-sim (see hal_sim.h).
 * The one pointer below is the "hardware"; the simulator attaches it
 * before fw_init().
 */
#include "hal_sim.h"

static struct hal_sim_board *board;

static void fifo_init(struct hal_sim_fifo *f, uint16_t cap)
{
	f->cap = cap;
	f->head = 0;
	f->count = 0;
}

static size_t fifo_push(struct hal_sim_fifo *f, const uint8_t *buf, size_t len)
{
	size_t n = 0;

	while (n < len && f->count < f->cap) {
		f->buf[(f->head + f->count) % f->cap] = buf[n];
		f->count++;
		n++;
	}
	return n;
}

static size_t fifo_pop(struct hal_sim_fifo *f, uint8_t *buf, size_t cap)
{
	size_t n = 0;

	while (n < cap && f->count > 0) {
		buf[n++] = f->buf[f->head];
		f->head = (uint16_t)((f->head + 1u) % f->cap);
		f->count--;
	}
	return n;
}

void hal_sim_attach(struct hal_sim_board *b)
{
	size_t i;

	for (i = 0; i < sizeof(*b); i++) {
		((uint8_t *)b)[i] = 0;
	}
	fifo_init(&b->rx, HAL_SIM_RX_BYTES);
	fifo_init(&b->tx, HAL_SIM_TX_BYTES);
	board = b;
}

size_t hal_sim_rx_push(struct hal_sim_board *b, const uint8_t *buf, size_t len)
{
	size_t n = fifo_push(&b->rx, buf, len);

	b->rx_overruns += (uint32_t)(len - n);
	return n;
}

size_t hal_sim_tx_pop(struct hal_sim_board *b, uint8_t *buf, size_t cap)
{
	return fifo_pop(&b->tx, buf, cap);
}

size_t hal_sim_tx_pending(const struct hal_sim_board *b)
{
	return b->tx.count;
}

uint32_t hal_millis(void)
{
	return board->now_ms;
}

int hal_encoders_read(int32_t *left_pulses, int32_t *right_pulses)
{
	*left_pulses = board->left_pulses;
	*right_pulses = board->right_pulses;
	return 0;
}

int hal_proximity_read(uint16_t ir[KHEP_IR_COUNT])
{
	unsigned i;

	if (board->sensors_fail) {
		return KHEP_EBUSY;
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		ir[i] = board->ir[i];
	}
	return 0;
}

int hal_ambient_read(uint16_t ambient[KHEP_IR_COUNT])
{
	unsigned i;

	if (board->sensors_fail) {
		return KHEP_EBUSY;
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		ambient[i] = board->ambient[i];
	}
	return 0;
}

int hal_wheels_set_speed(int16_t left, int16_t right)
{
	board->cmd_left = left;
	board->cmd_right = right;
	board->wheel_cmds++;
	return 0;
}

int hal_led_set(uint8_t led, uint8_t action)
{
	if (led > 1) {
		return KHEP_EINVAL;
	}
	switch (action) {
	case KHEP_LED_OFF:
		board->led[led] = false;
		return 0;
	case KHEP_LED_ON:
		board->led[led] = true;
		return 0;
	case KHEP_LED_TOGGLE:
		board->led[led] = !board->led[led];
		return 0;
	default:
		return KHEP_EINVAL;
	}
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
	return fifo_pop(&board->rx, buf, cap);
}

size_t hal_serial_write(const uint8_t *buf, size_t len)
{
	return fifo_push(&board->tx, buf, len);
}

uint8_t hal_board(void)
{
	return KHEP_BOARD_SIM;
}

/*
 * The simulated board has no kernel: every "call" is one of its own
 * functions, reported with trap 0xFF. Function codes are the hal.h call
 * order, 1..HAL_SIM_SELF_TEST_LINES - 1; the last line is DONE.
 */
int hal_self_test(uint8_t flags, hal_ktest_report_fn report, void *ctx)
{
	int32_t l = 0;
	int32_t r = 0;
	uint16_t v[KHEP_IR_COUNT];
	int lines = 0;
	int err;

	report(ctx, 1, 0xFF, KHEP_KTEST_OK, (int32_t)hal_millis());
	lines++;
	err = hal_encoders_read(&l, &r);
	report(ctx, 2, 0xFF, err == 0 ? KHEP_KTEST_OK : KHEP_KTEST_FAILED, err == 0 ? l : err);
	lines++;
	err = hal_proximity_read(v);
	report(ctx, 3, 0xFF, err == 0 ? KHEP_KTEST_OK : KHEP_KTEST_FAILED, err == 0 ? v[0] : err);
	lines++;
	err = hal_ambient_read(v);
	report(ctx, 4, 0xFF, err == 0 ? KHEP_KTEST_OK : KHEP_KTEST_FAILED, err == 0 ? v[0] : err);
	lines++;
	if (flags & 1u) {
		err = hal_wheels_set_speed(board->cmd_left, board->cmd_right);
		report(ctx, 5, 0xFF, err == 0 ? KHEP_KTEST_OK : KHEP_KTEST_FAILED, err);
	} else {
		report(ctx, 5, 0xFF, KHEP_KTEST_SKIPPED, 0);
	}
	lines++;
	report(ctx, 0, 0xFF, KHEP_KTEST_DONE, lines);
	lines++;
	return lines;
}
