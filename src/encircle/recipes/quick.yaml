# A quick sweep, a minute or so: OA-ECBVC vs the greedy chase on fig5 with 0 and 8
# obstacles, 3 seeds each, 30 s trials (12 trials). For a first try of the pipeline:
#   encircle sweep quick --db quick.sqlite
#   encircle report quick.sqlite --out quick-report
name: quick
description: a quick try of sweep and report, OA-ECBVC vs greedy on fig5 with 0 and 8 obstacles, 3 seeds, 30 s
scenarios:
  fig5: {obstacles: [0, 8]}
pursuers: [oa-ecbvc, greedy]
evaders: [voronoi-centroid]
seeds: 3
max_time: 30
