# @package _global_
# Beyond the paper (issue 12): Fig 6 with nobody to watch. In recall the imitator perceives only
# itself (world.recall.mode=solo) and each node's sequence schema says where to go next
# (schema=sequence: the targets that followed the node's chunk of the demonstration). The
# humanoid perceives velocities as directions of motion (world.velocity_encoding=tanh) and its
# glass snaps into one grip (world.grip=hand): both world options measured in docs/results.md,
# neither knows the task; the inverse model is the paper's (humanoid_pid). Thresholds for the tanh
# percept (networks of ~5 to 60 nodes), 5 seeds each.
#
#   mirrorsim -m +experiment=fig6_solo
#   mirrorsim -m +experiment=fig6_solo schema=single_target      # the control: solo recall stalls
#   python benchmarks/sweep_compare.py WATCH_SWEEP SOLO_SWEEP --names watch solo
defaults:
  - fig5_6
  - override /schema: sequence
  - _self_

world:
  recall:
    mode: solo
  velocity_encoding: tanh
  grip: hand

# its thresholds were chosen, and its results measured (docs/results.md), under per-dimension
# scaling, the default before issue 20
perception:
  scale: dimension

hydra:
  sweeper:
    params:
      attention.novelty: 0.11,0.15,0.2,0.23,0.25,0.28,0.3,0.32
      seed: range(0,5)
