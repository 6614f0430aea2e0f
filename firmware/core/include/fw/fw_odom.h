/*
 * fw_odom.h: the core's seam to the shared odometry (khep/odom.h).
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

struct fw_odom {
	int32_t x_um;     /* micrometres */
	int32_t y_um;
	uint16_t heading; /* binary angle, 65536 = one turn, CCW */
};

#ifdef __cplusplus
}
#endif

#endif /* KHEP_FW_ODOM_H */
