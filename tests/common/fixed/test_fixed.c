/*
 * khep::fixed against a double reference, within the bounds fixed.h states.
 * Exhaustive over all 65536 angles for sin, cos and to_mrad; seeded random
 * sweeps (log-uniform magnitudes, so small and huge operands both appear)
 * for the rest. Prints the largest error seen per function, in LSB.
 * Exactly rounded operations are also compared for equality with an
 * integer reference, which pins the halves-away-from-zero rule.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "khep/fixed.h"
#include "khep_check.h"

#define SWEEP 200000
#define TWO_PI 6.283185307179586476925

static uint32_t rng_state = 0x2545F491u;

/* xorshift32, Marsaglia 2003: no multiply, identical on every target. */
static uint32_t rng(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 17;
	rng_state ^= rng_state << 5;
	return rng_state;
}

/* Log-uniform magnitude with a random sign: every bit length equally likely. */
static int32_t rng_i32(void)
{
	uint32_t m = rng() >> (rng() % 32u);
	uint32_t u = (rng() & 1u) ? 0u - m : m;

	return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

static double round_away(double v)
{
	return v < 0 ? -floor(-v + 0.5) : floor(v + 0.5);
}

static double clamp32(double v)
{
	if (v > 2147483647.0) {
		return 2147483647.0;
	}
	if (v < -2147483648.0) {
		return -2147483648.0;
	}
	return v;
}

/* Wrap an angle difference into (-32768, 32768] angle16 LSB. */
static double wrap_lsb(double d)
{
	d = fmod(d, 65536.0);
	if (d > 32768.0) {
		d -= 65536.0;
	}
	if (d <= -32768.0) {
		d += 65536.0;
	}
	return d;
}

static void report(const char *fn, double max_err, const char *unit)
{
	printf("  max error %-22s %.6f %s\n", fn, max_err, unit);
}

static void test_int_conversions(void)
{
	double max_err = 0;
	int i;

	KCHECK_EQ_I(q16_16_from_int(1), Q16_16_ONE);
	KCHECK_EQ_I(q16_16_from_int(-32768), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_from_int(32768), Q16_16_MIN); /* wraps */
	KCHECK_EQ_I(q16_16_to_int_round(Q16_16(2.5)), 3);
	KCHECK_EQ_I(q16_16_to_int_round(Q16_16(-2.5)), -3);
	KCHECK_EQ_I(q16_16_to_int_round(Q16_16(-2.49998)), -2);
	KCHECK_EQ_I(q16_16_to_int_round(Q16_16_MAX), 32768);
	KCHECK_EQ_I(q16_16_to_int_round(Q16_16_MIN), -32768);
	for (i = 0; i < SWEEP; i++) {
		int32_t v = rng_i32();
		double ref = v / 65536.0;
		int32_t r = q16_16_to_int_round(v);
		double err = fabs(r - ref);

		KCHECK(r == (int32_t)round_away(ref));
		if (err > max_err) {
			max_err = err;
		}
		if ((int16_t)(v >> 16) == v >> 16) {
			KCHECK_EQ_I(q16_16_to_int_round(q16_16_from_int(v >> 16)), v >> 16);
		}
	}
	report("q16_16_to_int_round", max_err, "LSB of int (bound 0.5)");
	KCHECK(max_err <= 0.5);
}

static void test_add_sub_sat(void)
{
	int i;

	KCHECK_EQ_I(q16_16_add_sat(Q16_16_MAX, 1), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_add_sat(Q16_16_MIN, -1), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_sub_sat(Q16_16_MIN, 1), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_sub_sat(0, Q16_16_MIN), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_sub_sat(-1, Q16_16_MIN), Q16_16_MAX);
	for (i = 0; i < SWEEP; i++) {
		int32_t a = rng_i32();
		int32_t b = rng_i32();

		KCHECK((double)q16_16_add_sat(a, b) == clamp32((double)a + b));
		KCHECK((double)q16_16_sub_sat(a, b) == clamp32((double)a - b));
	}
	report("q16_16_add_sat/sub_sat", 0, "LSB (exact)");
}

/* Exact integer reference: |a||b| / 2^shift, rounded half up, signed. */
static int64_t ref_mul_exact(int64_t a, int64_t b, int shift)
{
	uint64_t ua = (uint64_t)(a < 0 ? -a : a);
	uint64_t ub = (uint64_t)(b < 0 ? -b : b);
	int64_t m = (int64_t)((ua * ub + ((uint64_t)1 << (shift - 1))) >> shift);

	return ((a < 0) != (b < 0)) ? -m : m;
}

static void test_mul(void)
{
	double max_err = 0;
	double max_err_sat = 0;
	int i;

	KCHECK_EQ_I(q16_16_mul(Q16_16(1.5), Q16_16(-2.0)), Q16_16(-3.0));
	KCHECK_EQ_I(q16_16_mul(1, 0x8000), 1);   /* 0.5 LSB rounds away */
	KCHECK_EQ_I(q16_16_mul(-1, 0x8000), -1); /* symmetric */
	KCHECK_EQ_I(q16_16_mul(1, 0x7FFF), 0);
	KCHECK_EQ_I(q16_16_mul_sat(Q16_16(200.0), Q16_16(200.0)), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_mul_sat(Q16_16(-200.0), Q16_16(200.0)), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_mul_sat(Q16_16_MIN, Q16_16_ONE), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_mul_sat(Q16_16_MIN, -Q16_16_ONE), Q16_16_MAX);
	for (i = 0; i < SWEEP; i++) {
		int32_t a = rng_i32();
		int32_t b = rng_i32();
		int64_t exact = ref_mul_exact(a, b, 16);
		uint32_t wrapped = (uint32_t)(uint64_t)exact;
		/* Exact in double whenever the result fits 32 bits (product < 2^47). */
		double ref = (double)a * (double)b / 65536.0;
		q16_16_t r = q16_16_mul(a, b);
		q16_16_t s = q16_16_mul_sat(a, b);

		KCHECK_EQ_U((uint32_t)r, wrapped);
		KCHECK((double)s == clamp32((double)exact));
		if (fabs(ref) < 2147483647.0) {
			double err = fabs(r - ref);

			if (err > max_err) {
				max_err = err;
			}
		}
		if (fabs(s - clamp32(ref)) > max_err_sat) {
			max_err_sat = fabs(s - clamp32(ref));
		}
	}
	report("q16_16_mul", max_err, "LSB (bound 0.5)");
	report("q16_16_mul_sat", max_err_sat, "LSB (bound 0.5)");
	KCHECK(max_err <= 0.5);
	KCHECK(max_err_sat <= 0.5);
}

static int64_t ref_div_exact(int32_t a, int32_t b)
{
	uint64_t ua = (uint64_t)(a < 0 ? -(int64_t)a : a) << 16;
	uint64_t ub = (uint64_t)(b < 0 ? -(int64_t)b : b);
	uint64_t q = ua / ub;
	int64_t m;

	if (2 * (ua % ub) >= ub) {
		q++;
	}
	m = (int64_t)q;
	return ((a < 0) != (b < 0)) ? -m : m;
}

static void test_div(void)
{
	double max_err = 0;
	int i;

	KCHECK_EQ_I(q16_16_div_sat(Q16_16(3.0), Q16_16(-2.0)), Q16_16(-1.5));
	KCHECK_EQ_I(q16_16_div_sat(1, 2 * Q16_16_ONE), 1); /* 0.5 LSB */
	KCHECK_EQ_I(q16_16_div_sat(-1, 2 * Q16_16_ONE), -1);
	KCHECK_EQ_I(q16_16_div_sat(5, 0), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_div_sat(0, 0), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_div_sat(-5, 0), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_div_sat(Q16_16_MIN, Q16_16_ONE), Q16_16_MIN);
	KCHECK_EQ_I(q16_16_div_sat(Q16_16_MIN, -Q16_16_ONE), Q16_16_MAX);
	KCHECK_EQ_I(q16_16_div_sat(Q16_16_MAX, 1), Q16_16_MAX);
	for (i = 0; i < SWEEP; i++) {
		int32_t a = rng_i32();
		int32_t b = rng_i32();
		double ref;
		q16_16_t r;

		if (b == 0) {
			continue;
		}
		ref = (double)a * 65536.0 / (double)b;
		r = q16_16_div_sat(a, b);
		KCHECK((double)r == clamp32((double)ref_div_exact(a, b)));
		if (fabs(r - clamp32(ref)) > max_err) {
			max_err = fabs(r - clamp32(ref));
		}
	}
	report("q16_16_div_sat", max_err, "LSB (bound 0.5)");
	KCHECK(max_err <= 0.5 + 1e-6);
}

static void test_q1_15_mul(void)
{
	double max_err = 0;
	int i;

	KCHECK_EQ_I(q1_15_mul_i32(0x4000, 3), 2); /* 1.5 rounds away */
	KCHECK_EQ_I(q1_15_mul_i32(0x4000, -3), -2);
	KCHECK_EQ_I(q1_15_mul_i32(-32768, 1000), -1000);
	KCHECK_EQ_I(q1_15_mul_i32(-32768, INT32_MIN), INT32_MIN); /* wraps */
	KCHECK_EQ_I(q1_15_mul_i32(Q1_15_ONE_MINUS, INT32_MAX), 2147418111);
	for (i = 0; i < SWEEP; i++) {
		q1_15_t a = (q1_15_t)(int16_t)(rng() >> 16);
		int32_t b = rng_i32();
		double ref = (double)a * (double)b / 32768.0;
		int32_t r = q1_15_mul_i32(a, b);

		if (a == -32768 && b == INT32_MIN) {
			continue;
		}
		KCHECK((int64_t)r == ref_mul_exact(a, b, 15));
		if (fabs(r - ref) > max_err) {
			max_err = fabs(r - ref);
		}
	}
	report("q1_15_mul_i32", max_err, "LSB (bound 0.5)");
	KCHECK(max_err <= 0.5);
}

static void test_sin_cos_exhaustive(void)
{
	double max_sin = 0;
	double max_cos = 0;
	uint32_t a;

	for (a = 0; a < 65536u; a++) {
		double rad = TWO_PI * a / 65536.0;
		q1_15_t s = angle16_sin((angle16_t)a);
		q1_15_t c = angle16_cos((angle16_t)a);
		double es = fabs(s - sin(rad) * 32768.0);
		double ec = fabs(c - cos(rad) * 32768.0);

		if (es > max_sin) {
			max_sin = es;
		}
		if (ec > max_cos) {
			max_cos = ec;
		}
		KCHECK(s == -angle16_sin((angle16_t)(0x10000u - a)));
		KCHECK(s != -32768);
	}
	KCHECK_EQ_I(angle16_sin(0), 0);
	KCHECK_EQ_I(angle16_sin(ANGLE16_QUARTER_TURN), Q1_15_ONE_MINUS);
	KCHECK_EQ_I(angle16_sin(ANGLE16_HALF_TURN), 0);
	KCHECK_EQ_I(angle16_cos(ANGLE16_HALF_TURN), -Q1_15_ONE_MINUS);
	report("angle16_sin (65536)", max_sin, "LSB of Q1.15 (bound 1)");
	report("angle16_cos (65536)", max_cos, "LSB of Q1.15 (bound 1)");
	KCHECK(max_sin <= 1.0);
	KCHECK(max_cos <= 1.0);
}

static void test_angle32_sin_cos(void)
{
	double max_err = 0;
	q2_30_t prev = angle32_sin(0);
	uint32_t a;
	int i;

	KCHECK_EQ_I(angle32_sin(0x40000000u), Q2_30_ONE);
	KCHECK_EQ_I(angle32_cos(0), Q2_30_ONE);
	KCHECK_EQ_I(angle32_cos(0x80000000u), -Q2_30_ONE);
	for (i = 0; i < SWEEP; i++) {
		angle32_t x = rng();
		double rad = TWO_PI * (double)x / 4294967296.0;
		double es = fabs(angle32_sin(x) / 1073741824.0 - sin(rad));
		double ec = fabs(angle32_cos(x) / 1073741824.0 - cos(rad));

		if (es > max_err) {
			max_err = es;
		}
		if (ec > max_err) {
			max_err = ec;
		}
		/* angle32 agrees with angle16 at the 16-bit angles (1 LSB of Q1.15). */
		if ((i & 7) == 0) {
			angle16_t h = (angle16_t)(x >> 16);
			int32_t d = angle32_sin((angle32_t)h << 16) / 32768 - angle16_sin(h);

			KCHECK(d >= -1 && d <= 1);
		}
	}
	/* Monotone in the first quarter, in steps of 2^12. */
	for (a = 1u << 12; a <= 0x40000000u; a += 1u << 12) {
		q2_30_t v = angle32_sin(a);

		KCHECK(v >= prev);
		prev = v;
	}
	printf("  max error %-22s %.3g (%.0f LSB of Q2.30, bound 5e-6)\n", "angle32_sin/cos",
	       max_err, max_err * 1073741824.0);
	KCHECK(max_err <= 5e-6);
}

static double atan2_err(int32_t y, int32_t x)
{
	double ref = atan2((double)y, (double)x) / TWO_PI * 65536.0;

	return fabs(wrap_lsb(angle16_atan2(y, x) - ref));
}

static void test_atan2(void)
{
	double max_err = 0;
	int32_t x;
	int32_t y;
	int i;

	KCHECK_EQ_U(angle16_atan2(0, 0), 0);
	KCHECK_EQ_U(angle16_atan2(0, 5), 0);
	KCHECK_EQ_U(angle16_atan2(5, 0), 0x4000);
	KCHECK_EQ_U(angle16_atan2(0, -5), 0x8000);
	KCHECK_EQ_U(angle16_atan2(-5, 0), 0xC000);
	KCHECK_EQ_U(angle16_atan2(7, 7), 0x2000);
	KCHECK_EQ_U(angle16_atan2(-7, -7), 0xA000);
	KCHECK_EQ_U(angle16_atan2(INT32_MIN, INT32_MIN), 0xA000);
	KCHECK_EQ_U(angle16_atan2(INT32_MAX, INT32_MIN), 0x6000);
	for (y = -300; y <= 300; y++) {
		for (x = -300; x <= 300; x++) {
			if (x != 0 || y != 0) {
				double e = atan2_err(y, x);

				if (e > max_err) {
					max_err = e;
				}
			}
		}
	}
	for (i = 0; i < SWEEP; i++) {
		int32_t ry = rng_i32();
		int32_t rx = rng_i32();
		double e;

		if (rx == 0 && ry == 0) {
			continue;
		}
		e = atan2_err(ry, rx);
		if (e > max_err) {
			max_err = e;
		}
	}
	report("angle16_atan2", max_err, "angle16 LSB (bound 1)");
	KCHECK(max_err <= 1.0);
}

static void test_angle_diff(void)
{
	int i;

	KCHECK_EQ_I(angle16_diff(10, 65530), 16);
	KCHECK_EQ_I(angle16_diff(65530, 10), -16);
	KCHECK_EQ_I(angle16_diff(0x8000, 0), 0x8000);
	KCHECK_EQ_I(angle16_diff(0, 0x8000), 0x8000);
	KCHECK_EQ_I(angle16_diff(0, 0x8001), 0x7FFF);
	KCHECK_EQ_I(angle16_diff(0x8001, 0), -0x7FFF);
	for (i = 0; i < SWEEP; i++) {
		angle16_t a = (angle16_t)rng();
		angle16_t b = (angle16_t)rng();
		int32_t d = angle16_diff(a, b);

		KCHECK(d > -32768 && d <= 32768);
		KCHECK((angle16_t)(b + d) == a);
	}
}

static void test_mrad(void)
{
	double max_to = 0;
	double max_from = 0;
	uint32_t a;
	int32_t m;
	int i;

	KCHECK_EQ_I(angle16_to_mrad(0x8000), 3142);
	KCHECK_EQ_I(angle16_to_mrad(0x8001), -3141);
	KCHECK_EQ_I(angle16_to_mrad(0x4000), 1571);
	KCHECK_EQ_I(angle16_to_mrad(0xC000), -1571);
	KCHECK_EQ_U(angle16_from_mrad(1000), 10430);          /* 10430.378 */
	KCHECK_EQ_U(angle16_from_mrad(-1571), 65536 - 16386); /* 16386.09 */
	KCHECK_EQ_U(angle16_from_mrad(0), 0);
	for (a = 0; a < 65536u; a++) {
		int32_t s = a <= 0x8000u ? (int32_t)a : (int32_t)a - 65536;
		double ref = s * TWO_PI * 1000.0 / 65536.0;
		double e = fabs(angle16_to_mrad((angle16_t)a) - ref);

		if (e > max_to) {
			max_to = e;
		}
	}
	for (m = -20000; m <= 20000; m++) {
		double e = fabs(wrap_lsb(angle16_from_mrad(m) - m * 65536.0 / (TWO_PI * 1000.0)));

		if (e > max_from) {
			max_from = e;
		}
	}
	for (i = 0; i < SWEEP; i++) {
		int32_t r = rng_i32();
		double e = fabs(wrap_lsb(angle16_from_mrad(r) - r * 65536.0 / (TWO_PI * 1000.0)));

		if (e > max_from) {
			max_from = e;
		}
	}
	report("angle16_to_mrad (65536)", max_to, "mrad (bound 0.5)");
	report("angle16_from_mrad", max_from, "angle16 LSB (bound 0.5)");
	KCHECK(max_to <= 0.5);
	KCHECK(max_from <= 0.5 + 1e-4);
}

static void test_isqrt(void)
{
	int i;

	KCHECK_EQ_U(khep_isqrt32(0), 0);
	KCHECK_EQ_U(khep_isqrt32(1), 1);
	KCHECK_EQ_U(khep_isqrt32(3), 1);
	KCHECK_EQ_U(khep_isqrt32(4), 2);
	KCHECK_EQ_U(khep_isqrt32(0xFFFFFFFFu), 0xFFFFu);
	KCHECK_EQ_U(khep_isqrt64(UINT64_MAX), 0xFFFFFFFFu);
	KCHECK_EQ_U(khep_isqrt64((uint64_t)0xFFFFFFFFu * 0xFFFFFFFFu), 0xFFFFFFFFu);
	KCHECK_EQ_U(khep_isqrt64((uint64_t)0xFFFFFFFFu * 0xFFFFFFFFu - 1), 0xFFFFFFFEu);
	for (i = 0; i < SWEEP; i++) {
		uint32_t v = rng() >> (rng() % 32u);
		uint64_t w = ((uint64_t)rng() << 32 | rng()) >> (rng() % 64u);
		uint64_t r = khep_isqrt32(v);
		uint64_t q = khep_isqrt64(w);

		KCHECK(r * r <= v && (r + 1) * (r + 1) > v);
		KCHECK(floor(sqrt((double)v)) == (double)r);
		KCHECK(q * q <= w && (q == 0xFFFFFFFFu || (q + 1) * (q + 1) > w));
	}
	report("khep_isqrt32/64", 0, "(exact floor)");
}

int main(int argc, char **argv)
{
	static const struct kcheck_case cases[] = {
	        KCASE(test_int_conversions),
	        KCASE(test_add_sub_sat),
	        KCASE(test_mul),
	        KCASE(test_div),
	        KCASE(test_q1_15_mul),
	        KCASE(test_sin_cos_exhaustive),
	        KCASE(test_angle32_sin_cos),
	        KCASE(test_atan2),
	        KCASE(test_angle_diff),
	        KCASE(test_mrad),
	        KCASE(test_isqrt),
	};

	return kcheck_run(argc > 1 ? argv[1] : "test_fixed", cases, KCHECK_COUNT(cases));
}
