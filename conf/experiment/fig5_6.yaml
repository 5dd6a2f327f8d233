# @package _global_
# The paper's Figures 5 and 6: the humanoid's wrist distance and scaled score against network
# size. 22 novelty thresholds (networks of about 5 to 60 nodes with the defaults: raw velocities,
# one scale per quantity; 0.34 gives ~5 nodes, 0.6 ~14, 0.75 ~31, 0.8 ~48, denser where the size
# grows fast),
# 50 repetitions each (seeds); all 1100 runs replay one recorded demonstration (20 episodes x 3000
# steps), each with its own noise.
#
#   mirrorsim -m +experiment=fig5_6
#   mirrorsim -m +experiment=fig5_6 'attention.novelty=0.5,0.75' 'seed=range(0,4)'  # smaller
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
      attention.novelty: 0.34,0.4,0.46,0.5,0.54,0.58,0.62,0.65,0.68,0.7,0.72,0.73,0.74,0.75,0.76,0.77,0.78,0.79,0.8,0.805,0.81,0.815
      seed: range(0,50)
