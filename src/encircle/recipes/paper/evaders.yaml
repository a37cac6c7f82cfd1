# Issue 15, item 2: every pursuer strategy against every evader strategy on the same seeds,
# the learned evader among them: models/evader-open (shipped), PPO trained on `open`
# against oa-ecbvc (examples/train_evader.py --safe-actions --model ...; docs/rl.md).
# models/evader-open.zip is the shipped model unless a file is at that path.
#   encircle sweep paper/evaders --db evaders.sqlite --jobs 2
#   encircle report evaders.sqlite --out report      # "Pursuers × evaders" in report.md
name: evaders
description: every pursuer vs every evader (the trained policy too) on open, 30 s, 100 seeds
scenarios: [open]
pursuers: [oa-ecbvc, blockade, greedy, oavc, sh, am]
evaders:
  voronoi-centroid:
  flee-nearest:
  gap-seeking:
  predictive:
  random-walk:
  policy: {path: models/evader-open.zip}
seeds: {from: 0, to: 99}
max_time: 30    # the policy's training episodes; it sees the time left of a 30 s episode
