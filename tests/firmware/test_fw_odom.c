/*
 * Odometry through the core: encoder counters on hal/fake -> the shared
 * integrator (khep/odom.h) -> the pose in TELEMETRY. Straight line, spin in
 * place, counter wrap at the int32 limits, jumps, run-time geometry, and a
 * long seeded random drive against a double reference of the same model.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "fw_harness.h"

static struct fwh h;

#define PI 3.14159265358979323846

/* Double reference: midpoint-heading differential drive, exact trig. */
struct ref {
	double x_mm;
	double y_mm;
	double th_rad;
	double base_mm;
	double pulse_mm;
};

static void ref_step(struct ref *r, int32_t dl, int32_t dr)
{
	double sl = dl * r->pulse_mm;
	double sr = dr * r->pulse_mm;
	double dth = (sr - sl) / r->base_mm;

	r->x_mm += (sl + sr) / 2.0 * cos(r->th_rad + dth / 2.0);
	r->y_mm += (sl + sr) / 2.0 * sin(r->th_rad + dth / 2.0);
	r->th_rad += dth;
}

/* Heading error in binary-angle units (65536 a turn), wrapped to +-32768. */
static double heading_err(const struct ref *r, uint16_t heading)
{
	double want = r->th_rad / (2.0 * PI) * 65536.0;
	double d = fmod((double)heading - want, 65536.0);

	if (d > 32768.0) {
		d -= 65536.0;
	} else if (d < -32768.0) {
		d += 65536.0;
	}
	return d;
}

static struct fw_pose pose_now(void)
{
	struct fw_pose p;

	fw_odom_pose(&h.fw.odom, &p);
	return p;
}

/* Two still ticks (so one TELEMETRY slot passes), then the last TELEMETRY. */
static struct khep_telemetry last_telemetry(void)
{
	static struct khep_frame f[FWH_MAX_FRAMES];
	struct khep_telemetry t = {0};
	size_t n;

	fwh_run(&h, 20, 10);
	n = fwh_collect(&h, KHEP_MSG_TELEMETRY, f, FWH_MAX_FRAMES);

	assert_true(n > 0 && n <= FWH_MAX_FRAMES);
	assert_int_equal(khep_telemetry_unpack(&t, f[n - 1].payload, f[n - 1].len), 0);
	return t;
}

/* Wheels at fixed speeds (set directly on the plant) for ticks ticks. */
static void drive(int32_t left, int32_t right, unsigned ticks, struct ref *r)
{
	unsigned i;

	for (i = 0; i < ticks; i++) {
		hal_fake_advance_ms(10);
		hal_fake_add_encoders(left, right);
		if (r) {
			ref_step(r, left, right);
		}
		fwh_step(&h);
	}
}

static void test_odom_straight_line(void **state)
{
	struct khep_telemetry t;

	(void)state;
	fwh_boot(&h, 0);
	/* 1000 ticks at 50 pulses: 50000 pulses * 80 um = 4 m. */
	drive(50, 50, 1000, NULL);
	t = last_telemetry();
	assert_int_equal(t.left_pulses, 50000);
	assert_int_equal(t.right_pulses, 50000);
	assert_int_equal(t.x_um, 4000000);
	assert_int_equal(t.y_um, 0);
	assert_int_equal(t.heading, 0);
	/* Backwards the same distance: back at the origin. */
	drive(-25, -25, 2000, NULL);
	t = last_telemetry();
	assert_int_equal(t.x_um, 0);
	assert_int_equal(t.y_um, 0);
	assert_int_equal(t.heading, 0);
}

static void test_odom_spin_in_place(void **state)
{
	struct ref r = {0, 0, 0, 53.0, 0.08};
	struct fw_pose p;
	unsigned quarter;

	(void)state;
	fwh_boot(&h, 0);
	/*
	 * One turn is pi * 53 mm of wheel travel each way, 2081.3 pulses;
	 * drive 4 x 520 pulses a wheel and check each quarter.
	 */
	for (quarter = 1; quarter <= 4; quarter++) {
		drive(-10, 10, 52, &r);
		p = pose_now();
		assert_true(fabs(heading_err(&r, p.heading)) <= 1.0);
		assert_true(abs(p.x_um) <= 1 && abs(p.y_um) <= 1);
	}
	/* 2080 of 2081.3 pulses: just short of a full turn, i.e. near 65536. */
	assert_true(p.heading > 65450);
	/* Counter-clockwise is positive: a little more passes through 0. */
	drive(-1, 1, 2, &r);
	p = pose_now();
	assert_true(p.heading < 40);
	assert_true(fabs(heading_err(&r, p.heading)) <= 1.0);
	/* Clockwise spin: the heading runs the other way. */
	drive(5, -5, 104, &r);
	p = pose_now();
	assert_true(fabs(heading_err(&r, p.heading)) <= 1.0);
	assert_true(p.heading > 49152 && p.heading < 65536);
}

