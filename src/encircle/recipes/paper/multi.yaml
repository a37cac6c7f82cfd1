# Several evaders (issues 15 and 22, docs/multi.md): multi-fig5 with 8 pursuers and 2
# evaders, every pursuer strategy against the Eq. (20) evader and the gap-seeking one,
# on the same 200 seeds. The baselines run with the values tuned in docs/strongest.md
# (oavc sigma 0.25 m, sh deviation pi/8; seeds 1000-1049, disjoint from these).
#   encircle sweep paper/multi --db multi.sqlite --jobs 2
#   encircle report multi.sqlite --out report --reference blockade
#   python benchmarks/strongest_table.py multi.sqlite
name: multi
description: multi-fig5, 8 pursuers and 2 evaders, every pursuer vs voronoi-centroid and gap-seeking, 200 seeds
scenarios:
  multi-fig5: {pursuers: 8, evaders: 2}
pursuers:
  blockade:
  oa-ecbvc:
  oavc: {sigma: 0.25}
  sh: {deviation: 0.39269908169872414}
  am:
  greedy:
evaders: [voronoi-centroid, gap-seeking]
seeds: {from: 0, to: 199}
