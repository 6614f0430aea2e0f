/*
 * hal_khepera2.c: hal.h on the K-Team Khepera II BIOS, through our own
 * trap stubs (kbios_stubs.S) and the one table in kbios_codes.h. Every
 * uncertain choice used here is a constant of kbios_codes.h.
 *
 * Time: tim_get_ticcount's code is unknown, so by default hal_millis()
 * counts the milliseconds of our own timed suspends (k2_sleep_ms).
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"
#include "k2_board.h"
#include "kbios.h"

/* Results of the boot calls, reported by the self-test (not re-run). */
struct k2_boot_results {
	int32_t com;
	int32_t var;
	int32_t ser;
	int32_t sens;
	int32_t mot;
	int32_t pid_left;
	int32_t pid_right;
	bool ser_called;
};

struct k2_state {
	uint32_t clock_ms;   /* sum of our suspends (KHEP_K2_TIME_SUSPENDS) */
	int16_t rx_pushback; /* byte taken by the self-test, -1 = none */
	uint8_t led_on[2];   /* what we last told the BIOS, per user LED */
	int16_t cmd_left;    /* last accepted wheel command, pulses/10 ms */
	int16_t cmd_right;
	bool wheels_called;    /* hal_wheels_set_speed() ran at least once */
	int32_t wheels_rc;     /* its last mot_new_speed_2m() result */
	bool tx_called;        /* hal_serial_write() reached the BIOS */
	int32_t tx_reserve_rc; /* last results of the write path */
	int32_t tx_send_rc;
	int32_t tx_release_rc;
};

static struct k2_boot_results k2_boot_rc;
static struct k2_state k2 = {.rx_pushback = -1};

void k2_boot(void)
{
	uint32_t i;

	k2_boot_rc.com = com_reset();
	k2_boot_rc.var = var_reset();
	if (KHEP_K2_BOOT_SER_RESET) {
		k2_boot_rc.ser = ser_reset();
		k2_boot_rc.ser_called = true;
	}
	k2_boot_rc.sens = sens_reset();
	k2_boot_rc.mot = mot_reset();
	k2_boot_rc.pid_left = mot_config_speed_1m(KHEP_K2_MOTOR_LEFT, KHEP_K2_PID_KP,
	                                          KHEP_K2_PID_KI, KHEP_K2_PID_KD);
	k2_boot_rc.pid_right = mot_config_speed_1m(KHEP_K2_MOTOR_RIGHT, KHEP_K2_PID_KP,
	                                           KHEP_K2_PID_KI, KHEP_K2_PID_KD);
	/* Stray S-records after the end record (NRS rm_srec_junk, sheet 8.2). */
	for (i = 0; i < KHEP_K2_BOOT_DRAIN_MAX; i++) {
		if (ser_receive_byte() < 0) {
			break;
		}
	}
}

void k2_sleep_ms(uint32_t ms)
{
	(void)tim_suspend_task((int32_t)ms);
	k2.clock_ms += ms;
}

uint32_t hal_millis(void)
{
	if (KHEP_K2_TIME_SOURCE == KHEP_K2_TIME_TICCOUNT) {
		return (uint32_t)tim_get_ticcount();
	}
	return k2.clock_ms;
}

int hal_encoders_read(int32_t *left_pulses, int32_t *right_pulses)
{
	int32_t left = KHEP_K2_POSITION_FN(KHEP_K2_MOTOR_LEFT);
	int32_t right = KHEP_K2_POSITION_FN(KHEP_K2_MOTOR_RIGHT);

	*left_pulses = left;
	*right_pulses = right;
	return 0;
}

/* Address of the IRSENSOR block, or 0 when the BIOS gave an unusable one. */
static uintptr_t k2_ir_block(void)
{
	uint32_t p = (uint32_t)sens_get_pointer();

	return p == 0 || (p & 1u) ? 0 : (uintptr_t)p;
}

