/*
 * khep::odom against a double implementation of the same midpoint model,
 * over long seeded random drives, plus the exact cases: straight lines,
 * spin in place, counter wrap at INT32_MAX, jump rejection, parameter and
 * pose changes. The golden poses pin bit-identity: host and qemu-m68k must
 * reach exactly the same integers.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "khep/odom.h"
#include "khep_check.h"

#define TWO_PI 6.283185307179586476925
#define DRIVE_UM 100e6 /* 100 m of travel per random drive */

/* Where the golden drive ends (computed once, identical on every target). */
#define GOLDEN_X_UM 8571261
#define GOLDEN_Y_UM 3975101
#define GOLDEN_HEADING 54230u

static const struct khep_odom_params nominal = {53000u, 80000u};

static uint32_t rng_state = 0x9E3779B9u;

/* xorshift32, Marsaglia 2003: identical on every target. */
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

struct ref {
	double x_um;
	double y_um;
	double th_rad;
};

static void ref_step(struct ref *r, const struct khep_odom_params *p, int32_t dl, int32_t dr)
{
	double sl = dl * (p->pulse_nm / 1000.0);
	double sr = dr * (p->pulse_nm / 1000.0);
	double dth = (sr - sl) / p->wheel_base_um;
	double mid = r->th_rad + dth / 2;

	r->x_um += (sl + sr) / 2 * cos(mid);
	r->y_um += (sl + sr) / 2 * sin(mid);
	r->th_rad += dth;
}

/* Heading error in mrad, wrapped into (-pi, pi]. */
static double heading_err_mrad(angle16_t h, double th_rad)
{
	double d = fmod(h * TWO_PI / 65536.0 - th_rad, TWO_PI);

	if (d > TWO_PI / 2) {
		d -= TWO_PI;
	}
	if (d <= -TWO_PI / 2) {
		d += TWO_PI;
	}
	return fabs(d) * 1000.0;
}

static void must_update(struct khep_odom *o, int32_t l, int32_t r)
{
	KCHECK_EQ_I(khep_odom_update(o, l, r), 0);
}

