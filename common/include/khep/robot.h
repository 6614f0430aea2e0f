/*
 * Nominal Khepera II constants shared by the firmware, the host and the
 * simulator (so the host's dead reckoning uses exactly the firmware's
 * numbers). Sources and uncertainty: ../shared/khepera2-hardware.md.
 * Every UNCERTAIN value here is also settable at run time (SET_CONFIG on the
 * wire, the world/config YAML on the host).
 */
#ifndef KHEP_ROBOT_H
#define KHEP_ROBOT_H

/*
 * Wheel base, centre to centre. UNCERTAIN: sources give 52..53 mm usually,
 * 50..56 mm in all (hardware sheet section 1); 53 mm is the common choice.
 */
#define KHEP_WHEEL_BASE_UM 53000u

/*
 * Wheel travel per encoder pulse. UNCERTAIN: 0.08 mm (rnr-sdk, pyrobot) up
 * to 1/12 mm (Player); hardware sheet section 2.
 */
#define KHEP_PULSE_NM 80000u

/* Speed unit: pulses per 10 ms (about 8 mm/s a unit); the robot takes +-127. */
#define KHEP_SPEED_MAX 127u
/* Default acceleration limit in speed units per 10 ms tick (full speed in 0.16 s). */
#define KHEP_ACCEL_MAX 8u

/* Scheduler tick and default telemetry period. */
#define KHEP_TICK_MS 10u
#define KHEP_TELEMETRY_PERIOD_MS 20u
/* AMBIENT after every 5th TELEMETRY by default (10 Hz at 50 Hz telemetry). */
#define KHEP_AMBIENT_EVERY 5u
/* The BIOS refreshes the proximity values every 20 ms (hardware sheet section 3). */
#define KHEP_IR_REFRESH_MS 20u

/* Link watchdog: no valid host frame for this long stops the wheels. */
#define KHEP_WATCHDOG_MS 500u

/* Body diameter 70 mm (Khepera II, hardware sheet section 1). */
#define KHEP_BODY_RADIUS_UM 35000u

/* Firmware version carried in HELLO: major << 8 | minor. */
#define KHEP_FW_VERSION 0x0100u

#endif /* KHEP_ROBOT_H */
