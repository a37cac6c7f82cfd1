# Fig. 4b: mean minimum distances d_mo (to obstacles, Eq. 3) and d_mp (between pursuers,
# Eq. 4) of OA-ECBVC vs the number of random obstacles, 200 random configurations each.
#   encircle sweep paper/fig4b-200 --db results.sqlite --jobs 2
#   encircle report results.sqlite --out report
name: fig4b-200
description: mean d_mo and d_mp vs obstacle count, OA-ECBVC, 200 seeds per count
scenarios:
  fig5: {obstacles: {from: 0, to: 32, step: 4}}
pursuers: [oa-ecbvc]
evaders: [voronoi-centroid]
seeds: {from: 0, to: 199}