/* Counters start just below INT32_MAX and wrap to INT32_MIN on the way. */
static void test_odom_counter_wrap(void **state)
{
	struct khep_telemetry t;

	(void)state;
	fwh_boot_counts(&h, 0, 2147483647 - 1000, -2147483647 - 1 + 1000);
	drive(100, -100, 40, NULL); /* left forward through +max, right back through min */
	t = last_telemetry();
	assert_int_equal(t.left_pulses, -2147483647 - 1 + 2999);
	assert_int_equal(t.right_pulses, 2147483647 - 2999);
	assert_false(t.status & KHEP_STATUS_ODOM_JUMP);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0);
	/* Spin: 4000 pulses of difference each way = 1.92 turns. */
	{
		struct ref r = {0, 0, 0, 53.0, 0.08};
		struct fw_pose p = pose_now();

		ref_step(&r, 4000, -4000);
		assert_true(fabs(heading_err(&r, p.heading)) <= 1.0);
		assert_true(abs(p.x_um) <= 1 && abs(p.y_um) <= 1);
	}
}

static void test_odom_jump_refused_and_reported(void **state)
{
	struct khep_frame f;
	struct khep_fault fault = {0};
	struct khep_telemetry t;
	struct fw_pose before;

	(void)state;
	fwh_boot(&h, 0);
	drive(10, 10, 10, NULL);
	before = pose_now();
	fwh_skip_all(&h);
	hal_fake_add_encoders(0, 20000);
	fwh_run(&h, 10, 10);
	assert_int_equal(pose_now().x_um, before.x_um);
	assert_int_equal(pose_now().heading, before.heading);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_FAULT, &f, 1), 1);
	assert_int_equal(khep_fault_unpack(&fault, f.payload, f.len), 0);
	assert_int_equal(fault.code, KHEP_FAULT_ODOM_JUMP);
	assert_int_equal(fault.detail, 1); /* right wheel */
	assert_int_equal(fault.count, 1);
	t = last_telemetry();
	assert_true(t.status & KHEP_STATUS_ODOM_JUMP);
	/* Measured from the new reference afterwards; the flag was reported once. */
	drive(10, 10, 10, NULL);
	t = last_telemetry();
	assert_false(t.status & KHEP_STATUS_ODOM_JUMP);
	assert_int_equal(t.x_um, before.x_um + 100 * 80);

	hal_fake_add_encoders(-16385, 0);
	fwh_run(&h, 10, 10);
	assert_int_equal(fwh_collect(&h, KHEP_MSG_FAULT, &f, 1), 1);
	assert_int_equal(khep_fault_unpack(&fault, f.payload, f.len), 0);
	assert_int_equal(fault.detail, 0); /* left wheel */
	assert_int_equal(fault.count, 2);
}

/* A failed read at boot: the first good read is the reference, not a jump. */
static void test_odom_encoder_failure_at_boot(void **state)
{
	struct khep_telemetry t;

	(void)state;
	hal_fake_reset();
	hal_fake_set_encoders(123456, -654321);
	hal_fake_fail_encoders(KHEP_ETIMEOUT, 3);
	h.tx_pos = 0;
	khep_parser_init(&h.tx_parser);
	h.tx_pending = false;
	fw_init(&h.fw);
	t = last_telemetry(); /* reads 2 and 3 fail too */
	assert_true(t.status & KHEP_STATUS_SENSOR);
	drive(10, 10, 5, NULL);
	t = last_telemetry();
	assert_false(t.status & (KHEP_STATUS_ODOM_JUMP | KHEP_STATUS_SENSOR));
	/* The first good read came one tick before the 5 driven. */
	assert_int_equal(t.x_um, 5 * 10 * 80);
	assert_int_equal(fwh_count(&h, KHEP_MSG_FAULT), 0);
}

