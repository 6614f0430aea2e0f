/*
 * Adapter from the core to the shared odometry (khep/odom.h).
 */
#include "fw/fw_odom.h"

static struct khep_odom_params params(uint32_t wheel_base_um, uint32_t pulse_nm)
{
	struct khep_odom_params p;

	p.wheel_base_um = wheel_base_um;
	p.pulse_nm = pulse_nm;
	return p;
}

void fw_odom_init(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm, bool have_ref,
                  int32_t left_pulses, int32_t right_pulses)
{
	struct khep_odom_params p = params(wheel_base_um, pulse_nm);

	khep_odom_init(&o->k, &p, left_pulses, right_pulses);
	o->have_ref = have_ref;
}

void fw_odom_configure(struct fw_odom *o, uint32_t wheel_base_um, uint32_t pulse_nm)
{
	struct khep_odom_params p = params(wheel_base_um, pulse_nm);

	khep_odom_set_params(&o->k, &p);
}

int fw_odom_update(struct fw_odom *o, int32_t left_pulses, int32_t right_pulses)
{
	if (!o->have_ref) {
		/* Re-initialise for the reference, keeping a pose set meanwhile. */
		struct fw_pose pose;
		struct khep_odom_params p = o->k.params;

		fw_odom_pose(o, &pose);
		khep_odom_init(&o->k, &p, left_pulses, right_pulses);
		fw_odom_set_pose(o, &pose);
		o->have_ref = true;
		return 0;
	}
	return khep_odom_update(&o->k, left_pulses, right_pulses);
}

void fw_odom_set_pose(struct fw_odom *o, const struct fw_pose *pose)
{
	khep_odom_set_pose(&o->k, pose->x_um, pose->y_um, pose->heading);
}

void fw_odom_pose(const struct fw_odom *o, struct fw_pose *pose)
{
	khep_odom_pose(&o->k, &pose->x_um, &pose->y_um, &pose->heading);
}
