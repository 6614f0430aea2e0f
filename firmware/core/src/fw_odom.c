/*
 * Adapter from the core to the shared odometry.
 * TODO(fw-core): forward to khep_odom_* once common/src/odom.c lands; until
 * then the pose only moves through fw_odom_set_pose().
 */
#include "fw/fw_odom.h"

void fw_odom_init(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm,
		  int32_t left_pulses, int32_t right_pulses)
{
	(void)wheel_base_um;
	(void)pulse_nm;
	(void)left_pulses;
	(void)right_pulses;
	o->pose.x_um = 0;
	o->pose.y_um = 0;
	o->pose.heading = 0;
}

void fw_odom_configure(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm)
{
	(void)o;
	(void)wheel_base_um;
	(void)pulse_nm;
}

int fw_odom_update(struct fw_odom *o, int32_t left_pulses, int32_t right_pulses)
{
	(void)o;
	(void)left_pulses;
	(void)right_pulses;
	return 0;
}

void fw_odom_set_pose(struct fw_odom *o, const struct fw_pose *pose)
{
	o->pose = *pose;
}

void fw_odom_pose(const struct fw_odom *o, struct fw_pose *pose)
{
	*pose = o->pose;
}
