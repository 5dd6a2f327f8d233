# Sequence schemas of at most two keys, each with the target 50 steps after it: `schema=sequence_short`.
defaults:
  - sequence
  - _self_

length: 2
lead: 50
