# Refused: the seed is the world's or --seed's, not the robot's.
noise: {seed: 3, slip: 0.004}
