# A robot whose IR sensors' gains and floors are fixed, not drawn: what
# khepd calibrate must recover (tests/integration/calibrate.sh). Its
# odometry is exact (no wheel-base or scale error, no random slip): the
# calibration takes every expected range from the dead-reckoned pose, and
# a pose a few mm off biases the fitted gains (khep-sim's default slip, 3 mm
# per sqrt(m), puts the gains 10-30 % low), so this is the test of the fit
# and the routine, not of the odometry.
name: fixed-sensors
noise:
  ir_gains: [0.80, 1.20, 1.00, 0.90, 1.10, 1.30, 0.75, 1.05]
  ir_floors: [40, 120, 80, 30, 150, 60, 100, 50]
  wheel_base_error: 0
  left_scale_error: 0
  right_scale_error: 0
  slip: 0
