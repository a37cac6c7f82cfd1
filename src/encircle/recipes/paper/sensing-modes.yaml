# Limited sensing against the communication mode (docs/sensing.md): fig5 (4 pursuers, 16 obstacles) with the
# sensing range R_s = 2, 4, 6, 8 m under each communication mode, and unlimited (the
# paper's global information), 100 seeds each. The evader senses within R_s too.
#   encircle sweep paper/sensing-modes --db sensing-modes.sqlite --jobs 2
#   python benchmarks/sensing_table.py sensing-modes.sqlite
name: sensing-modes
description: fig5, capture rate and t_c against the sensing range and the communication mode, 100 seeds
scenarios:
  fig5: {sensing_range: [2, 4, 6, 8], communication: [none, neighbours, multi-hop]}
pursuers: [oa-ecbvc]
evaders: [voronoi-centroid]
seeds: {from: 0, to: 99}
groups:
  - {}
  - scenarios: fig5  # unlimited