/* Wrapping counter arithmetic without signed overflow. */
static int32_t add_wrap(int32_t c, int32_t d)
{
	uint32_t u = (uint32_t)c + (uint32_t)d;

	return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

struct drive_result {
	double max_pos_um;
	double max_heading_mrad;
	int32_t x_um;
	int32_t y_um;
	angle16_t heading;
	long steps;
};

/*
 * Random segments of constant wheel speeds (up to the robot's +-127 pulses
 * per 10 ms, 20 ms a step) until DRIVE_UM of travel; counters start near
 * the int32 wrap so that it is crossed.
 */
static struct drive_result random_drive(const struct khep_odom_params *p)
{
	struct drive_result res = {0, 0, 0, 0, 0, 0};
	struct khep_odom o;
	struct ref r = {0, 0, 0};
	int32_t left = INT32_MAX - rng_range(0, 100000);
	int32_t right = INT32_MIN + rng_range(0, 100000);
	double travelled_um = 0;

	khep_odom_init(&o, p, left, right);
	while (travelled_um < DRIVE_UM) {
		int32_t vl = rng_range(-254, 254);
		int32_t vr = rng_range(-254, 254);
		int32_t n = rng_range(5, 300);
		int32_t i;

		if (rng() % 4u == 0) {
			vr = vl; /* straight segments are common */
		}
		for (i = 0; i < n; i++) {
			int32_t x;
			int32_t y;
			angle16_t h;
			double e;

			left = add_wrap(left, vl);
			right = add_wrap(right, vr);
			must_update(&o, left, right);
			ref_step(&r, p, vl, vr);
			travelled_um += fabs((double)(vl + vr)) / 2 * (p->pulse_nm / 1000.0);
			khep_odom_pose(&o, &x, &y, &h);
			e = hypot(x - r.x_um, y - r.y_um);
			if (e > res.max_pos_um) {
				res.max_pos_um = e;
			}
			e = heading_err_mrad(h, r.th_rad);
			if (e > res.max_heading_mrad) {
				res.max_heading_mrad = e;
			}
			res.steps++;
		}
	}
	khep_odom_pose(&o, &res.x_um, &res.y_um, &res.heading);
	return res;
}

static void test_random_drives_against_double(void)
{
	static const struct khep_odom_params geoms[] = {
	        {53000u, 80000u},
	        {52500u, 83333u},
	        {56000u, 50000u},
	        {50000u, 120000u},
	};
	double max_pos = 0;
	double max_h = 0;
	long steps = 0;
	size_t g;
	int k;

	rng_state = 0x9E3779B9u;
	for (g = 0; g < KCHECK_COUNT(geoms); g++) {
		for (k = 0; k < 3; k++) {
			struct drive_result d = random_drive(&geoms[g]);

			steps += d.steps;
			if (d.max_pos_um > max_pos) {
				max_pos = d.max_pos_um;
			}
			if (d.max_heading_mrad > max_h) {
				max_h = d.max_heading_mrad;
			}
		}
	}
	printf("  %d drives of 100 m (%ld steps): max position error %.4f mm, "
	       "max heading error %.4f mrad\n",
	       (int)(KCHECK_COUNT(geoms) * 3), steps, max_pos / 1000.0, max_h);
	KCHECK(max_pos <= 1000.0); /* 1 mm over 100 m */
	KCHECK(max_h <= 0.05);     /* the output rounding to angle16 is 0.048 mrad */
}

/* Bit-identity across targets: this drive must end on these integers everywhere. */
static void test_golden_drive(void)
{
	struct drive_result d;

	rng_state = 0x12345678u;
	d = random_drive(&nominal);
	printf("  golden drive: x %ld um, y %ld um, heading %u\n", (long)d.x_um, (long)d.y_um,
	       (unsigned)d.heading);
	KCHECK_EQ_I(d.x_um, GOLDEN_X_UM);
	KCHECK_EQ_I(d.y_um, GOLDEN_Y_UM);
	KCHECK_EQ_U(d.heading, GOLDEN_HEADING);
}

static void test_straight_line(void)
{
	struct khep_odom o;
	int32_t x;
	int32_t y;
	angle16_t h;
	int32_t i;

	khep_odom_init(&o, &nominal, 0, 0);
	for (i = 1; i <= 10000; i++) {
		must_update(&o, i * 100, i * 100);
	}
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, 80000000); /* 1e6 pulses of 80 um: exactly 80 m */
	KCHECK_EQ_I(y, 0);
	KCHECK_EQ_U(h, 0);

	/* Along +y and backwards along -x: exact too, cos/sin are 0 and +-1. */
	khep_odom_set_pose(&o, 0, 0, ANGLE16_QUARTER_TURN);
	must_update(&o, 1000000 + 12500, 1000000 + 12500);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, 0);
	KCHECK_EQ_I(y, 1000000);
	KCHECK_EQ_U(h, ANGLE16_QUARTER_TURN);
	khep_odom_set_pose(&o, 0, 0, ANGLE16_HALF_TURN);
	must_update(&o, 1025000, 1025000);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, -1000000);
	KCHECK_EQ_I(y, 0);

	/* 45 degrees: within a micrometre of the exact 1/sqrt(2). */
	khep_odom_set_pose(&o, 0, 0, 0x2000);
	for (i = 1; i <= 10000; i++) {
		must_update(&o, 1025000 + i * 100, 1025000 + i * 100);
	}
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK(fabs(x - 80e6 / sqrt(2.0)) <= 1.0 + 80e6 * 5e-6);
	KCHECK(x == y);
	KCHECK_EQ_U(h, 0x2000);
}

static void test_spin_in_place(void)
{
	struct khep_odom o;
	struct ref r = {0, 0, 0};
	int32_t x;
	int32_t y;
	angle16_t h;
	int32_t i;

	khep_odom_init(&o, &nominal, 0, 0);
	for (i = 1; i <= 5000; i++) {
		must_update(&o, -i * 7, i * 7);
		ref_step(&r, &nominal, -7, 7);
	}
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, 0);
	KCHECK_EQ_I(y, 0);
	KCHECK(heading_err_mrad(h, r.th_rad) <= 0.05);
	/* Spinning back lands exactly on the start: no rounding per step. */
	for (i = 4999; i >= 0; i--) {
		must_update(&o, -i * 7, i * 7);
	}
	KCHECK_EQ_U(o.heading_q56 & 0x00FFFFFFFFFFFFFFull, 0);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_U(h, 0);
}

