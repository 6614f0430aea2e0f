/*
 * hal/fake: scripted inputs, recorded outputs (see hal_fake.h). The one
 * static struct below is the fake board; tests reset it between cases.
 */
#include "hal_fake.h"

struct fake_fail {
	int err;
	unsigned count;
};

struct fake_board {
	uint32_t t_ms;
	int32_t left_pulses;
	int32_t right_pulses;
	uint16_t ir[KHEP_IR_COUNT];
	uint16_t ambient[KHEP_IR_COUNT];
	struct fake_fail fail_enc;
	struct fake_fail fail_ir;
	struct fake_fail fail_amb;
	struct fake_fail fail_wheels;

	uint8_t rx[HAL_FAKE_RX_BYTES];
	size_t rx_head;
	size_t rx_len;

	size_t tx_cap;
	uint8_t tx[HAL_FAKE_TX_BYTES];
	size_t tx_len;
	size_t tx_lost;
	unsigned tx_calls;

	struct hal_fake_wheel_cmd wheels[HAL_FAKE_WHEEL_CMDS];
	unsigned wheel_count;
	struct hal_fake_led_call leds[HAL_FAKE_LED_CALLS];
	unsigned led_count;
	bool led_on[2];

	unsigned self_test_lines;
	unsigned enc_reads;
	unsigned ir_reads;
	unsigned amb_reads;
	unsigned self_test_calls;
};

static struct fake_board fake;

void hal_fake_reset(void)
{
	size_t i;

	for (i = 0; i < sizeof(fake); i++) {
		((uint8_t *)&fake)[i] = 0;
	}
	fake.tx_cap = HAL_FAKE_TX_UNLIMITED;
	fake.self_test_lines = 4;
}

void hal_fake_set_millis(uint32_t t_ms)
{
	fake.t_ms = t_ms;
}

void hal_fake_advance_ms(uint32_t dt_ms)
{
	fake.t_ms += dt_ms;
}

