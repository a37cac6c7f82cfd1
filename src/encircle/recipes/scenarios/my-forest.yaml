# The README's scenario file: four pursuers around an evader, one obstacle. Copy it out
# (`encircle recipes copy scenarios/my-forest .`), edit, and run `encircle run my-forest.yaml`.
name: my-forest
description: the README's example, 4 pursuers around an evader in a 20 m arena with one obstacle
dt: 0.1                      # replanning step [s]
max_time: 120.0              # [s]
capture_radius: 1.0          # r_c [m]
world: {xmin: 0, ymin: 0, xmax: 20, ymax: 20}          # bounds the evader's cell (Eq. 20)
escape: {xmin: 0.1, ymin: 0.1, xmax: 19.9, ymax: 19.9}  # optional; leaving it = escape
pursuers: {radius: 0.15, max_speed: 1.0, positions: [[10.5, 11.0], [13.0, 14.2], [14.1, 10.3], [11.2, 14.0]]}
evader: {radius: 0.15, max_speed: 0.9, position: [12.5, 12.0]}
obstacles:                   # convex polygons; clockwise input is reversed
  - [[3, 3], [4, 3], [4, 4], [3, 4]]
