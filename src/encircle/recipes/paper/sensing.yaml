# Limited sensing (issues 15 and 22, docs/sensing.md): fig5 (4 pursuers, 16 obstacles)
# with the sensing range R_s = 2, 4, 6 m, the pursuers sharing with their neighbours,
# and unlimited (the paper's global information); every pursuer strategy against the
# Eq. (20) evader and the gap-seeking one, which sense within R_s too, on the same 200
# seeds. The baselines run with the values tuned in docs/strongest.md (oavc sigma 0.25 m,
# sh deviation pi/8; seeds 1000-1049, disjoint from these).
#   encircle sweep paper/sensing --db sensing.sqlite --jobs 2
#   encircle report sensing.sqlite --out report --reference blockade
#   python benchmarks/strongest_table.py sensing.sqlite --reference blockade
name: sensing
description: fig5, every pursuer vs voronoi-centroid and gap-seeking against the sensing range, 200 seeds
scenarios:
  fig5: {sensing_range: [2, 4, 6], communication: neighbours}
pursuers:
  blockade:
  oa-ecbvc:
  oavc: {sigma: 0.25}
  sh: {deviation: 0.39269908169872414}
  am:
  greedy:
evaders: [voronoi-centroid, gap-seeking]
seeds: {from: 0, to: 199}
groups:
  - {}
  - scenarios: fig5  # unlimited
