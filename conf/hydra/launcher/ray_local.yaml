# Hydra's own Ray launcher (hydra-ray-launcher) on a local Ray of 2 worker processes, started by
# the command on this machine: `mirrorsim -m +experiment=fig9 hydra/launcher=ray_local`. Needs the
# `ray` extra (pip install 'mirrorsim[ray]'). It composes every job in the launching process;
# for a large sweep or a cluster, `hydra/launcher=mirrorsim_ray` sends the jobs in batches
# (README, "Running on a cluster").
defaults:
  - ray

ray:
  init:
    num_cpus: 2   # worker processes running jobs at once
    _node_ip_address: 127.0.0.1   # a Ray of this command alone: nothing outside talks to it
    include_dashboard: false      # nothing reads it: a faster start, ~100 MB less
