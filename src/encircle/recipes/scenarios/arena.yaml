# The lab of docs/ros.md ("A lab: differential-drive robots with motion capture"):
# three TurtleBot-class pursuers tb3_0, tb3_1, tb3_2 and an evader robot `target` in a
# 6 m x 5 m arena of the motion-capture frame `world`, with two boxes on the floor.
# Copy it out (`encircle recipes copy scenarios/arena .`), then measure and edit:
#   - world: the arena's box in the motion-capture frame [m]; escape: the window whose
#     leaving counts as an escape (keep it inside world);
#   - obstacles: convex polygons in the same frame [m];
#   - radius: the robot's footprint plus a margin [m]; max_speed [m/s] and
#     max_turn_rate [rad/s] of the bases (a TurtleBot3 Burger: 0.22 m/s, 2.84 rad/s;
#     keep a margin below them);
#   - positions: where the robots stand at the start, pursuers in the order of --names;
#   - uncertainty.error_bound: covers the localisation and the tracking error [m].
# Then copy the file to every robot and run `encircle ros node arena.yaml --robot ...`.
name: arena
description: docs/ros.md's lab, 3 differential-drive pursuers and 1 evader in a 6 m x 5 m motion-capture arena
dt: 0.25                     # replanning step [s]: each node plans every 0.25 s
max_time: 180.0              # [s]
capture_radius: 0.6          # r_c [m]
dynamics: unicycle           # differential-drive bases: (v, omega) in the body frame
world: {xmin: 0.0, ymin: 0.0, xmax: 6.0, ymax: 5.0}
escape: {xmin: 0.1, ymin: 0.1, xmax: 5.9, ymax: 4.9}
pursuers:                    # tb3_0, tb3_1, tb3_2
  radius: 0.15
  max_speed: 0.2
  max_turn_rate: 2.0
  positions: [[0.8, 0.8], [1.6, 0.6], [0.6, 1.6]]
evader:                      # target
  radius: 0.15
  max_speed: 0.15
  max_turn_rate: 2.0
  position: [3.6, 3.0]
obstacles:
  - [[2.4, 1.6], [3.0, 1.6], [3.0, 2.2], [2.4, 2.2]]
  - [[4.2, 3.4], [4.8, 3.4], [4.8, 4.0], [4.2, 4.0]]
uncertainty:
  error_bound: 0.05          # [m]: localisation + tracking error; every radius the planners use grows by it