/* One element, read with a single aligned access so it cannot tear. */
static uint32_t k2_ir_elem(uintptr_t block, unsigned offset, unsigned i)
{
	uintptr_t a = block + offset + i * KHEP_K2_IR_ELEM_BYTES;

	if (KHEP_K2_IR_ELEM_BYTES == 2) {
		return *(volatile const uint16_t *)a;
	}
	return *(volatile const uint32_t *)a;
}

static int k2_ir_read(unsigned offset, uint16_t out[KHEP_IR_COUNT])
{
	uint32_t v[KHEP_IR_COUNT];
	uintptr_t block = k2_ir_block();
	unsigned i;

	if (block == 0) {
		return KHEP_ERANGE;
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		v[i] = k2_ir_elem(block, offset, i);
		/* Out of range means the assumed layout is wrong: say so. */
		if (v[i] > KHEP_K2_IR_MAX) {
			return KHEP_ERANGE;
		}
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		out[i] = (uint16_t)v[i];
	}
	return 0;
}

int hal_proximity_read(uint16_t ir[KHEP_IR_COUNT])
{
	return k2_ir_read(KHEP_K2_IR_PROX_OFFSET, ir);
}

int hal_ambient_read(uint16_t ambient[KHEP_IR_COUNT])
{
	return k2_ir_read(KHEP_K2_IR_AMBIENT_OFFSET, ambient);
}

int hal_wheels_set_speed(int16_t left, int16_t right)
{
	int32_t rc;

	if (KHEP_K2_SPEED_2M_RIGHT_FIRST) {
		rc = mot_new_speed_2m(right, left);
	} else {
		rc = mot_new_speed_2m(left, right);
	}
	k2.wheels_called = true;
	k2.wheels_rc = rc;
	if (rc < 0) {
		return KHEP_EBUSY; /* NRS retries a negative status */
	}
	k2.cmd_left = left;
	k2.cmd_right = right;
	return 0;
}

int hal_led_set(uint8_t led, uint8_t action)
{
	int32_t n = KHEP_K2_LED_BASE + (int32_t)led;

	if (led > 1) {
		return KHEP_EINVAL;
	}
	switch (action) {
	case KHEP_LED_OFF:
		(void)var_off_led(n);
		k2.led_on[led] = 0;
		break;
	case KHEP_LED_ON:
		(void)var_on_led(n);
		k2.led_on[led] = 1;
		break;
	case KHEP_LED_TOGGLE:
		(void)var_change_led(n);
		k2.led_on[led] ^= 1u;
		break;
	default:
		return KHEP_EINVAL;
	}
	return 0;
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
	size_t n = 0;

	if (cap > 0 && k2.rx_pushback >= 0) {
		buf[n++] = (uint8_t)k2.rx_pushback;
		k2.rx_pushback = -1;
	}
	while (n < cap) {
		int32_t c = ser_receive_byte();

		if (c < 0) {
			break;
		}
		buf[n++] = (uint8_t)c;
	}
	return n;
}

size_t hal_serial_write(const uint8_t *buf, size_t len)
{
	if (len == 0) {
		return 0;
	}
	if (len > KHEP_K2_SER_TX_CHUNK) {
		len = KHEP_K2_SER_TX_CHUNK;
	}
	k2.tx_called = true;
	k2.tx_reserve_rc = ser_reserve_channel();
	if (k2.tx_reserve_rc != 0) {
		return 0; /* busy: the core keeps the bytes queued */
	}
	k2.tx_send_rc = ser_send_buffer((int32_t)(uintptr_t)buf, (int32_t)len);
	k2.tx_release_rc = ser_release_channel();
	return k2.tx_send_rc == 0 ? len : 0;
}

uint8_t hal_board(void)
{
	return KHEP_BOARD_KHEPERA2;
}

/* ---- self-test: one KTEST line per kernel call (README.md: reading it) ---- */

struct k2_test {
	hal_ktest_report_fn report;
	void *ctx;
	int lines;
};

static void k2_line(struct k2_test *t, uint16_t fn, uint8_t trap, uint8_t status, int32_t result)
{
	t->report(t->ctx, fn, trap, status, result);
	t->lines++;
}

