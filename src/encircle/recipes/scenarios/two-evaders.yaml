# Several evaders (docs/multi.md): six pursuers in the middle of a 20 m arena, one evader
# to the north-west and one to the south-east; `end: count` plays on after an escape until
# no evader is left. Run: `encircle run scenarios/two-evaders --pursuers am`.
name: two-evaders
description: docs/multi.md's several evaders, 6 pursuers and 2 evaders in a 20 m arena with two obstacles
dt: 0.1
max_time: 120.0
capture_radius: 1.0
world: {xmin: 0, ymin: 0, xmax: 20, ymax: 20}
escape: {xmin: 0.1, ymin: 0.1, xmax: 19.9, ymax: 19.9}
pursuers:
  radius: 0.15
  max_speed: 1.0
  positions: [[8.0, 9.0], [10.0, 9.0], [12.0, 9.0], [8.0, 11.0], [10.0, 11.0], [12.0, 11.0]]
evaders:
  - {radius: 0.15, max_speed: 0.9, position: [5.0, 15.0]}
  - {radius: 0.2, max_speed: 0.9, position: [15.5, 5.0]}
end: count
obstacles:
  - [[4, 8], [6, 8], [6, 10], [4, 10]]
  - [[14, 11], [16, 11], [15, 13]]
