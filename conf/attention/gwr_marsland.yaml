# Marsland, Shapiro & Nehmzow's 2002 algorithm without the paper's frozen nodes and forgetting,
# for comparison with public reference implementations: `attention=gwr_marsland`.
defaults:
  - gwr
  - _self_

variant: marsland