#define K2_LINE(t, name, status, result) \
	k2_line((t), KHEP_K2_FN_##name, KHEP_K2_TRAP_##name, (uint8_t)(status), (result))

/* Status of a call whose negative result means "not accepted". */
static uint8_t k2_status(int32_t rc)
{
	return rc < 0 ? KHEP_KTEST_FAILED : KHEP_KTEST_OK;
}

static void k2_test_boot(struct k2_test *t)
{
	int32_t pid = k2_boot_rc.pid_left < 0 ? k2_boot_rc.pid_left : k2_boot_rc.pid_right;

	K2_LINE(t, com_reset, KHEP_KTEST_OK, k2_boot_rc.com);
	K2_LINE(t, var_reset, KHEP_KTEST_OK, k2_boot_rc.var);
	K2_LINE(t, ser_reset, k2_boot_rc.ser_called ? KHEP_KTEST_OK : KHEP_KTEST_SKIPPED,
	        k2_boot_rc.ser);
	K2_LINE(t, sens_reset, KHEP_KTEST_OK, k2_boot_rc.sens);
	K2_LINE(t, mot_reset, KHEP_KTEST_OK, k2_boot_rc.mot);
	/* Both wheels in one line: the first failure, else the right's result. */
	K2_LINE(t, mot_config_speed_1m, k2_status(pid), pid);
}

static void k2_test_time(struct k2_test *t, uint8_t flags)
{
	int32_t a;

	K2_LINE(t, tim_suspend_task, KHEP_KTEST_OK, tim_suspend_task(1));
	k2.clock_ms += 1;
	if (!(flags & KHEP_K2_KTEST_GUESSED) && KHEP_K2_TIME_SOURCE != KHEP_K2_TIME_TICCOUNT) {
		K2_LINE(t, tim_get_ticcount, KHEP_KTEST_SKIPPED, 0);
		return;
	}
	/* Two readings KHEP_K2_TICCOUNT_PROBE_MS apart: ms if they differ by it. */
	a = tim_get_ticcount();
	k2_sleep_ms(KHEP_K2_TICCOUNT_PROBE_MS);
	K2_LINE(t, tim_get_ticcount, KHEP_KTEST_OK, a);
	K2_LINE(t, tim_get_ticcount, KHEP_KTEST_OK, tim_get_ticcount());
}

static void k2_test_sensors(struct k2_test *t)
{
	int32_t p = sens_get_pointer();

	K2_LINE(t, sens_get_pointer, p == 0 || (p & 1) ? KHEP_KTEST_FAILED : KHEP_KTEST_OK, p);
	K2_LINE(t, mot_get_position, KHEP_KTEST_OK, mot_get_position(KHEP_K2_MOTOR_LEFT));
	K2_LINE(t, mot_get_position, KHEP_KTEST_OK, mot_get_position(KHEP_K2_MOTOR_RIGHT));
}

static void k2_test_leds(struct k2_test *t)
{
	/* Visible: LED 0 toggles, lights, goes dark; then our state comes back. */
	K2_LINE(t, var_change_led, KHEP_KTEST_OK, var_change_led(KHEP_K2_LED_BASE));
	K2_LINE(t, var_on_led, KHEP_KTEST_OK, var_on_led(KHEP_K2_LED_BASE));
	K2_LINE(t, var_off_led, KHEP_KTEST_OK, var_off_led(KHEP_K2_LED_BASE));
	if (k2.led_on[0]) {
		(void)var_on_led(KHEP_K2_LED_BASE);
	}
}

static void k2_test_serial(struct k2_test *t)
{
	uint8_t st = k2.tx_called ? KHEP_KTEST_OK : KHEP_KTEST_SKIPPED;
	int32_t c;

	/*
	 * The write path is not called here, because any extra byte could
	 * land inside a frame being sent. It has run for every frame since
	 * boot (HELLO first), so its most recent results are reported.
	 */
	K2_LINE(t, ser_reserve_channel, st == KHEP_KTEST_OK ? k2_status(k2.tx_reserve_rc) : st,
	        k2.tx_reserve_rc);
	K2_LINE(t, ser_send_buffer, st == KHEP_KTEST_OK ? k2_status(k2.tx_send_rc) : st,
	        k2.tx_send_rc);
	K2_LINE(t, ser_release_channel, st == KHEP_KTEST_OK ? k2_status(k2.tx_release_rc) : st,
	        k2.tx_release_rc);
	if (k2.rx_pushback >= 0) {
		K2_LINE(t, ser_receive_byte, KHEP_KTEST_SKIPPED, k2.rx_pushback);
		return;
	}
	/* A byte read now is handed to the core first (nothing is lost). */
	c = ser_receive_byte();
	if (c >= 0) {
		k2.rx_pushback = (int16_t)(c & 0xFF);
	}
	K2_LINE(t, ser_receive_byte, KHEP_KTEST_OK, c);
}

static void k2_test_motors(struct k2_test *t, uint8_t flags)
{
	int16_t left = k2.cmd_left;
	int16_t right = k2.cmd_right;

	if (flags & KHEP_K2_KTEST_MOTORS) {
		/*
		 * Only the FIRST argument is non-zero: the wheel whose
		 * mot_get_speed() answers non-zero below is the one it drives
		 * (KHEP_K2_SPEED_2M_RIGHT_FIRST predicts motor 1, the right).
		 */
		int32_t rc = mot_new_speed_2m(KHEP_K2_TWITCH_SPEED, 0);

		K2_LINE(t, mot_new_speed_2m, k2_status(rc), rc);
		k2_sleep_ms(KHEP_K2_TWITCH_MS);
	} else if (k2.wheels_called) {
		K2_LINE(t, mot_new_speed_2m, k2_status(k2.wheels_rc), k2.wheels_rc);
	} else {
		K2_LINE(t, mot_new_speed_2m, KHEP_KTEST_SKIPPED, 0);
	}
	K2_LINE(t, mot_get_speed, KHEP_KTEST_OK, mot_get_speed(KHEP_K2_MOTOR_LEFT));
	K2_LINE(t, mot_get_speed, KHEP_KTEST_OK, mot_get_speed(KHEP_K2_MOTOR_RIGHT));
	if (flags & KHEP_K2_KTEST_MOTORS) {
		/* Back to what the core last commanded. */
		int rc = hal_wheels_set_speed(left, right);

		K2_LINE(t, mot_new_speed_2m, rc < 0 ? KHEP_KTEST_FAILED : KHEP_KTEST_OK,
		        k2.wheels_rc);
	}
}

static void k2_test_ir_dump(struct k2_test *t)
{
	int32_t p = sens_get_pointer();
	unsigned i;

	if (p == 0 || (p & 1)) {
		K2_LINE(t, sens_get_pointer, KHEP_KTEST_FAILED, p);
		return;
	}
	K2_LINE(t, sens_get_pointer, KHEP_KTEST_OK, p);
	for (i = 0; i < KHEP_K2_IR_DUMP_WORDS; i++) {
		uintptr_t a = (uintptr_t)(uint32_t)p + 4u * i;

		k2_line(t, (uint16_t)(KHEP_K2_KTEST_IR_WORD_BASE + i), 0xFF, KHEP_KTEST_OK,
		        (int32_t) * (volatile const uint32_t *)a);
	}
}

int hal_self_test(uint8_t flags, hal_ktest_report_fn report, void *ctx)
{
	struct k2_test t = {report, ctx, 0};

	if (flags & KHEP_K2_KTEST_IR_DUMP) {
		k2_test_ir_dump(&t);
		return t.lines;
	}
	k2_test_boot(&t);
	k2_test_time(&t, flags);
	k2_test_sensors(&t);
	k2_test_leds(&t);
	k2_test_serial(&t);
	k2_test_motors(&t, flags);
	return t.lines;
}
