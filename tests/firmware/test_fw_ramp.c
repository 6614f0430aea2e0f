/*
 * Wheel set points: clamping to speed_max, the accel_max ramp per tick,
 * immediate stops, retries when the board refuses a command.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "fw_harness.h"

static struct fwh h;

/* Booted at 0 ms; the boot step already ran the tick at 0, the next is at 10. */
static int setup(void **state)
{
	(void)state;
	fwh_boot(&h, 0);
	return 0;
}

/* Also switches the watchdog off: these tests run longer than 500 ms. */
static void set_config(uint16_t speed_max, uint16_t accel_max)
{
	struct khep_set_config m = {0, 0, 0xFFFF, speed_max, accel_max};
	uint8_t buf[KHEP_SET_CONFIG_LEN];

	(void)fwh_send(&h, KHEP_MSG_SET_CONFIG, buf, (uint8_t)khep_set_config_pack(&m, buf));
	fwh_step(&h);
}

/* The wheel commands recorded from index first on must equal want[]. */
static void expect_cmds(unsigned first, const int16_t (*want)[2], unsigned n, uint32_t t0_ms)
{
	unsigned i;

	assert_int_equal(hal_fake_wheel_count() - first, n);
	for (i = 0; i < n; i++) {
		struct hal_fake_wheel_cmd w = hal_fake_wheel_get(first + i);

		assert_int_equal(w.left, want[i][0]);
		assert_int_equal(w.right, want[i][1]);
		assert_int_equal(w.t_ms, t0_ms + 10 * i); /* one step a tick */
	}
}

static void test_ramp_up_by_accel_per_tick(void **state)
{
	static const int16_t want[][2] = {
	        {8, -8},   {16, -16}, {24, -24}, {32, -32}, {40, -40}, {48, -48},   {56, -56},
	        {64, -64}, {72, -72}, {80, -80}, {88, -88}, {96, -96}, {100, -100},
	};
	unsigned first;

	(void)state;
	fwh_run(&h, 3, 1);
	first = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, 100, -100);
	fwh_run(&h, 500, 1);
	/* First step at the first tick after the frame (10 ms), none once there. */
	expect_cmds(first, want, 13, 10);
}

static void test_ramp_each_wheel_alone_and_reversal(void **state)
{
	static const int16_t up[][2] = {{8, 8}, {16, 16}, {24, 20}, {30, 20}};
	static const int16_t rev[][2] = {{22, 12},   {14, 4},    {6, -4},   {-2, -12},
	                                 {-10, -20}, {-18, -20}, {-20, -20}};
	unsigned first;

	(void)state;
	first = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, 30, 20);
	fwh_step(&h);
	fwh_run(&h, 200, 1);
	expect_cmds(first, up, 4, 10);
	first = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, -20, -20);
	fwh_step(&h);
	fwh_run(&h, 200, 1);
	expect_cmds(first, rev, 7, 210);
}

static void test_accel_settable(void **state)
{
	static const int16_t fast[][2] = {{127, -127}};
	static const int16_t slow[][2] = {{126, -126}, {125, -125}, {124, -124}};
	unsigned first;

	(void)state;
	set_config(0, 255);
	first = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, 127, -127);
	fwh_step(&h);
	fwh_run(&h, 100, 1);
	expect_cmds(first, fast, 1, 10);
	set_config(0, 1);
	first = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, 0, 0);
	fwh_step(&h);
	fwh_run(&h, 30, 1);
	expect_cmds(first, slow, 3, 110);
	fwh_run(&h, 2000, 10);
	assert_int_equal(hal_fake_wheel_last().left, 0);
	assert_int_equal(hal_fake_wheel_last().t_ms, 100 + 127 * 10);
}

static void test_clamped_set_point_is_ramped_to_the_limit(void **state)
{
	(void)state;
	(void)fwh_set_speed(&h, 1000, -32768);
	fwh_run(&h, 400, 1);
	assert_int_equal(hal_fake_wheel_last().left, 127);
	assert_int_equal(hal_fake_wheel_last().right, -127);
	set_config(50, 0);
	(void)fwh_set_speed(&h, 60, -49);
	fwh_run(&h, 400, 1);
	assert_int_equal(hal_fake_wheel_last().left, 50);
	assert_int_equal(hal_fake_wheel_last().right, -49);
}

static void test_stop_interrupts_a_ramp(void **state)
{
	struct khep_stop s = {KHEP_STOP_HOST};
	uint8_t buf[KHEP_STOP_LEN];
	unsigned n;

	(void)state;
	(void)fwh_set_speed(&h, 120, 120);
	fwh_run(&h, 45, 1);
	assert_true(hal_fake_wheel_last().left < 120);
	(void)fwh_send(&h, KHEP_MSG_STOP, buf, (uint8_t)khep_stop_pack(&s, buf));
	fwh_step(&h);
	n = hal_fake_wheel_count();
	assert_int_equal(hal_fake_wheel_last().left, 0);
	fwh_run(&h, 500, 1);
	/* No ramp continues after the stop. */
	assert_int_equal(hal_fake_wheel_count(), n);
}

/* A refused command is sent again at the next tick until the board takes it. */
static void test_refused_wheel_command_is_retried(void **state)
{
	unsigned n;

	(void)state;
	set_config(0, 255);
	hal_fake_fail_wheels(KHEP_EBUSY, 2);
	n = hal_fake_wheel_count();
	(void)fwh_set_speed(&h, 50, 50);
	fwh_step(&h);
	fwh_run(&h, 100, 1);
	assert_int_equal(hal_fake_wheel_count() - n, 3);
	assert_int_equal(hal_fake_wheel_get(n + 2).left, 50);
	assert_int_equal(hal_fake_wheel_get(n + 2).t_ms, 30);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test_setup(test_ramp_up_by_accel_per_tick, setup),
	        cmocka_unit_test_setup(test_ramp_each_wheel_alone_and_reversal, setup),
	        cmocka_unit_test_setup(test_accel_settable, setup),
	        cmocka_unit_test_setup(test_clamped_set_point_is_ramped_to_the_limit, setup),
	        cmocka_unit_test_setup(test_stop_interrupts_a_ramp, setup),
	        cmocka_unit_test_setup(test_refused_wheel_command_is_retried, setup),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
