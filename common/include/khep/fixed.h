/*
 * khep fixed point: Q formats and binary angles for the firmware (no FPU on
 * the CPU32) and for the host's per-update paths (bit-identical on x86-64
 * and m68k). C99, no globals, no allocation.
 *
 * CONTRACT (declarations fixed; implementation and the precise LSB bounds in
 * fixed.c and its tests):
 *   q16_16_t   int32, 16 integer . 16 fraction bits, 1.0 == Q16_16_ONE
 *   q1_15_t    int16, [-1, 1): sin/cos results, normalised gains
 *   angle16_t  uint16, 65536 == one turn, so wrap-around is free; CCW positive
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
typedef uint16_t angle16_t;

#define Q16_16_ONE ((q16_16_t)0x00010000)
#define Q16_16_MAX ((q16_16_t)0x7FFFFFFF)
#define Q16_16_MIN ((q16_16_t)(-0x7FFFFFFF - 1))
#define Q1_15_ONE_MINUS ((q1_15_t)0x7FFF) /* largest value, 1 - 2^-15 */
/* Literals only (compile-time constants); rounds half away from zero. */
#define Q16_16(x) ((q16_16_t)((x) * 65536.0 + ((x) < 0 ? -0.5 : 0.5)))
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
/* a / b, rounded to nearest; clamps on overflow; b == 0 gives MAX or MIN by sign of a. */
q16_16_t q16_16_div_sat(q16_16_t a, q16_16_t b);

/* Q1.15 * int32, rounded to nearest (halves away from zero). */
int32_t q1_15_mul_i32(q1_15_t a, int32_t b);

/* sin and cos of a binary angle as Q1.15, by table (+-1 LSB of the double). */
q1_15_t angle16_sin(angle16_t a);
q1_15_t angle16_cos(angle16_t a);
/* atan2(y, x) as a binary angle; (0, 0) gives 0. Bound stated in fixed.c. */
angle16_t angle16_atan2(int32_t y, int32_t x);
/* Signed difference a - b in (-half turn, +half turn], as int32 angle units. */
int32_t angle16_diff(angle16_t a, angle16_t b);
/* Conversions to and from milliradians (rounded to nearest); mrad in (-pi, pi]. */
angle16_t angle16_from_mrad(int32_t mrad);
int32_t angle16_to_mrad(angle16_t a);

/* floor(sqrt(v)). */
uint32_t khep_isqrt32(uint32_t v);
uint32_t khep_isqrt64(uint64_t v);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FIXED_H */
