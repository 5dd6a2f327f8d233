# Min-max scaling without added noise (the recording's own sensor noise remains):
# `perception=minmax_clean`.
defaults:
  - minmax
  - _self_

noise: 0.0
