# @package _global_
# The paper's Figures 5 and 6: the humanoid's wrist distance and scaled score against network
# size. 22 novelty thresholds (networks of about 5 to 60 nodes with the world's defaults: raw
# velocities; 0.2 gives ~6 nodes, 0.4 ~14, 0.5 ~45, 0.52 ~56, denser where the size grows fast),
# 50 repetitions each (seeds); all 1100 runs replay one recorded demonstration (20 episodes x 3000
# steps), each with its own noise.
#
#   mirrorsim -m +experiment=fig5_6
#   mirrorsim -m +experiment=fig5_6 'attention.novelty=0.3,0.5' 'seed=range(0,4)'   # smaller
#   mirrorsim -m +experiment=fig5_6 hydra/launcher=basic                             # sequential
defaults:
  - /world: humanoid
  - override /hydra/launcher: mirrorsim   # n_jobs=-1: one worker per core, jobs in batches
  - _self_

figures: false   # the per-run figures; the sweep's own figures are always drawn
control_traces: false   # every control runs and is measured; its per-step traces are not kept
render: false   # no pictures per run (the sweep's report renders the runs it picks)

hydra:
  sweeper:
    params:
      attention.novelty: 0.2,0.24,0.28,0.3,0.32,0.34,0.36,0.38,0.4,0.42,0.43,0.44,0.45,0.46,0.47,0.48,0.49,0.5,0.505,0.51,0.515,0.52
      seed: range(0,50)
