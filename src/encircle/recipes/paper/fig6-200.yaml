# Fig. 6: paired capture times on the same seeds. (a)-(b) among 16 random obstacles:
# OA-ECBVC vs OAVC; (c)-(d) free space: OA-ECBVC vs SH. 200 random configurations each.
#   encircle sweep paper/fig6-200 --db results.sqlite --jobs 2
#   encircle report results.sqlite --out report
name: fig6-200
description: paired capture times, OA-ECBVC vs OAVC among obstacles and vs SH in free space, 200 seeds
evaders: [voronoi-centroid]
seeds: {from: 0, to: 199}
groups:
  - scenarios: {fig5: {obstacles: 16}}
    pursuers: [oa-ecbvc, oavc]
  - scenarios: [open]
    pursuers: [oa-ecbvc, sh]
