/*
 * khep odometry: the differential-drive integrator shared by the firmware
 * core (the pose in TELEMETRY), the simulator and the host's dead reckoning.
 * All integer arithmetic, so every build folds the same encoder counters
 * into bit-identical poses (x86-64, m68k under qemu, the CPU32 itself).
 * C99, no globals, no allocation, no float; the caller owns the state.
 *
 * Model: each update takes the cumulative wheel counters, forms the wheel
 * travels s_l = dl * pulse and s_r = dr * pulse from their differences,
 * turns the heading by (s_r - s_l) / wheel_base and advances the position
 * by (s_l + s_r) / 2 along the midpoint heading (second-order Runge-Kutta;
 * Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, 5.2.4).
 *
 * Precision, so that long drives do not drift from rounding:
 *  - heading is kept as a 56-bit binary angle (2^56 == one turn); the turn
 *    per pulse is a constant computed once per set of parameters (relative
 *    error below 1e-10 for pulse_nm >= 1000 and wheel_base_um <= 10^6, 3e-14
 *    for the Khepera), and the heading moves by exact multiples of it (no
 *    rounding per step);
 *  - position is kept in 1/256 nm in int64 (+-3.6e7 m), rounded once per
 *    step (<= 1/512 nm);
 *  - sin/cos are angle32_sin/cos (|err| <= 5e-6, fixed.h), the dominant
 *    term: at most 5e-6 of the distance driven.
 * tests/common/odom checks 12 random drives of 100 m each against a double
 * reference of the same model: position within 0.07 mm, heading within
 * 0.048 mrad (the rounding of the output to angle16) at every step.
 *
 * Only 32x32->64 multiplies and 64-bit adds and shifts are used (no 64-bit
 * division or 64x64 multiply), so the robot build needs no libgcc helper.
 * Not reentrant per object; one object per thread or ISR.
 */
#ifndef KHEP_ODOM_H
#define KHEP_ODOM_H

#include <stdint.h>

#include "khep/fixed.h"
#include "khep/proto.h" /* KHEP_ERANGE, KHEP_MUST_CHECK */

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Largest accepted change of one wheel counter in one update, in pulses
 * (about 1.3 m at 80 um a pulse, 1.29 s at the robot's top speed of 127
 * pulses per 10 ms): enough for the host to bridge lost telemetry frames,
 * while a counter reset or a garbled value is refused.
 */
#define KHEP_ODOM_MAX_STEP_PULSES 16384

/* Parameter ranges; khep_odom_set_params clamps to them. */
#define KHEP_ODOM_WHEEL_BASE_MIN_UM 16384u
#define KHEP_ODOM_PULSE_MAX_NM 131071u

/* Robot geometry (robot.h has the nominal values; SET_CONFIG changes them). */
struct khep_odom_params {
	uint32_t wheel_base_um; /* wheel centre to centre, micrometres, >= 16384 */
	uint32_t pulse_nm;      /* wheel travel per encoder pulse, nm, <= 131071 */
};

/* Integrator state; read it only through khep_odom_pose(). */
struct khep_odom {
	struct khep_odom_params params; /* as clamped */
	uint64_t turn_per_pulse;        /* heading change per pulse of (dr - dl), 2^-56 turn */
	uint32_t left_last;             /* left counter at the last update, pulses */
	uint32_t right_last;            /* right counter at the last update, pulses */
	int64_t x_q8nm;                 /* position, 1/256 nm, odometry frame */
	int64_t y_q8nm;
	uint64_t heading_q56; /* CCW from +x, 2^56 == one turn (top bits ignored) */
};

/*
 * Start at the origin, heading 0, with the given parameters; left/right are
 * the current cumulative counters, so only later differences move the pose.
 * p is copied (not kept).
 */
void khep_odom_init(struct khep_odom *o, const struct khep_odom_params *p, int32_t left_pulses,
                    int32_t right_pulses);

/*
 * Use new parameters from the next update on; the pose is kept. Values are
 * clamped: wheel_base_um to >= KHEP_ODOM_WHEEL_BASE_MIN_UM, pulse_nm to
 * <= KHEP_ODOM_PULSE_MAX_NM. Costs a 64-iteration division: call it on a
 * configuration change, not every step.
 */
void khep_odom_set_params(struct khep_odom *o, const struct khep_odom_params *p);

/* Set the pose (RESET_ODOMETRY); the counters' reference is kept. */
void khep_odom_set_pose(struct khep_odom *o, int32_t x_um, int32_t y_um, angle16_t heading);

/*
 * Fold the current cumulative counters into the pose. The counters may wrap
 * (two's complement); only the difference from the previous call is used.
 * Returns 0, or KHEP_ERANGE when a wheel moved more than
 * KHEP_ODOM_MAX_STEP_PULSES: that step is dropped (the pose does not move)
 * and the counters are taken as the new reference, so later steps are
 * measured from them.
 */
KHEP_MUST_CHECK int khep_odom_update(struct khep_odom *o, int32_t left_pulses,
                                     int32_t right_pulses);

/*
 * The current pose, rounded to nearest: position in micrometres (saturated
 * to the int32 range, +-2147 m), heading as a binary angle. Any output
 * pointer may be NULL.
 */
void khep_odom_pose(const struct khep_odom *o, int32_t *x_um, int32_t *y_um, angle16_t *heading);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_ODOM_H */
