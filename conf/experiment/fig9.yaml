# @package _global_
# The paper's Figure 9: B21 wall following, recalled energy against network size, beside the
# hand-crafted wall follower and random wandering. About 15 novelty thresholds (networks of a few
# to ~50 nodes), 5 repetitions each, all replaying one recorded demonstration as in the paper.
#
#   mirrorsim -m +experiment=fig9
#   mirrorsim -m +experiment=fig9 'attention.novelty=0.2,0.5' 'seed=range(0,2)'   # smaller
#   mirrorsim -m +experiment=fig9 hydra/launcher=basic                            # sequential
defaults:
  - /world: b21
  - override /hydra/launcher: mirrorsim   # n_jobs=-1: one worker per core, jobs in batches
  - _self_

figures: false   # the per-run figures; the sweep's own figures are always drawn
control_traces: false   # every control runs and is measured; its per-step traces are not kept
render: false   # no pictures per run (the sweep's report renders the runs it picks)

hydra:
  sweeper:
    params:
      attention.novelty: 0.05,0.08,0.1,0.13,0.16,0.2,0.23,0.26,0.3,0.33,0.36,0.4,0.43,0.46,0.5
      seed: range(0,5)
