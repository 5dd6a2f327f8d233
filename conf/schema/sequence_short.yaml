# Sequence schemas of at most two targets, each held for ten recall steps: `schema=sequence_short`.
defaults:
  - sequence
  - _self_

length: 2
hold: 10
