# The nominal robot: every simulated-robot default of
# host/world/include/khep/world/simulated_robot.hpp (5 rays over a 30 degree
# cone, the rnr-sdk white-wall curve, gain N(1, 0.15), floor N(80, 40), 3 mm
# slip per sqrt(m), 2 % / 1 % wheel base and scale draws). khepd's own model
# starts from the same figures, so this is the robot it expects.
name: nominal
