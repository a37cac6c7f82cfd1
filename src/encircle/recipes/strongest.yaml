# Issue 11: the project's own pursuer (blockade) against the paper's method and every
# baseline, paper-default and tuned, over settings × evaders on paired seeds (100 per cell).
# Tuned values come from benchmarks/strongest_tuning.py on seeds 1000–1049 (disjoint from
# the evaluation seeds 0–99); see docs/strongest.md. sigma and deviation are tuned once
# for all settings; the look-ahead of the projected laws (blockade, sh, am, greedy) per
# dynamics (one step Δt for the single integrator, their default).
#   encircle sweep strongest --db strongest.sqlite --jobs 2
#   encircle report strongest.sqlite --out report --reference blockade
#   python benchmarks/strongest_table.py strongest.sqlite
name: strongest
description: blockade vs oa-ecbvc and the paper-default and tuned baselines, settings x evaders, 100 seeds
seeds: {from: 0, to: 99}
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
    dynamics: triple
    pursuers:                              # look-ahead tuned on fig5-16 with the triple integrator
      blockade: {lookahead: 1.0}
      oa-ecbvc:
      oavc: {sigma: [2.0, 0.25]}
      sh: {deviation: [1.5707963267948966, 0.39269908169872414], lookahead: 1.0}
      am: {lookahead: 1.0}
      greedy: {lookahead: 1.0}
  - scenarios: {fig5: {obstacles: 16}}
    dynamics: unicycle
    pursuers:                              # look-ahead tuned on fig5-16 with the unicycle
      blockade: {lookahead: 4.0}
      oa-ecbvc:
      oavc: {sigma: [2.0, 0.25]}
      sh: {deviation: [1.5707963267948966, 0.39269908169872414], lookahead: 2.0}
      am: {lookahead: 0.5}
      greedy: {lookahead: 0.5}
