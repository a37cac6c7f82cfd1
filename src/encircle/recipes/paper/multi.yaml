# Several evaders (issue 15): multi-fig5 with 8 pursuers and 2 evaders, OA-ECBVC vs the
# area-minimisation pursuit of several evaders (am) vs the greedy nearest-evader chase,
# 100 seeds. The assignment rule was tuned on seeds 1000-1099; these seeds are disjoint.
#   encircle sweep paper/multi --db multi.sqlite --jobs 2
#   encircle report multi.sqlite --out report
#   encircle compare multi-fig5 --strategies oa-ecbvc,am,greedy --seeds 0:100 --format md
name: multi
description: multi-fig5, 8 pursuers and 2 evaders, OA-ECBVC vs am vs greedy, 100 seeds
scenarios:
  multi-fig5: {pursuers: 8, evaders: 2}
pursuers: [oa-ecbvc, am, greedy]
evaders: [voronoi-centroid]
seeds: {from: 0, to: 99}
