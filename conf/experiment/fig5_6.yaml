# @package _global_
# The paper's Figures 5 and 6: the humanoid's wrist distance and scaled score against network
# size. 22 novelty thresholds (networks of about 5 to 60 nodes), 50 repetitions each (seeds); all
# 1100 runs replay one recorded demonstration (20 episodes x 3000 steps), each with its own noise.
#
#   mirrorsim -m +experiment=fig5_6
#   mirrorsim -m +experiment=fig5_6 'attention.novelty=0.15,0.3' 'seed=range(0,4)'   # smaller
#   mirrorsim -m +experiment=fig5_6 hydra/launcher=basic                             # sequential
defaults:
  - /world: humanoid
  - override /hydra/launcher: joblib   # its default n_jobs=-1: one job per core
  - _self_

figures: false   # the per-run figures; the sweep's own figures are always drawn
control_traces: false   # every control runs and is measured; its per-step traces are not kept

hydra:
  sweeper:
    params:
      attention.novelty: 0.11,0.12,0.13,0.14,0.15,0.16,0.17,0.18,0.19,0.2,0.21,0.22,0.23,0.24,0.25,0.26,0.27,0.28,0.29,0.3,0.31,0.32
      seed: range(0,50)
