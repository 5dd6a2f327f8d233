# mirrorsim's primary config. `world` is deliberately NOT in the defaults list: choose one with
# `+world=b21` or `+world=humanoid` (or a plug-in's world). The component groups default to the
# paper's choices; each option's fields come from the dataclass its plug-in registers.
defaults:
  - mirrorsim_schema
  - attention: gwr
  - schema: single_target
  - perception: minmax
  - inverse_model: world   # the world's own inverse model
  - override hydra/hydra_logging: mirrorsim
  - override hydra/job_logging: mirrorsim
  - _self_

seed: 0
figures: true
# The world's pictures of the run: fig2_demonstration.png (humanoid; needs MUJOCO_GL=egl or
# osmesa), fig7_arena.png (b21) and recall.mp4 (both). The paper's sweeps turn it off.
render: true
# The baselines run beside the learned network under the same protocol: the world's own (`world`:
# all of them; the B21's handcrafted and random) and, beyond the paper, behaviour cloning trained on
# the same in-context steps (bc_knn, bc_mlp: `pip install 'mirrorsim[cloning]'`; not by default:
# they cost fig9 more than 10% of its time, docs/results.md, issue 23).
baselines: [world]
# Beyond the paper, changing no action: in recall the network also recognises the imitator's own
# state where the world has a self-view (the humanoid): mirror_index in metrics.json, fig3c_mirror.png.
mirror_activation: true
# Speed, changing no number: recall episodes of the paper's model in one compiled loop (both
# built-in worlds have one), bit for bit the Python loop's; false keeps the Python loop (plug-in
# debugging).
compiled_recall: true
# Where recorded demonstrations are cached, shared by every run with the same world config and
# record seed. null: runs/datasets for a single run, <sweep folder>/datasets for a sweep's jobs.
datasets_dir: null
plugins:
  paths: []
  strict: false

hydra:
  run:
    # to the microsecond: two runs started in the same second must not share a folder
    dir: runs/${hydra:runtime.choices.world}/${now:%Y-%m-%d_%H-%M-%S.%f}
  sweep:
    # The same sweep command always gets the same folder, so a re-run skips finished jobs.
    dir: runs/sweeps/${mirrorsim_sweep:}
    subdir: ${hydra.job.override_dirname}
  job:
    name: mirrorsim
    chdir: false
    config:
      override_dirname:
        exclude_keys: [plugins.paths, plugins.strict, hydra/launcher, hydra.launcher.n_jobs]
  callbacks:
    report:
      _target_: mirrorsim.outputs.report.ReportCallback
  help:
    header: |-
      mirrorsim: a mirror system that learns perception-action structures by watching a
      demonstrator (Marom, Maistros & Hayes 2002). Choose a world with +world=<name>:

        mirrorsim +world=b21 attention.novelty=0.3      one run: record, learn, recall
        mirrorsim -m +experiment=fig9                   a paper sweep, with its figures
        mirrorsim-plugins                               the plug-ins loaded, and from where

    footer: |-
      Runs write into ./runs/. More: the README, and `mirrorsim +world=b21 --cfg job`.