static void test_odom_geometry_set_at_run_time(void **state)
{
	struct khep_set_config c = {26500, 40000 + 40000, 0, 0, 0};
	uint8_t buf[KHEP_SET_CONFIG_LEN];
	struct ref r = {0, 0, 0, 26.5, 0.08};
	struct fw_pose p;

	(void)state;
	fwh_boot(&h, 0);
	/* 26500 um is below the SET_CONFIG range: refused, geometry kept. */
	(void)fwh_send(&h, KHEP_MSG_SET_CONFIG, buf, (uint8_t)khep_set_config_pack(&c, buf));
	fwh_step(&h);
	c.wheel_base_um = 60000;
	c.pulse_nm = 100000;
	(void)fwh_send(&h, KHEP_MSG_SET_CONFIG, buf, (uint8_t)khep_set_config_pack(&c, buf));
	fwh_step(&h);
	r.base_mm = 60.0;
	r.pulse_mm = 0.1;
	drive(-7, 7, 100, &r);
	drive(20, 20, 50, &r);
	p = pose_now();
	assert_true(fabs(heading_err(&r, p.heading)) <= 1.0);
	assert_true(fabs(p.x_um - r.x_mm * 1000.0) <= 2.0);
	assert_true(fabs(p.y_um - r.y_mm * 1000.0) <= 2.0);
}

static uint32_t rng_state;

/* xorshift32 (Marsaglia 2003), seeded: the drive is the same every run. */
static uint32_t rng(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 17;
	rng_state ^= rng_state << 5;
	return rng_state;
}

static int32_t rng_range(int32_t lo, int32_t hi)
{
	return lo + (int32_t)(rng() % (uint32_t)(hi - lo + 1));
}

/*
 * 20 minutes of robot time, 120000 ticks: a new random wheel pair every
 * 0.1..2 s (speeds -60..60 pulses per 10 ms, with a 1-pulse jitter a tick),
 * encoders starting near the int32 wrap. The pose is compared with the
 * double reference after every tick.
 */
static void test_odom_random_drive_against_double(void **state)
{
	struct ref r = {0, 0, 0, 53.0, 0.08};
	double max_pos_um = 0;
	double max_head = 0;
	double dist_mm = 0;
	int32_t left = 0;
	int32_t right = 0;
	unsigned hold = 0;
	unsigned i;
	struct khep_telemetry t;
	struct fw_pose p;

	(void)state;
	rng_state = 0x2545F491u;
	fwh_boot_counts(&h, 0, 2147480000, -2147480000);
	for (i = 0; i < 120000; i++) {
		int32_t dl;
		int32_t dr;
		double e;

		if (hold == 0) {
			left = rng_range(-60, 60);
			right = rng_range(-60, 60);
			hold = (unsigned)rng_range(10, 200);
		}
		hold--;
		dl = left + rng_range(-1, 1);
		dr = right + rng_range(-1, 1);
		hal_fake_advance_ms(10);
		hal_fake_add_encoders(dl, dr);
		ref_step(&r, dl, dr);
		dist_mm += fabs((dl + dr) * 0.04);
		fwh_step(&h);
		p = pose_now();
		e = hypot(p.x_um - r.x_mm * 1000.0, p.y_um - r.y_mm * 1000.0);
		max_pos_um = e > max_pos_um ? e : max_pos_um;
		e = fabs(heading_err(&r, p.heading));
		max_head = e > max_head ? e : max_head;
		if (i % 4096 == 0) {
			fwh_skip_all(&h); /* keep the TX record small */
			hal_fake_tx_clear();
			h.tx_pos = 0;
		}
	}
	t = last_telemetry();
	p = pose_now();
	assert_int_equal(t.x_um, p.x_um);
	assert_int_equal(t.y_um, p.y_um);
	assert_int_equal(t.heading, p.heading);
	printf("odometry vs double over %.1f m (%u ticks): max position error %.1f um "
	       "(%.2g of the distance), max heading error %.2f units (1/65536 turn)\n",
	       dist_mm / 1000.0, i, max_pos_um, max_pos_um / (dist_mm * 1000.0), max_head);
	/* Rounding to whole um and angle units, plus 1e-6 of the distance (odom.h: 5e-6). */
	assert_true(max_head <= 1.0);
	assert_true(max_pos_um <= 1.0 + 1e-6 * dist_mm * 1000.0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
	        cmocka_unit_test(test_odom_straight_line),
	        cmocka_unit_test(test_odom_spin_in_place),
	        cmocka_unit_test(test_odom_counter_wrap),
	        cmocka_unit_test(test_odom_jump_refused_and_reported),
	        cmocka_unit_test(test_odom_encoder_failure_at_boot),
	        cmocka_unit_test(test_odom_geometry_set_at_run_time),
	        cmocka_unit_test(test_odom_random_drive_against_double),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
