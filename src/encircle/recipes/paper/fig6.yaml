# Fig. 6: paired capture times on the same seeds. (a)-(b) among 16 random obstacles:
# OA-ECBVC vs OAVC; (c)-(d) free space: OA-ECBVC vs SH. 40 random configurations each.
#   encircle sweep paper/fig6 --db results.sqlite --jobs 2
#   encircle report results.sqlite --out report
name: fig6
description: paired capture times, OA-ECBVC vs OAVC among obstacles and vs SH in free space, 40 seeds
evaders: [voronoi-centroid]
seeds: {from: 0, to: 39}
groups:
  - scenarios: {fig5: {obstacles: 16}}
    pursuers: [oa-ecbvc, oavc]
  - scenarios: [open]
    pursuers: [oa-ecbvc, sh]
