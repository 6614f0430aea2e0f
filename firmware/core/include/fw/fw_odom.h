/*
 * fw_odom.h: the core's seam to the shared odometry (khep/odom.h, written
 * in common/ so that the firmware, the simulator and the host dead
 * reckoning integrate the encoder counters with the same arithmetic).
 *
 * TODO(fw-core): placeholder until common/include/khep/odom.h lands; then
 * struct fw_odom wraps the shared integrator state and the functions below
 * forward to khep_odom_*.
 */
#ifndef KHEP_FW_ODOM_H
#define KHEP_FW_ODOM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A pose as TELEMETRY and RESET_ODOMETRY carry it. */
struct fw_pose {
	int32_t x_um;     /* micrometres, odometry frame */
	int32_t y_um;
	uint16_t heading; /* binary angle, 65536 = one turn, CCW from +x */
};

struct fw_odom {
	struct fw_pose pose;
};

/*
 * Start at the origin with the given geometry (wheel base in micrometres,
 * travel per pulse in nanometres); left/right are the current counters,
 * so only later differences move the pose.
 */
void fw_odom_init(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm,
		  int32_t left_pulses, int32_t right_pulses);
/* Change the geometry from now on (SET_CONFIG); the pose is kept. */
void fw_odom_configure(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm);
/*
 * Fold in the cumulative counters (they may wrap; only the difference from
 * the previous call counts). Returns 0, or KHEP_ERANGE when a step was
 * implausible (then the pose is not moved).
 */
int fw_odom_update(struct fw_odom *o, int32_t left_pulses, int32_t right_pulses);
/* Set / read the pose. */
void fw_odom_set_pose(struct fw_odom *o, const struct fw_pose *pose);
void fw_odom_pose(const struct fw_odom *o, struct fw_pose *pose);

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_ODOM_H */
