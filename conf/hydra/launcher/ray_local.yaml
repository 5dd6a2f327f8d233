# Hydra's own Ray launcher (hydra-ray-launcher) on a local Ray of 2 worker processes, started by
# the command on this machine: `mirrorsim -m +experiment=fig9 hydra/launcher=ray_local`. Needs the
# `ray` extra (pip install 'mirrorsim[ray]'). It composes every job in the launching process;
# for a large sweep or a cluster, `hydra/launcher=mirrorsim_ray` sends the jobs in batches
# (README, "Running on a cluster"). Its processes take this machine's network address, as Ray's
# do: RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 in the environment keeps them on the loopback address.
defaults:
  - ray

ray:
  init:
    address: local            # a new Ray (null: the one `ray start` left running here, if any)
    num_cpus: 2               # worker processes running jobs at once
    include_dashboard: false  # nothing reads it: a faster start, ~100 MB less
