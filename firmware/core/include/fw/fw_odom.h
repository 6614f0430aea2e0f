/*
 * fw_odom.h: the core's seam to the shared odometry (khep/odom.h, in
 * common/, so that the firmware, the simulator and the host's dead
 * reckoning fold the encoder counters into bit-identical poses). The core
 * writes no integrator of its own; this only adapts units and keeps the
 * reference straight when an encoder read failed at boot.
 */
#ifndef KHEP_FW_ODOM_H
#define KHEP_FW_ODOM_H

#include <stdbool.h>
#include <stdint.h>

#include "khep/odom.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A pose as TELEMETRY and RESET_ODOMETRY carry it. */
struct fw_pose {
	int32_t x_um; /* micrometres, odometry frame */
	int32_t y_um;
	uint16_t heading; /* binary angle, 65536 = one turn, CCW from +x */
};

struct fw_odom {
	struct khep_odom k; /* the shared integrator */
	bool have_ref;      /* k holds a counter reference (a read succeeded) */
};

/*
 * Start at the origin with the given geometry (wheel base in micrometres,
 * travel per pulse in nanometres). have_ref says whether left/right are
 * real counter values; if not, the first fw_odom_update() only takes its
 * counters as the reference.
 */
void fw_odom_init(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm, bool have_ref,
                  int32_t left_pulses, int32_t right_pulses);
/* Change the geometry from the next update on (SET_CONFIG); pose kept. */
void fw_odom_configure(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm);
/*
 * Fold in the cumulative counters (they may wrap; only the difference from
 * the previous call counts). Returns 0, or KHEP_ERANGE when a wheel moved
 * more than KHEP_ODOM_MAX_STEP_PULSES since the last update: that step is
 * dropped and the counters become the new reference.
 */
KHEP_MUST_CHECK int fw_odom_update(struct fw_odom *o, int32_t left_pulses, int32_t right_pulses);
/* Set / read the pose (rounded to nearest micrometre and angle unit). */
void fw_odom_set_pose(struct fw_odom *o, const struct fw_pose *pose);
void fw_odom_pose(const struct fw_odom *o, struct fw_pose *pose);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_ODOM_H */
