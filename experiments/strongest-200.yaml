# Issue 11: the project's own pursuer (blockade) against the paper's method and every
# baseline, paper-default and tuned, over settings × evaders on paired seeds (200 per cell).
# Tuned values come from benchmarks/strongest_tuning.py on seeds 1000–1009 (disjoint from
# the evaluation seeds 0–199); see docs/strongest.md.
#   encircle sweep experiments/strongest-200.yaml --db strongest.sqlite --jobs 1
#   encircle report strongest.sqlite --out report
name: strongest-200
description: blockade vs oa-ecbvc and the paper-default and tuned baselines, settings x evaders, 200 seeds
seeds: {from: 0, to: 199}
evaders: [voronoi-centroid, flee-nearest, gap-seeking, predictive]
pursuers:
  blockade:
  oa-ecbvc:
  oavc: {sigma: [2.0, 0.25]}              # paper default, tuned
  sh: {deviation: [1.5707963267948966, 0.39269908169872414]}   # paper default (pi/2), tuned (pi/8)
  am:
  greedy:
groups:
  - scenarios:
      fig5: {obstacles: [0, 16, 32]}
      open:
      forest-random:
      large-world:
    dynamics: single
  - scenarios: {fig5: {obstacles: 16}}
    dynamics: [triple, unicycle]
