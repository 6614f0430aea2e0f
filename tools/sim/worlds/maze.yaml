# A 1.5 x 1.0 m maze on a 0.25 m grid (make_box_maze.py): corridors 0.23 m
# wide, dead ends and a loop around a square post. Start and nest in the
# bottom-left corridor; lamps in the far corners of the maze.
name: maze
map: maps/maze.yaml
start: {x: 0.125, y: 0.125, theta: 1.5708}
nest: {x: 0.125, y: 0.125, radius: 0.10}
food:
  - {x: 1.375, y: 0.125, intensity: 1.0}
  - {x: 0.875, y: 0.625, intensity: 1.0}
  - {x: 0.375, y: 0.875, intensity: 1.0}
noise: {seed: 1}
