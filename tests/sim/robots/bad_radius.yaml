# Refused over maze: a 0.15 m body does not fit at its start, in a 0.23 m
# corridor.
robot: {radius: 0.15}
