# Fig. 5: capture rate vs the number of random obstacles, OA-ECBVC vs OAVC: 4 pursuers
# start in [10, 15]², 20 m arena, 19.8 m escape window, 40 random configurations per count.
#   encircle sweep paper/fig5 --db results.sqlite --jobs 2
#   encircle report results.sqlite --out report
name: fig5
description: capture rate vs obstacle count, OA-ECBVC vs OAVC, 40 seeds per count
scenarios:
  fig5: {obstacles: {from: 0, to: 32, step: 4}}
pursuers: [oa-ecbvc, oavc]
evaders: [voronoi-centroid]
seeds: {from: 0, to: 39}
