/*
 * Differential-drive odometry with the midpoint heading; contract and
 * precision in odom.h. Arithmetic is on magnitudes with the sign applied
 * last (halves away from zero), using only 32x32->64 multiplies.
 */
#include "khep/odom.h"

#include <stddef.h>

/* 2^56 / (2000 pi): heading units (2^-56 turn) per nm of travel per um of base. */
#define TURN_Q56_PER_NM_UM 0xA6E2D468C2Dull

static uint32_t mag32(int32_t v)
{
	return v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
}

static uint64_t mag64(int64_t v)
{
	return v < 0 ? 0u - (uint64_t)v : (uint64_t)v;
}

/* Two's complement reinterpretation without implementation-defined casts. */
static int32_t to_i32(uint32_t u)
{
	return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

static int64_t with_sign64(uint64_t m, int neg)
{
	return neg ? -(int64_t)m : (int64_t)m;
}

/* a * b mod 2^64 from two 32x32->64 products. */
static uint64_t mul_u64_u32(uint64_t a, uint32_t b)
{
	return (uint64_t)(uint32_t)a * b + ((uint64_t)((uint32_t)(a >> 32) * b) << 32);
}

/* floor(n / d) and its remainder, by restoring division; d > 0. */
static uint64_t div_u64_u32(uint64_t n, uint32_t d, uint32_t *rem)
{
	uint64_t q = 0;
	uint64_t r = 0;
	int i;

	for (i = 0; i < 64; i++) {
		r = (r << 1) | (n >> 63);
		n <<= 1;
		q <<= 1;
		if (r >= d) {
			r -= d;
			q |= 1u;
		}
	}
	*rem = (uint32_t)r;
	return q;
}

void khep_odom_set_params(struct khep_odom *o, const struct khep_odom_params *p)
{
	uint32_t rem;

	o->params = *p;
	if (o->params.wheel_base_um < KHEP_ODOM_WHEEL_BASE_MIN_UM) {
		o->params.wheel_base_um = KHEP_ODOM_WHEEL_BASE_MIN_UM;
	}
	if (o->params.pulse_nm > KHEP_ODOM_PULSE_MAX_NM) {
		o->params.pulse_nm = KHEP_ODOM_PULSE_MAX_NM;
	}
	/* < 2^61 / 2^14: a full step of 2^15 pulses of difference fits int64. */
	o->turn_per_pulse = div_u64_u32(mul_u64_u32(TURN_Q56_PER_NM_UM, o->params.pulse_nm),
	                                o->params.wheel_base_um, &rem);
	if (rem >= o->params.wheel_base_um - rem) {
		o->turn_per_pulse++;
	}
}

void khep_odom_init(struct khep_odom *o, const struct khep_odom_params *p, int32_t left_pulses,
                    int32_t right_pulses)
{
	khep_odom_set_params(o, p);
	o->left_last = (uint32_t)left_pulses;
	o->right_last = (uint32_t)right_pulses;
	o->x_q8nm = 0;
	o->y_q8nm = 0;
	o->heading_q56 = 0;
}

void khep_odom_set_pose(struct khep_odom *o, int32_t x_um, int32_t y_um, angle16_t heading)
{
	o->x_q8nm = (int64_t)x_um * 256000;
	o->y_q8nm = (int64_t)y_um * 256000;
	o->heading_q56 = (uint64_t)heading << 40;
}

/* sum * trig * pulse_nm / 2^23: half the travel along one axis, in 1/256 nm. */
static int64_t axis_step(int32_t sum, q2_30_t trig, uint32_t pulse_nm)
{
	int64_t p = (int64_t)sum * trig; /* |p| <= 2^45 */
	uint64_t m = mul_u64_u32(mag64(p), pulse_nm) + (1u << 22);

	return with_sign64(m >> 23, p < 0);
}

int khep_odom_update(struct khep_odom *o, int32_t left_pulses, int32_t right_pulses)
{
	int32_t dl = to_i32((uint32_t)left_pulses - o->left_last);
	int32_t dr = to_i32((uint32_t)right_pulses - o->right_last);
	int32_t diff = dr - dl;
	uint64_t turn;
	uint64_t mid;
	angle32_t mid32;

	o->left_last = (uint32_t)left_pulses;
	o->right_last = (uint32_t)right_pulses;
	if (mag32(dl) > KHEP_ODOM_MAX_STEP_PULSES || mag32(dr) > KHEP_ODOM_MAX_STEP_PULSES) {
		return KHEP_ERANGE;
	}
	turn = mul_u64_u32(o->turn_per_pulse, mag32(diff));
	if (diff < 0) {
		mid = o->heading_q56 - (turn >> 1);
		o->heading_q56 -= turn;
	} else {
		mid = o->heading_q56 + (turn >> 1);
		o->heading_q56 += turn;
	}
	mid32 = (angle32_t)((mid + (1u << 23)) >> 24);
	o->x_q8nm += axis_step(dl + dr, angle32_cos(mid32), o->params.pulse_nm);
	o->y_q8nm += axis_step(dl + dr, angle32_sin(mid32), o->params.pulse_nm);
	return 0;
}

/* v / 256000 rounded to nearest, saturated to int32. */
static int32_t q8nm_to_um(int64_t v)
{
	uint32_t rem;
	/* floor(floor(a / 256) / 1000) == floor(a / 256000) */
	uint64_t m = div_u64_u32((mag64(v) + 128000u) >> 8, 1000u, &rem);

	if (v < 0) {
		return m >= 0x80000000u ? INT32_MIN : -(int32_t)m;
	}
	return m > 0x7FFFFFFFu ? INT32_MAX : (int32_t)m;
}

void khep_odom_pose(const struct khep_odom *o, int32_t *x_um, int32_t *y_um, angle16_t *heading)
{
	if (x_um != NULL) {
		*x_um = q8nm_to_um(o->x_q8nm);
	}
	if (y_um != NULL) {
		*y_um = q8nm_to_um(o->y_q8nm);
	}
	if (heading != NULL) {
		*heading = (angle16_t)((o->heading_q56 + (1ull << 39)) >> 40);
	}
}
