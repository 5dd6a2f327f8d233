# @package _global_
# Beyond the paper (issue 12): Fig 9 with sequence schemas. The B21 recalls alone in the paper's
# protocol already (its human is absent in recall), so world.recall.mode changes nothing there;
# what changes is the schema: each node's holds the sonar states that followed its chunk of the
# demonstration, 2 steps (0.48 s) later, and hands the rule inverse model the next one.
#
#   mirrorsim -m +experiment=fig9_solo
#   python benchmarks/sweep_compare.py FIG9_SWEEP FIG9_SOLO_SWEEP --names single sequence --measure energy
defaults:
  - fig9
  - override /schema: sequence
  - _self_

world:
  recall:
    mode: solo

schema:
  lead: 2
