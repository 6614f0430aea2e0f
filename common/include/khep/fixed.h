/*
 * khep fixed point: Q formats and binary angles for the firmware (no FPU on
 * the CPU32) and for the host's per-update paths (bit-identical on x86-64
 * and m68k). C99, no globals, no allocation.
 *
 * Formats:
 *   q16_16_t   int32, 16 integer . 16 fraction bits, 1.0 == Q16_16_ONE
 *   q1_15_t    int16, [-1, 1): sin/cos results, normalised gains
 *   q2_30_t    int32, [-2, 2): precise sin/cos for integrators (odom.c)
 *   angle16_t  uint16, 65536 == one turn, so wrap-around is free; CCW positive
 *   angle32_t  uint32, 2^32 == one turn; angle16 == angle32 >> 16
 *
 * Rounding: every rounding operation rounds to nearest with halves away
 * from zero, so f(-x) == -f(x) exactly (no drift towards -inf when values
 * change sign). Overflow: the plain variants wrap (two's complement, the
 * exact result modulo 2^32); the _sat variants clamp to the format's range.
 *
 * Accuracy (checked against a double reference by tests/common/fixed, which
 * prints the maximum error seen; exhaustive for the 16-bit angle functions):
 *   q16_16_mul/_sat, q16_16_div_sat, q1_15_mul_i32   correctly rounded (0.5 LSB)
 *   angle16_sin/cos                                   |err| <= 1 LSB of Q1.15
 *   angle32_sin/cos                                   |err| <= 5e-6 (5400 LSB of Q2.30)
 *   angle16_atan2                                     |err| <= 1 angle16 LSB
 *   angle16_from_mrad, angle16_to_mrad                correctly rounded (0.5 LSB)
 *   khep_isqrt32/64                                   exact floor
 *
 * Tables (const, in fixed.c): a quarter-wave sine of 257 entries in Q2.30
 * (1028 bytes) with linear interpolation, and an arctangent of 257 entries
 * (atan(i/256), angle32 units, 1028 bytes). Nothing else is stored.
 *
 * Build option: KHEP_FIXED_NO64 (CMake option of the same name) makes
 * fixed.c use only 32x32->32 bit multiplies (16-bit halves), for targets
 * without a fast 64-bit multiply; results are bit-identical either way.
 * The CPU32 has a 32x32->64 MULU.L, so the robot build uses the default.
 * All functions are pure (no state), reentrant and safe in an ISR.
 */
#ifndef KHEP_FIXED_H
#define KHEP_FIXED_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef int32_t q16_16_t;
typedef int16_t q1_15_t;
typedef int32_t q2_30_t;
typedef uint16_t angle16_t;
typedef uint32_t angle32_t;

#define Q16_16_ONE ((q16_16_t)0x00010000)
#define Q16_16_MAX ((q16_16_t)0x7FFFFFFF)
#define Q16_16_MIN ((q16_16_t)(-0x7FFFFFFF - 1))
#define Q1_15_ONE_MINUS ((q1_15_t)0x7FFF) /* largest value, 1 - 2^-15 */
#define Q2_30_ONE ((q2_30_t)0x40000000)
/* Literals only (compile-time constants); rounds half away from zero. */
#define Q16_16(x) ((q16_16_t)((x)*65536.0 + ((x) < 0 ? -0.5 : 0.5)))
#define ANGLE16_HALF_TURN 0x8000u
#define ANGLE16_QUARTER_TURN 0x4000u

/* Integer to Q16.16; wraps (two's complement) outside +-32767. */
q16_16_t q16_16_from_int(int32_t v);
/* Q16.16 to integer, rounding to nearest, halves away from zero. */
int32_t q16_16_to_int_round(q16_16_t v);

/* Saturating add / subtract: clamps to Q16_16_MAX / Q16_16_MIN. */
q16_16_t q16_16_add_sat(q16_16_t a, q16_16_t b);
q16_16_t q16_16_sub_sat(q16_16_t a, q16_16_t b);
/* a * b, rounded to nearest (halves away from zero); wraps on overflow. */
q16_16_t q16_16_mul(q16_16_t a, q16_16_t b);
/* a * b, rounded to nearest; clamps to Q16_16_MAX / Q16_16_MIN. */
q16_16_t q16_16_mul_sat(q16_16_t a, q16_16_t b);
/*
 * a / b, rounded to nearest (halves away from zero); clamps on overflow;
 * b == 0 gives Q16_16_MAX for a >= 0 and Q16_16_MIN for a < 0.
 */
q16_16_t q16_16_div_sat(q16_16_t a, q16_16_t b);

/*
 * Q1.15 * int32, i.e. a * b / 2^15, rounded to nearest (halves away from
 * zero). The result fits except for (-1) * INT32_MIN, which wraps to
 * INT32_MIN.
 */
int32_t q1_15_mul_i32(q1_15_t a, int32_t b);

/*
 * sin and cos of a binary angle as Q1.15, by table, |err| <= 1 LSB (the
 * clamp of +1.0 to Q1_15_ONE_MINUS is the worst case). Results lie in
 * [-32767, 32767]; sin(-a) == -sin(a) and cos(a) == sin(a + quarter turn)
 * exactly.
 */
q1_15_t angle16_sin(angle16_t a);
q1_15_t angle16_cos(angle16_t a);
/*
 * sin and cos of a 32-bit binary angle as Q2.30 (1.0 == Q2_30_ONE, reached
 * exactly at a quarter turn), |err| <= 5e-6, using all 32 bits of a (linear
 * interpolation, so the result is continuous and monotone in each quarter).
 * For integrators whose rounding must not accumulate (odom.c).
 */
q2_30_t angle32_sin(angle32_t a);
q2_30_t angle32_cos(angle32_t a);
/*
 * atan2(y, x) as a binary angle, |err| <= 1 angle16 LSB (2pi/65536 rad)
 * for every int32 pair; (0, 0) gives 0. Exact on the axes and diagonals.
 */
angle16_t angle16_atan2(int32_t y, int32_t x);
/* Signed difference a - b in (-half turn, +half turn], as int32 angle units. */
int32_t angle16_diff(angle16_t a, angle16_t b);
/*
 * Milliradians to a binary angle, rounded to nearest (0.5 LSB); any int32
 * is accepted and wraps modulo one turn.
 */
angle16_t angle16_from_mrad(int32_t mrad);
/*
 * Binary angle to milliradians, the angle taken in (-half turn, +half turn],
 * rounded to nearest: results in [-3141, 3142].
 */
int32_t angle16_to_mrad(angle16_t a);

/* floor(sqrt(v)), exact, by the bitwise digit-by-digit method. */
uint32_t khep_isqrt32(uint32_t v);
uint32_t khep_isqrt64(uint64_t v);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FIXED_H */