static void test_counter_wrap(void)
{
	struct khep_odom a;
	struct khep_odom b;
	int32_t ax, ay, bx, by;
	angle16_t ah, bh;
	int32_t l = INT32_MAX - 1000;
	int32_t r = INT32_MIN + 1000; /* right wraps the other way */
	int32_t i;

	khep_odom_init(&a, &nominal, l, r);
	khep_odom_init(&b, &nominal, 0, 0);
	for (i = 1; i <= 100; i++) {
		l = add_wrap(l, 150);
		r = add_wrap(r, -90);
		must_update(&a, l, r);
		must_update(&b, i * 150, i * -90);
	}
	khep_odom_pose(&a, &ax, &ay, &ah);
	khep_odom_pose(&b, &bx, &by, &bh);
	KCHECK(l < 0 && r > 0); /* both counters really wrapped */
	KCHECK_EQ_I(ax, bx);
	KCHECK_EQ_I(ay, by);
	KCHECK_EQ_U(ah, bh);
	KCHECK(ax != 0);
}

static void test_jump_rejected(void)
{
	struct khep_odom o;
	int32_t x;
	int32_t y;
	angle16_t h;

	khep_odom_init(&o, &nominal, 0, 0);
	must_update(&o, KHEP_ODOM_MAX_STEP_PULSES, KHEP_ODOM_MAX_STEP_PULSES);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, KHEP_ODOM_MAX_STEP_PULSES * 80);
	/* One wheel jumps by one pulse too many: dropped, pose unchanged. */
	KCHECK_EQ_I(
	        khep_odom_update(&o, KHEP_ODOM_MAX_STEP_PULSES, 2 * KHEP_ODOM_MAX_STEP_PULSES + 1),
	        KHEP_ERANGE);
	KCHECK_EQ_I(khep_odom_update(&o, -2000000000, 0), KHEP_ERANGE);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, KHEP_ODOM_MAX_STEP_PULSES * 80);
	KCHECK_EQ_I(y, 0);
	KCHECK_EQ_U(h, 0);
	/* The rejected counters are the new reference (a reset robot restarts). */
	must_update(&o, -2000000000 + 10, 10);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, KHEP_ODOM_MAX_STEP_PULSES * 80 + 800);
}

static void test_params_and_pose(void)
{
	struct khep_odom o;
	struct khep_odom_params bad = {10u, 999999u};
	int32_t x;
	int32_t y;
	angle16_t h;

	khep_odom_init(&o, &nominal, 5, 5);
	khep_odom_set_pose(&o, -123456, 654321, 0x1234);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, -123456);
	KCHECK_EQ_I(y, 654321);
	KCHECK_EQ_U(h, 0x1234);
	khep_odom_set_pose(&o, INT32_MIN, INT32_MAX, 0xFFFF);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, INT32_MIN);
	KCHECK_EQ_I(y, INT32_MAX);
	KCHECK_EQ_U(h, 0xFFFF);
	/* Past the int32 range the output saturates, it never wraps. */
	khep_odom_set_pose(&o, INT32_MAX - 10, INT32_MIN + 10, 0xE000);
	must_update(&o, 5 + 1000, 5 + 1000);
	khep_odom_pose(&o, &x, &y, NULL);
	KCHECK_EQ_I(x, INT32_MAX);
	KCHECK_EQ_I(y, INT32_MIN);

	khep_odom_set_pose(&o, 0, 0, 0);
	khep_odom_set_params(&o, &bad);
	KCHECK_EQ_U(o.params.wheel_base_um, KHEP_ODOM_WHEEL_BASE_MIN_UM);
	KCHECK_EQ_U(o.params.pulse_nm, KHEP_ODOM_PULSE_MAX_NM);
	/* New geometry from the next step on; the pose is kept. */
	khep_odom_set_params(&o, &nominal);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, 0);
	must_update(&o, 2005, 2005);
	khep_odom_set_params(&o, &(struct khep_odom_params){53000u, 100000u});
	must_update(&o, 3005, 3005);
	khep_odom_pose(&o, &x, &y, &h);
	KCHECK_EQ_I(x, 1000 * 80 + 1000 * 100);
}

int main(void)
{
	static const struct kcheck_case cases[] = {
	        KCASE(test_straight_line),   KCASE(test_spin_in_place),
	        KCASE(test_counter_wrap),    KCASE(test_jump_rejected),
	        KCASE(test_params_and_pose), KCASE(test_random_drives_against_double),
	        KCASE(test_golden_drive),
	};

	return kcheck_run("test_odom", cases, KCHECK_COUNT(cases));
}
