# Refused: a robot file describes the robot, not where it starts.
start: {x: 0.5, y: 0.4, theta: 0}