/* Two's complement wrap without signed overflow. */
static int32_t wrap_add(int32_t a, int32_t b)
{
	uint32_t u = (uint32_t)a + (uint32_t)b;

	return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

void hal_fake_set_encoders(int32_t left_pulses, int32_t right_pulses)
{
	fake.left_pulses = left_pulses;
	fake.right_pulses = right_pulses;
}

void hal_fake_add_encoders(int32_t d_left_pulses, int32_t d_right_pulses)
{
	fake.left_pulses = wrap_add(fake.left_pulses, d_left_pulses);
	fake.right_pulses = wrap_add(fake.right_pulses, d_right_pulses);
}

void hal_fake_set_ir(const uint16_t ir[KHEP_IR_COUNT])
{
	unsigned i;

	for (i = 0; i < KHEP_IR_COUNT; i++) {
		fake.ir[i] = ir[i];
	}
}

void hal_fake_set_ambient(const uint16_t ambient[KHEP_IR_COUNT])
{
	unsigned i;

	for (i = 0; i < KHEP_IR_COUNT; i++) {
		fake.ambient[i] = ambient[i];
	}
}

static void set_fail(struct fake_fail *f, int err, unsigned count)
{
	f->err = err;
	f->count = count;
}

/* Returns the scripted error for this call, or 0. */
static int take_fail(struct fake_fail *f)
{
	if (f->count == 0) {
		return 0;
	}
	f->count--;
	return f->err;
}

void hal_fake_fail_encoders(int err, unsigned count)
{
	set_fail(&fake.fail_enc, err, count);
}

void hal_fake_fail_proximity(int err, unsigned count)
{
	set_fail(&fake.fail_ir, err, count);
}

void hal_fake_fail_ambient(int err, unsigned count)
{
	set_fail(&fake.fail_amb, err, count);
}

void hal_fake_fail_wheels(int err, unsigned count)
{
	set_fail(&fake.fail_wheels, err, count);
}

size_t hal_fake_rx_inject(const uint8_t *buf, size_t len)
{
	size_t i;

	for (i = 0; i < len && fake.rx_len < HAL_FAKE_RX_BYTES; i++) {
		fake.rx[(fake.rx_head + fake.rx_len) % HAL_FAKE_RX_BYTES] = buf[i];
		fake.rx_len++;
	}
	return i;
}

size_t hal_fake_rx_pending(void)
{
	return fake.rx_len;
}

void hal_fake_set_tx_capacity(size_t cap)
{
	fake.tx_cap = cap;
}

void hal_fake_set_self_test_lines(unsigned n)
{
	fake.self_test_lines = n <= 64 ? n : 64;
}

const uint8_t *hal_fake_tx_data(void)
{
	return fake.tx;
}

size_t hal_fake_tx_len(void)
{
	return fake.tx_len;
}

size_t hal_fake_tx_lost(void)
{
	return fake.tx_lost;
}

void hal_fake_tx_clear(void)
{
	fake.tx_len = 0;
	fake.tx_lost = 0;
}

unsigned hal_fake_tx_calls(void)
{
	return fake.tx_calls;
}

unsigned hal_fake_wheel_count(void)
{
	return fake.wheel_count < HAL_FAKE_WHEEL_CMDS ? fake.wheel_count : HAL_FAKE_WHEEL_CMDS;
}

struct hal_fake_wheel_cmd hal_fake_wheel_get(unsigned i)
{
	struct hal_fake_wheel_cmd none = {0, 0, 0};

	return i < hal_fake_wheel_count() ? fake.wheels[i] : none;
}

struct hal_fake_wheel_cmd hal_fake_wheel_last(void)
{
	struct hal_fake_wheel_cmd none = {0, 0, 0};
	unsigned n = hal_fake_wheel_count();

	return n > 0 ? fake.wheels[n - 1] : none;
}

unsigned hal_fake_led_count(void)
{
	return fake.led_count < HAL_FAKE_LED_CALLS ? fake.led_count : HAL_FAKE_LED_CALLS;
}

struct hal_fake_led_call hal_fake_led_get(unsigned i)
{
	struct hal_fake_led_call none = {0, 0, 0};

	return i < hal_fake_led_count() ? fake.leds[i] : none;
}

bool hal_fake_led_state(uint8_t led)
{
	return led < 2 && fake.led_on[led];
}

unsigned hal_fake_encoder_reads(void)
{
	return fake.enc_reads;
}

unsigned hal_fake_proximity_reads(void)
{
	return fake.ir_reads;
}

unsigned hal_fake_ambient_reads(void)
{
	return fake.amb_reads;
}

unsigned hal_fake_self_test_calls(void)
{
	return fake.self_test_calls;
}

/* ---- hal.h ---- */

uint32_t hal_millis(void)
{
	return fake.t_ms;
}

int hal_encoders_read(int32_t *left_pulses, int32_t *right_pulses)
{
	int err = take_fail(&fake.fail_enc);

	fake.enc_reads++;
	if (err != 0) {
		return err;
	}
	*left_pulses = fake.left_pulses;
	*right_pulses = fake.right_pulses;
	return 0;
}

static int read_array(struct fake_fail *f, const uint16_t *src, uint16_t *dst)
{
	int err = take_fail(f);
	unsigned i;

	if (err != 0) {
		return err;
	}
	for (i = 0; i < KHEP_IR_COUNT; i++) {
		dst[i] = src[i];
	}
	return 0;
}

int hal_proximity_read(uint16_t ir[KHEP_IR_COUNT])
{
	fake.ir_reads++;
	return read_array(&fake.fail_ir, fake.ir, ir);
}

int hal_ambient_read(uint16_t ambient[KHEP_IR_COUNT])
{
	fake.amb_reads++;
	return read_array(&fake.fail_amb, fake.ambient, ambient);
}

int hal_wheels_set_speed(int16_t left, int16_t right)
{
	unsigned i = fake.wheel_count;

	if (i < HAL_FAKE_WHEEL_CMDS) {
		fake.wheels[i].t_ms = fake.t_ms;
		fake.wheels[i].left = left;
		fake.wheels[i].right = right;
		fake.wheel_count++;
	}
	return take_fail(&fake.fail_wheels);
}

int hal_led_set(uint8_t led, uint8_t action)
{
	unsigned i = fake.led_count;

	if (i < HAL_FAKE_LED_CALLS) {
		fake.leds[i].t_ms = fake.t_ms;
		fake.leds[i].led = led;
		fake.leds[i].action = action;
		fake.led_count++;
	}
	if (led > 1 || action > KHEP_LED_TOGGLE) {
		return KHEP_EINVAL;
	}
	fake.led_on[led] = action == KHEP_LED_TOGGLE ? !fake.led_on[led] : action == KHEP_LED_ON;
	return 0;
}

size_t hal_serial_read(uint8_t *buf, size_t cap)
{
	size_t n = 0;

	while (n < cap && fake.rx_len > 0) {
		buf[n++] = fake.rx[fake.rx_head];
		fake.rx_head = (fake.rx_head + 1) % HAL_FAKE_RX_BYTES;
		fake.rx_len--;
	}
	return n;
}

size_t hal_serial_write(const uint8_t *buf, size_t len)
{
	size_t n = len < fake.tx_cap ? len : fake.tx_cap;
	size_t i;

	fake.tx_calls++;
	for (i = 0; i < n; i++) {
		if (fake.tx_len < HAL_FAKE_TX_BYTES) {
			fake.tx[fake.tx_len++] = buf[i];
		} else {
			fake.tx_lost++;
		}
	}
	return n;
}

uint8_t hal_board(void)
{
	return KHEP_BOARD_FAKE;
}

/*
 * Scripted self-test: line i reports function code 0x10 + i through trap
 * 0 (even i) or 6 (odd i) with result 100 + i; the last line stands for a
 * motor call and is SKIPPED unless flags bit 0 allows motion.
 */
int hal_self_test(uint8_t flags, hal_ktest_report_fn report, void *ctx)
{
	unsigned i;

	fake.self_test_calls++;
	for (i = 0; i < fake.self_test_lines; i++) {
		bool motor = i + 1 == fake.self_test_lines;
		uint8_t status = motor && !(flags & 1u) ? KHEP_KTEST_SKIPPED : KHEP_KTEST_OK;

		report(ctx, (uint16_t)(0x10u + i), (uint8_t)(i % 2 ? 6 : 0), status,
		       status == KHEP_KTEST_OK ? (int32_t)(100 + i) : 0);
	}
	return (int)fake.self_test_lines;
}
