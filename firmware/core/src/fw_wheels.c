/*
 * Wheels: set points, the acceleration ramp and the board call. Used by the
 * scheduler (fw.c: one ramp step a tick, a stop when the watchdog fires) and
 * by the dispatcher (fw_cmd.c: SET_SPEED, STOP, SET_CONFIG); it calls only
 * the board.
 */
#include "fw_internal.h"

#include "hal.h"

/* Board-facing wheel update: retried every tick until the board accepts it. */
static void wheels_send(struct fw *fw)
{
	struct fw_wheels *w = &fw->wheels;

	w->dirty = hal_wheels_set_speed(w->cmd_left, w->cmd_right) != 0;
}

void fw_wheels_stop(struct fw *fw)
{
	struct fw_wheels *w = &fw->wheels;

	w->target_left = 0;
	w->target_right = 0;
	w->cmd_left = 0;
	w->cmd_right = 0;
	wheels_send(fw);
}

int16_t fw_clamp_speed(const struct fw *fw, int16_t v, bool *clamped)
{
	int32_t max = fw->cfg.speed_max;

	if (v > max) {
		*clamped = true;
		return (int16_t)max;
	}
	if (v < -max) {
		*clamped = true;
		return (int16_t)-max;
	}
	return v;
}

/* Move cmd toward target by at most step (acceleration limit). */
static int16_t ramp(int16_t cmd, int16_t target, int32_t step)
{
	int32_t d = (int32_t)target - cmd;

	if (d > step) {
		d = step;
	} else if (d < -step) {
		d = -step;
	}
	return (int16_t)(cmd + d);
}

void fw_wheels_tick(struct fw *fw)
{
	struct fw_wheels *w = &fw->wheels;
	int16_t left = ramp(w->cmd_left, w->target_left, fw->cfg.accel_max);
	int16_t right = ramp(w->cmd_right, w->target_right, fw->cfg.accel_max);

	if (left != w->cmd_left || right != w->cmd_right || w->dirty) {
		w->cmd_left = left;
		w->cmd_right = right;
		wheels_send(fw);
	}
}
