# An example Slurm launcher preset: `mirrorsim -m +experiment=fig5_6 hydra/launcher=slurm`.
# Needs the `slurm` extra (pip install 'mirrorsim[slurm]'). Every job of a sweep only shares the
# sweep folder (runs/sweeps/...): put the project on a filesystem the nodes all see, or point
# hydra.sweep.dir there. Adjust partition, time and sizes to your cluster.
defaults:
  - submitit_slurm

partition: null          # your cluster's partition, e.g. "cpu"
timeout_min: 30          # one job is a single run: minutes at most
cpus_per_task: 1
mem_gb: 2
array_parallelism: 256   # jobs of the array running at once
setup: []                # shell lines run before each job, e.g. ["source ~/venvs/mirrorsim/bin/activate"]
